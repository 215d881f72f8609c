//! Shards: which deterministic part of a plan shard `K` of `N` computes.
//!
//! The plan's stripes (see [`crate::exec::stripes`]) are numbered in run order
//! over all jobs; shard `K` of `N` takes the contiguous global stripes
//! `floor(K T / N) .. floor((K + 1) T / N)` of the `T` there are. Cutting on
//! stripe boundaries is what lets `pardyn merge` replay the unsharded
//! reduction exactly; contiguity keeps every shard's rows in run order.

use std::ops::Range;

use crate::exec::stripes::{stripes_of, STRIPE_SAMPLES};
use crate::exec::SampleRange;
use crate::plan::Plan;

/// Why a shard cannot be used.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[non_exhaustive]
pub enum ShardError {
    /// `--shard` is not `K/N`.
    #[error("`{0}` is not a shard K/N (K from 0 to N-1, e.g. 0/4)")]
    Syntax(String),
    /// `K >= N` or `N = 0`.
    #[error("shard {index}/{count}: K must be from 0 to N-1 and N at least 1")]
    OutOfRange {
        /// K.
        index: u64,
        /// N.
        count: u64,
    },
    /// An environment variable that is not a number.
    #[error("environment variable {var}={value:?} is not a whole number")]
    Env {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
    },
    /// `JOB_COMPLETION_INDEX` without a count.
    #[error(
        "JOB_COMPLETION_INDEX={0} is set but not the number of shards: \
         pass --shards N (the Job's `completions`)"
    )]
    MissingCount(u64),
}

/// Shard `index` of `count` (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// K, from 0 to N-1.
    pub index: u64,
    /// N.
    pub count: u64,
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = ShardError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let syntax = || ShardError::Syntax(s.to_string());
        let (k, n) = s.split_once('/').ok_or_else(syntax)?;
        let index = k.trim().parse().map_err(|_| syntax())?;
        let count = n.trim().parse().map_err(|_| syntax())?;
        Self::new(index, count)
    }
}

impl Shard {
    /// Shard `index` of `count`, checked.
    pub fn new(index: u64, count: u64) -> Result<Self, ShardError> {
        if count == 0 || index >= count {
            return Err(ShardError::OutOfRange { index, count });
        }
        Ok(Self { index, count })
    }

    /// The whole run as one shard.
    pub fn whole() -> Self {
        Self { index: 0, count: 1 }
    }

    /// The shard a cluster scheduler gave this process, if any: a Slurm
    /// job array (`SLURM_ARRAY_TASK_ID` less `SLURM_ARRAY_TASK_MIN`, of
    /// `SLURM_ARRAY_TASK_COUNT`, or of `count` if given) or a Kubernetes
    /// Indexed Job (`JOB_COMPLETION_INDEX` of `count`). `var` reads the
    /// environment.
    pub fn from_env(
        var: impl Fn(&str) -> Option<String>,
        count: Option<u64>,
    ) -> Result<Option<Self>, ShardError> {
        let number = |name: &'static str| -> Result<Option<u64>, ShardError> {
            match var(name) {
                None => Ok(None),
                Some(v) => v.trim().parse().map(Some).map_err(|_| ShardError::Env {
                    var: name,
                    value: v,
                }),
            }
        };
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let index = id.checked_sub(min).ok_or(ShardError::OutOfRange {
                index: id,
                count: count.unwrap_or(0),
            })?;
            let count = match count {
                Some(n) => n,
                None => number("SLURM_ARRAY_TASK_COUNT")?.ok_or(ShardError::Env {
                    var: "SLURM_ARRAY_TASK_COUNT",
                    value: String::new(),
                })?,
            };
            return Self::new(index, count).map(Some);
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let count = count.ok_or(ShardError::MissingCount(index))?;
            return Self::new(index, count).map(Some);
        }
        Ok(None)
    }

    /// This shard's global stripes.
    pub fn stripes(&self, plan: &Plan) -> Range<u64> {
        let total = u128::from(global_stripes(plan));
        let cut = |k: u64| (u128::from(k) * total / u128::from(self.count)) as u64;
        cut(self.index)..cut(self.index + 1)
    }
}

