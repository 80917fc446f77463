#!/usr/bin/env bash
# A vsasim sweep on a Slurm cluster: one job array over the study's shards, every task
# writing its cases' results into one shared sweep directory, and a job that starts when
# the whole array has finished and runs `vsasim sweep report` there.
#
# Submit from a login node (not with sbatch: the script submits itself):
#
#   VSASIM=/shared/bin/vsasim STUDY=studies/groove_design.toml \
#   SWEEP_DIR=/shared/sweeps/groove SHARDS=8 CPUS=16 bash deploy/slurm/sweep.sbatch
#
# VSASIM     the vsasim binary, on a path every node sees (default: vsasim on PATH)
# STUDY      the study file; SWEEP_DIR the shared sweep directory (planned here first)
# SHARDS     array tasks (default 4); CPUS cores per task (default 2; the task runs that
#            many worker threads, from SLURM_CPUS_PER_TASK)
# PARTITION  partition (default: the cluster's default); TIME per-task limit (1:00:00)
# SBATCH_EXTRA extra sbatch options for both jobs (an account, a QOS)
#
# Each task runs `vsasim sweep run SWEEP_DIR`, which takes its shard from
# SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT. A task that is preempted or times out
# loses only the cases it was running: submit again (same command) and the finished cases
# are skipped. The report job runs after every task succeeded (afterok); logs go to
# SWEEP_DIR/logs/.
#SBATCH --job-name=vsasim-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
set -euo pipefail

VSASIM="${VSASIM:-vsasim}"
if [ -n "${SLURM_ARRAY_TASK_ID:-}" ]; then
  # An array task: this shard's cases.
  echo "vsasim sweep: task ${SLURM_ARRAY_TASK_ID} of ${SLURM_ARRAY_TASK_COUNT} on $(hostname), ${SLURM_CPUS_PER_TASK:-?} cpus"
  exec "$VSASIM" sweep run "$SWEEP_DIR" --quiet
fi

: "${STUDY:?set STUDY to the study file}"
: "${SWEEP_DIR:?set SWEEP_DIR to a sweep directory every node can write}"
SHARDS="${SHARDS:-4}"
CPUS="${CPUS:-2}"
TIME="${TIME:-01:00:00}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$SWEEP_DIR/logs"
SWEEP_DIR="$(cd "$SWEEP_DIR" && pwd)"
"$VSASIM" sweep plan "$STUDY" --out "$SWEEP_DIR"
part=()
if [ -n "${PARTITION:-}" ]; then part=(--partition "$PARTITION"); fi
# shellcheck disable=SC2086
array_id="$(sbatch --parsable "${part[@]}" ${SBATCH_EXTRA:-} \
  --array="0-$((SHARDS - 1))" --cpus-per-task="$CPUS" --time="$TIME" \
  --output="$SWEEP_DIR/logs/shard_%a.out" \
  --export="ALL,VSASIM=$VSASIM,SWEEP_DIR=$SWEEP_DIR" \
  "$here/sweep.sbatch")"
array_id="${array_id%%;*}"
# shellcheck disable=SC2086
report_id="$(sbatch --parsable "${part[@]}" ${SBATCH_EXTRA:-} \
  --job-name=vsasim-sweep-report --dependency="afterok:$array_id" \
  --cpus-per-task=1 --time=00:30:00 --output="$SWEEP_DIR/logs/report.out" \
  --wrap="\"$VSASIM\" sweep report \"$SWEEP_DIR\" --require-complete")"
report_id="${report_id%%;*}"
echo "submitted array job $array_id ($SHARDS shards) and report job $report_id (after it) for $SWEEP_DIR"
echo "ARRAY_JOB=$array_id REPORT_JOB=$report_id"
