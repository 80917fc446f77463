//! Design studies: a study file (`studies/*.toml`) becomes a list of cases (`plan`), the
//! cases run on all cores, in shards across machines if need be (`run`), and their results
//! merge into one table, the Pareto-optimal designs and plots (`report`): three verbs over
//! one case list, the engine (threads here, a Slurm or Kubernetes job array outside) apart.
//!
//! A case is one scenario run with exact overrides: of the damper's parameter file
//! (`damper.bypass_groove.length_mm`), the vehicle file or its load case
//! (`vehicle.load_case`), the road file (`road.seed`) and the scenario (`scenario.KEY`).
//! Its id is a hash of those, so the same case has the same id in every plan. A case's
//! result is a pure function of its definition: the shards of a sweep together give the
//! unsharded sweep's results to the bit (only the `timing` of each result differs).

mod exec;
mod plan;
mod report;
mod shard;
mod study;

pub use exec::{
    Cache, Caches, CaseTiming, RunOptions, RunSummary, read_result, result_path, results_dir, run,
    run_case,
};
pub use plan::{
    Assignment, Case, PLAN_FORMAT, Plan, PlanDesign, PlanObjective, PlanParameter, fnv1a, plan,
    plan_path,
};
pub use report::{ReportSummary, pareto_front, report, spearman};
pub use shard::{SHARD_COUNT_ENV, Shard};
pub use study::{
    Aggregate, Design, Domain, Objective, Parameter, Role, Sense, Study, StudyScenario, Target,
};
