//! The planner: a workload expanded into cases (payload x trajectory, and
//! payload x workspace sweep x load case) and chunks of samples. No I/O,
//! no dynamics: only what is to be computed, in a fixed order.

use crate::workload::Workload;

/// Where a job's samples come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// Trajectory `i` of the workload.
    Trajectory(usize),
    /// Workspace sweep `i` of the workload (its samples are grid poses).
    Workspace(usize),
}

/// One stream of samples: a payload variant on one source. A trajectory
/// job feeds one case; a workspace job feeds one case per load case.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Job {
    /// Payload variant index.
    pub payload: usize,
    /// The source.
    pub source: Source,
    /// Number of samples (trajectory samples or grid poses).
    pub samples: u64,
    /// Index of the job's first case in `Plan::cases`.
    pub first_case: usize,
    /// Number of cases it feeds.
    pub cases: usize,
}

/// What an envelope row is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Case {
    /// Case id, its index in `Plan::cases`.
    pub id: u32,
    /// The job that feeds it.
    pub job: usize,
    /// Payload variant index.
    pub payload: usize,
    /// The source.
    pub source: Source,
    /// Load case index within a workspace sweep.
    pub load: Option<usize>,
}

/// A run of consecutive samples of one job.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    /// Job index.
    pub job: usize,
    /// First sample within the job.
    pub start: u64,
    /// Number of samples.
    pub len: usize,
}

/// The whole run.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Jobs in run order: payloads outermost, then trajectories, then sweeps.
    pub jobs: Vec<Job>,
    /// Cases in id order.
    pub cases: Vec<Case>,
    /// Samples over all jobs.
    pub total_samples: u64,
}

impl Plan {
    /// Expands a workload.
    pub fn new(workload: &Workload) -> Self {
        let mut jobs = Vec::new();
        let mut cases = Vec::new();
        for payload in 0..workload.payloads.len() {
            let sources = (0..workload.trajectories.len())
                .map(Source::Trajectory)
                .chain((0..workload.workspaces.len()).map(Source::Workspace));
            for source in sources {
                let (samples, loads) = match source {
                    Source::Trajectory(i) => (workload.trajectories[i].sample_count() as u64, None),
                    Source::Workspace(i) => {
                        let w = &workload.workspaces[i];
                        (w.poses(), Some(w.loads.len()))
                    }
                };
                let job = jobs.len();
                let first_case = cases.len();
                for load in 0..loads.unwrap_or(1) {
                    cases.push(Case {
                        id: cases.len() as u32,
                        job,
                        payload,
                        source,
                        load: loads.map(|_| load),
                    });
                }
                jobs.push(Job {
                    payload,
                    source,
                    samples,
                    first_case,
                    cases: cases.len() - first_case,
                });
            }
        }
        let total_samples = jobs.iter().map(|j| j.samples).sum();
        Self {
            jobs,
            cases,
            total_samples,
        }
    }
}
