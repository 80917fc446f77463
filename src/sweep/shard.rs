//! Which part of a sweep this process runs: `--shard I/N`, or the job array index of the
//! engine that started it (Slurm, Kubernetes Indexed Jobs, AWS Batch). Case `k` of the plan
//! belongs to shard `k mod N`, so the shards partition the plan whatever `N` is.

/// Shard `index` of `count` (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

/// The environment variable that gives a shard count where the engine gives only an index
/// (a Kubernetes Indexed Job's `JOB_COMPLETION_INDEX`).
pub const SHARD_COUNT_ENV: &str = "VSASIM_SHARD_COUNT";

impl Shard {
    /// The whole sweep.
    pub const ALL: Self = Self { index: 0, count: 1 };

    /// Does case `k` of the plan belong to this shard?
    pub fn holds(&self, k: usize) -> bool {
        k % self.count == self.index
    }

    /// Parse `I/N`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard {s}: expected I/N, e.g. 0/4 (shards count from 0)"))?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| format!("--shard {s}: `{i}` is not a shard index"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("--shard {s}: `{n}` is not a shard count"))?;
        Self::new(index, count).map_err(|m| format!("--shard {s}: {m}"))
    }

    fn new(index: usize, count: usize) -> Result<Self, String> {
        if count == 0 {
            return Err("the shard count must be at least 1".into());
        }
        if index >= count {
            return Err(format!(
                "shard index {index} is not below the count {count} (shards count from 0)"
            ));
        }
        Ok(Self { index, count })
    }

    /// The shard of this process: the flag if given, else the first engine whose index
    /// variable is set (`SLURM_ARRAY_TASK_ID` with `SLURM_ARRAY_TASK_COUNT`, less
    /// `SLURM_ARRAY_TASK_MIN` when the array does not start at 0; `JOB_COMPLETION_INDEX`
    /// with [`SHARD_COUNT_ENV`]; `AWS_BATCH_JOB_ARRAY_INDEX` with
    /// `AWS_BATCH_JOB_ARRAY_SIZE` or [`SHARD_COUNT_ENV`]), else the whole sweep. `env`
    /// looks a variable up (the process environment in use, a map in tests).
    pub fn resolve(
        flag: Option<&str>,
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<(Self, String), String> {
        if let Some(f) = flag {
            return Ok((Self::parse(f)?, "--shard".into()));
        }
        let num = |var: &str| -> Result<Option<usize>, String> {
            match env(var) {
                None => Ok(None),
                Some(v) if v.trim().is_empty() => Ok(None),
                Some(v) => v
                    .trim()
                    .parse::<usize>()
                    .map(Some)
                    .map_err(|_| format!("{var}={v}: not a non-negative integer")),
            }
        };
        let engines: [(&str, &[&str], Option<&str>); 3] = [
            (
                "SLURM_ARRAY_TASK_ID",
                &["SLURM_ARRAY_TASK_COUNT"],
                Some("SLURM_ARRAY_TASK_MIN"),
            ),
            ("JOB_COMPLETION_INDEX", &[SHARD_COUNT_ENV], None),
            (
                "AWS_BATCH_JOB_ARRAY_INDEX",
                &["AWS_BATCH_JOB_ARRAY_SIZE", SHARD_COUNT_ENV],
                None,
            ),
        ];
        for (index_var, count_vars, min_var) in engines {
            let Some(mut index) = num(index_var)? else {
                continue;
            };
            let mut count = None;
            for c in count_vars {
                if let Some(n) = num(c)? {
                    count = Some((n, *c));
                    break;
                }
            }
            let Some((count, count_var)) = count else {
                return Err(format!(
                    "{index_var} is set but not the shard count: set {}",
                    count_vars.join(" or ")
                ));
            };
            if let Some(m) = min_var
                && let Some(min) = num(m)?
            {
                index = index
                    .checked_sub(min)
                    .ok_or_else(|| format!("{index_var} = {index} is below {m} = {min}"))?;
            }
            let s = Self::new(index, count).map_err(|m| format!("{index_var}/{count_var}: {m}"))?;
            return Ok((s, format!("{index_var}/{count_var}")));
        }
        Ok((Self::ALL, "the whole sweep".into()))
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            pairs
                .iter()
                .find(|(a, _)| *a == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn flag_wins_and_is_checked() {
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
        ]);
        assert_eq!(
            Shard::resolve(Some("0/3"), &e).unwrap().0,
            Shard { index: 0, count: 3 }
        );
        assert!(Shard::parse("3/3").is_err());
        assert!(Shard::parse("1/0").is_err());
        assert!(Shard::parse("1").is_err());
    }

    #[test]
    fn engines_give_the_shard() {
        let s = |p: &[(&str, &str)]| Shard::resolve(None, env(p)).map(|r| r.0);
        assert_eq!(
            s(&[
                ("SLURM_ARRAY_TASK_ID", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "2")
            ]),
            Ok(Shard { index: 1, count: 2 })
        );
        assert_eq!(
            s(&[
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_MIN", "1")
            ]),
            Ok(Shard { index: 3, count: 4 })
        );
        assert_eq!(
            s(&[("JOB_COMPLETION_INDEX", "2"), (SHARD_COUNT_ENV, "5")]),
            Ok(Shard { index: 2, count: 5 })
        );
        assert_eq!(
            s(&[
                ("AWS_BATCH_JOB_ARRAY_INDEX", "0"),
                ("AWS_BATCH_JOB_ARRAY_SIZE", "3")
            ]),
            Ok(Shard { index: 0, count: 3 })
        );
        assert!(s(&[("JOB_COMPLETION_INDEX", "2")]).is_err());
        assert!(
            s(&[
                ("SLURM_ARRAY_TASK_ID", "x"),
                ("SLURM_ARRAY_TASK_COUNT", "2")
            ])
            .is_err()
        );
        assert_eq!(s(&[]), Ok(Shard::ALL));
    }

    #[test]
    fn shards_partition_the_cases() {
        for n in 1..6 {
            for k in 0..20 {
                let owners = (0..n)
                    .filter(|&i| Shard { index: i, count: n }.holds(k))
                    .count();
                assert_eq!(owners, 1);
            }
        }
    }
}