/// Stripes of the whole plan.
pub fn global_stripes(plan: &Plan) -> u64 {
    plan.jobs.iter().map(|j| stripes_of(j.samples)).sum()
}

/// The samples of global stripes `stripes`, job by job in run order.
pub fn sample_ranges(plan: &Plan, stripes: Range<u64>) -> Vec<SampleRange> {
    let mut ranges = Vec::new();
    let mut first = 0;
    for (job, j) in plan.jobs.iter().enumerate() {
        let n = stripes_of(j.samples);
        let lo = stripes.start.clamp(first, first + n) - first;
        let hi = stripes.end.clamp(first, first + n) - first;
        if lo < hi {
            ranges.push(SampleRange {
                job,
                start: lo * STRIPE_SAMPLES,
                end: (hi * STRIPE_SAMPLES).min(j.samples),
            });
        }
        first += n;
    }
    ranges
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    #[test]
    fn shards_parse_and_refuse_nonsense() {
        assert_eq!("2/4".parse(), Ok(Shard { index: 2, count: 4 }));
        assert!(matches!(
            "4/4".parse::<Shard>(),
            Err(ShardError::OutOfRange { .. })
        ));
        assert!(matches!(
            "0/0".parse::<Shard>(),
            Err(ShardError::OutOfRange { .. })
        ));
        assert!(matches!("2".parse::<Shard>(), Err(ShardError::Syntax(_))));
        assert!(matches!("a/4".parse::<Shard>(), Err(ShardError::Syntax(_))));
    }

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| map.get(k).cloned()
    }

    #[test]
    fn schedulers_name_the_shard() {
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            Shard::from_env(&slurm, None),
            Ok(Some(Shard { index: 2, count: 4 }))
        );
        let k8s = env(&[("JOB_COMPLETION_INDEX", "1")]);
        assert_eq!(
            Shard::from_env(&k8s, Some(3)),
            Ok(Some(Shard { index: 1, count: 3 }))
        );
        assert_eq!(
            Shard::from_env(&k8s, None),
            Err(ShardError::MissingCount(1))
        );
        assert_eq!(Shard::from_env(env(&[]), Some(3)), Ok(None));
        let bad = env(&[("JOB_COMPLETION_INDEX", "x")]);
        assert!(matches!(
            Shard::from_env(&bad, Some(3)),
            Err(ShardError::Env { .. })
        ));
        let beyond = env(&[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert!(matches!(
            Shard::from_env(&beyond, None),
            Err(ShardError::OutOfRange { .. })
        ));
    }

    #[test]
    fn shards_partition_every_job_in_order() {
        use crate::plan::{Job, Source};
        let job = |samples, source| Job {
            payload: 0,
            source,
            samples,
            first_case: 0,
            cases: 1,
        };
        let plan = Plan {
            jobs: vec![
                job(3 * STRIPE_SAMPLES + 5, Source::Trajectory(0)),
                job(0, Source::Trajectory(1)),
                job(2 * STRIPE_SAMPLES, Source::Workspace(0)),
            ],
            cases: Vec::new(),
            total_samples: 5 * STRIPE_SAMPLES + 5,
        };
        assert_eq!(global_stripes(&plan), 6);
        for count in [1, 2, 4, 6, 7] {
            let mut covered = Vec::new();
            let mut next_stripe = 0;
            for index in 0..count {
                let stripes = Shard { index, count }.stripes(&plan);
                assert_eq!(stripes.start, next_stripe);
                next_stripe = stripes.end;
                covered.extend(sample_ranges(&plan, stripes));
            }
            assert_eq!(next_stripe, 6);
            // Consecutive ranges of a job join up, and cover it whole.
            for (j, job) in plan.jobs.iter().enumerate() {
                let mut end = 0;
                for r in covered.iter().filter(|r| r.job == j) {
                    assert_eq!(r.start, end, "{count} shards");
                    assert_eq!(r.start % STRIPE_SAMPLES, 0);
                    end = r.end;
                }
                assert_eq!(end, job.samples, "{count} shards, job {j}");
            }
        }
    }
}
