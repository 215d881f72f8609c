//! Design studies in the engine: each variant's duty through the same
//! [`run_ranges`] as a plain run (so a variant's figures are those of
//! `pardyn run` on its robot file), with a row builder that keeps no rows,
//! only what the figures need beside the envelopes: coverage, the worst
//! condition number and capacity minima.

use crate::design::figures::DutyTotals;
use crate::design::{Figures, Parameters, Study, Verdict};
use crate::dynamics::capacity::Capacity;
use crate::dynamics::{inverse_dynamics_with, Workspace};
use crate::exec::capacity::has_capacity_loads;
use crate::exec::sink::{ChunkSink, RowBuilder, SinkError};
use crate::exec::stripes::CaseTotals;
use crate::exec::{run_ranges, ChunkResult, RunError, RunOptions, SampleRange, REDUCTION_BLOCK};
use crate::files::DataFiles;
use crate::math::{Real, Vec3};
use crate::plan::{Plan, Source};
use crate::state::{State, Status};
use crate::workload::Workload;

/// One variant of a study, evaluated.
#[derive(Clone, Debug, PartialEq)]
pub struct VariantResult {
    /// Its index in the study.
    pub variant: usize,
    /// Its parameters.
    pub values: Parameters,
    /// Its figures; `None` where its duty could not be run (it cannot
    /// reach home, or its robot or duty is invalid).
    pub figures: Option<Figures>,
    /// Feasible, or why not.
    pub verdict: Verdict,
}

/// Evaluates variant `v` of `study` on its duty. Call inside the rayon
/// pool that should do the work; `options.out_dir` is not written.
pub fn evaluate_variant(
    study: &Study,
    v: usize,
    files: &dyn DataFiles,
    options: &RunOptions,
) -> Result<VariantResult, RunError> {
    let result = |figures, verdict| VariantResult {
        variant: v,
        values: study.variants[v],
        figures,
        verdict,
    };
    let workload = match study.workload(v, files) {
        Ok(w) => w,
        Err(e) => {
            return Ok(result(
                None,
                Verdict::Infeasible(format!("invalid_robot: {e}")),
            ))
        }
    };
    let home_condition = match home_condition(&workload) {
        Ok(c) => c,
        Err(why) => return Ok(result(None, Verdict::Infeasible(why))),
    };
    let figures = duty_figures(&workload, home_condition, options)?;
    let verdict = figures.verdict(&study.requirements);
    Ok(result(Some(figures), verdict))
}

/// The condition number at the robot's home at rest, or why it cannot
/// stand there (`home_unreachable: <status>`).
fn home_condition(workload: &Workload) -> Result<Real, String> {
    let robot = &workload.robot;
    let Some(home) = robot.home else {
        return Err("home_unreachable: the robot has no home".into());
    };
    let state = State::at_rest(
        Vec3::new(home[0], home[1], home[2]),
        Vec3::new(home[3], home[4], home[5]),
    );
    let mut ws = Workspace::default();
    let out = inverse_dynamics_with(robot, &mut ws, &state);
    if out.status == Status::Ok {
        Ok(ws.geometry.condition)
    } else {
        Err(format!("home_unreachable: {}", out.status.as_str()))
    }
}

/// Runs a workload's whole plan and reduces it to a variant's figures
/// (progress is counted in variants, by the caller).
fn duty_figures(
    workload: &Workload,
    home_condition: Real,
    options: &RunOptions,
) -> Result<Figures, RunError> {
    let plan = Plan::new(workload);
    let ranges = SampleRange::whole_plan(&plan);
    let rows = DutyRows {
        plan: &plan,
        capacity: has_capacity_loads(workload),
    };
    let mut sink = DutySink(DutyTotals {
        samples: 0,
        covered: 0,
        worst_condition: home_condition,
        min_payload_capacity: None,
        min_linear_capacity: None,
    });
    // A study's duties are often small (10^3 to 10^4 samples): chunks of a
    // quarter of each thread's share keep every thread busy. Results do not
    // depend on the chunk size.
    let share = plan.total_samples as usize / (4 * rayon::current_num_threads().max(1));
    let options = RunOptions {
        chunk: options.chunk.min(share.max(REDUCTION_BLOCK)),
        ..options.clone()
    };
    let mut totals = CaseTotals::new(&plan);
    run_ranges(
        workload,
        &plan,
        &options,
        &ranges,
        &rows,
        &mut sink,
        &mut |stripe| totals.add(&plan, &stripe),
        &|_| {},
    )?;
    let drives = workload.drives.as_ref().map(|d| (&d.catalogue, d.margin));
    Ok(Figures::new(
        &workload.robot,
        &plan,
        &totals.envelopes,
        sink.0,
        drives,
    ))
}

/// A chunk's part of [`DutyTotals`], built on the worker.
struct DutyRows<'a> {
    plan: &'a Plan,
    capacity: bool,
}

impl RowBuilder for DutyRows<'_> {
    type Rows = DutyTotals;

    fn wants_capacity(&self) -> bool {
        self.capacity
    }

    fn rows(&self, r: &ChunkResult) -> Result<Option<DutyTotals>, SinkError> {
        let job = &self.plan.jobs[r.chunk.job];
        let n = r.chunk.len;
        let covered = r
            .status
            .chunks(job.cases)
            .filter(|s| s.iter().all(|&x| x == Status::Ok))
            .count() as u64;
        // Only grid poses: trajectories' condition numbers are computed by
        // some paths and not others, and the required workspace is the sweeps'.
        let worst_condition = match job.source {
            Source::Workspace(_) => r
                .condition
                .iter()
                .filter(|c| c.is_finite())
                .fold(Real::NAN, |m, &c| m.max(c)),
            Source::Trajectory(_) => Real::NAN,
        };
        let (mut payload, mut linear) = (None, None);
        for c in r.capacity.iter().flatten() {
            if c.status != Status::Ok {
                continue;
            }
            payload = smaller(payload, capacity_value(&c.payload));
            linear = smaller(linear, capacity_value(&c.linear.capacity));
        }
        Ok(Some(DutyTotals {
            samples: n as u64,
            covered,
            worst_condition,
            min_payload_capacity: payload,
            min_linear_capacity: linear,
        }))
    }
}

/// A capacity as a number for a minimum: infeasible is 0 (nothing can be
/// carried), unbounded or without payload is no bound.
fn capacity_value(c: &Capacity) -> Option<Real> {
    match c {
        Capacity::Infeasible { .. } => Some(0.0),
        other => other.value(),
    }
}

fn smaller(a: Option<Real>, b: Option<Real>) -> Option<Real> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, y) => x.or(y),
    }
}

/// Adds the chunks' totals in sample order.
struct DutySink(DutyTotals);

impl ChunkSink for DutySink {
    type Rows = DutyTotals;

    fn write(&mut self, t: DutyTotals) -> Result<(), SinkError> {
        let s = &mut self.0;
        s.samples += t.samples;
        s.covered += t.covered;
        s.worst_condition = s.worst_condition.max(t.worst_condition);
        s.min_payload_capacity = smaller(s.min_payload_capacity, t.min_payload_capacity);
        s.min_linear_capacity = smaller(s.min_linear_capacity, t.min_linear_capacity);
        Ok(())
    }
}
