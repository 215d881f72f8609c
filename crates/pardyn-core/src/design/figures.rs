//! A variant's figures: its duty's envelopes reduced to the numbers a
//! designer compares (largest effort, RMS, speed, power, stroke, margins),
//! with the duty's coverage, the worst condition number, capacity minima
//! and the one drive of a catalogue that covers every actuator; and the
//! verdict: feasible, or why not.

use crate::drives::{select_common, Catalogue, Choice};
use crate::envelope::CaseEnvelope;
use crate::math::{Real, LEGS};
use crate::model::Robot;
use crate::plan::Plan;
use crate::sizing::requirements;

use super::Requirements;

/// What the engine gathers beside the envelopes while it runs a duty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DutyTotals {
    /// Samples of every job (trajectory samples and grid poses, per payload).
    pub samples: u64,
    /// Samples at which every case of their job is `ok`.
    pub covered: u64,
    /// Largest condition number over the home pose and the sweeps' grid
    /// poses whose geometry is computed.
    pub worst_condition: Real,
    /// Smallest payload capacity over the `capacity` loads, kg.
    pub min_payload_capacity: Option<Real>,
    /// Smallest worst-direction linear acceleration capacity, m/s^2.
    pub min_linear_capacity: Option<Real>,
}

/// The drive every actuator gets.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveFit {
    /// Its catalogue name.
    pub name: String,
    /// Its mass, kg.
    pub mass: Real,
    /// The largest requirement over rating of any actuator and criterion,
    /// margin included.
    pub utilisation: Real,
}

/// One variant's figures over its whole duty.
#[derive(Clone, Debug, PartialEq)]
pub struct Figures {
    /// What the engine gathered.
    pub totals: DutyTotals,
    /// Largest `|tau|` of any actuator and case (NaN: no ok sample).
    pub peak_force: Real,
    /// Largest RMS `|tau|` over the trajectory cases.
    pub rms_force: Option<Real>,
    /// Largest `|qd|`.
    pub peak_speed: Real,
    /// Largest `|tau qd|`, W.
    pub peak_power: Real,
    /// Largest `q_max - q_min` of any actuator.
    pub stroke_used: Real,
    /// Smallest distance of an actuator's used range to its stroke's ends.
    pub stroke_margin: Option<Real>,
    /// Smallest `force_limit - peak |tau|` of an actuator with a limit.
    pub force_margin: Option<Real>,
    /// With a catalogue: the drive for all actuators, or why none fits.
    pub drive: Option<Result<DriveFit, String>>,
}

impl Figures {
    /// Reduces a duty's envelopes; `drives` is the catalogue and margin.
    pub fn new(
        robot: &Robot,
        plan: &Plan,
        envelopes: &[CaseEnvelope],
        totals: DutyTotals,
        drives: Option<(&Catalogue, Real)>,
    ) -> Self {
        let n = robot.legs.len();
        let needs = requirements(plan, envelopes, n);
        let fold = |f: &dyn Fn(usize) -> Real| (0..LEGS).map(f).fold(Real::NAN, Real::max);
        let ok = envelopes.iter().filter(|e| e.ok() > 0);
        let peak_power = ok
            .flat_map(|e| e.actuators[..n].iter().map(|a| a.peak_power))
            .fold(Real::NAN, Real::max);
        let mut stroke_margin: Option<Real> = None;
        let mut force_margin: Option<Real> = None;
        for (i, need) in needs.iter().enumerate() {
            let Some(need) = need else { continue };
            let leg = &robot.legs[i];
            if let Some(limit) = leg.force_limit {
                let m = limit - need.peak;
                force_margin = Some(force_margin.map_or(m, |x| x.min(m)));
            }
            if let Some([lo, hi]) = leg.stroke {
                let (q_min, q_max) = used_range(envelopes, i);
                let m = (q_min - lo).min(hi - q_max);
                stroke_margin = Some(stroke_margin.map_or(m, |x| x.min(m)));
            }
        }
        let rms = needs
            .iter()
            .flatten()
            .filter_map(|n| n.rms)
            .fold(None, |m: Option<Real>, x| Some(m.map_or(x, |m| m.max(x))));
        let drive = drives.map(|(catalogue, margin)| {
            let choices = select_common(catalogue, &needs, margin);
            let mut fit: Option<DriveFit> = None;
            for c in &choices {
                match c {
                    Choice::Fits {
                        drive, utilisation, ..
                    } => {
                        let d = &catalogue.drives[*drive];
                        let f = fit.get_or_insert(DriveFit {
                            name: d.name.clone(),
                            mass: d.mass,
                            utilisation: 0.0,
                        });
                        f.utilisation = f.utilisation.max(*utilisation);
                    }
                    Choice::NoFit(why) => return Err(why.clone()),
                }
            }
            fit.ok_or_else(|| "no actuator was computed".to_string())
        });
        Self {
            totals,
            peak_force: fold(&|i| needs[i].map_or(Real::NAN, |n| n.peak)),
            rms_force: rms,
            peak_speed: fold(&|i| needs[i].map_or(Real::NAN, |n| n.speed)),
            peak_power,
            stroke_used: fold(&|i| needs[i].map_or(Real::NAN, |n| n.stroke)),
            stroke_margin,
            force_margin,
            drive,
        }
    }

    /// Share of the duty's samples computed without a status.
    pub fn coverage(&self) -> Real {
        if self.totals.samples == 0 {
            0.0
        } else {
            self.totals.covered as Real / self.totals.samples as Real
        }
    }

    /// The objectives the Pareto front is over, each to be minimised:
    /// peak force, stroke used, uncovered share, worst condition number.
    pub fn objectives(&self) -> Vec<Real> {
        vec![
            self.peak_force,
            self.stroke_used,
            1.0 - self.coverage(),
            self.totals.worst_condition,
        ]
    }

    /// Feasible, or the first reason it is not: coverage, condition, drive.
    pub fn verdict(&self, requirements: &Requirements) -> Verdict {
        let coverage = self.coverage();
        if coverage < requirements.min_coverage {
            return Verdict::Infeasible(format!(
                "workspace_not_covered: {} of {} samples computed without a status ({:.4} < {})",
                self.totals.covered, self.totals.samples, coverage, requirements.min_coverage
            ));
        }
        if let Some(max) = requirements.max_condition {
            if self.totals.worst_condition > max {
                return Verdict::Infeasible(format!(
                    "ill_conditioned: condition number {:.6} > {max}",
                    self.totals.worst_condition
                ));
            }
        }
        if let Some(Err(why)) = &self.drive {
            return Verdict::Infeasible(format!("no_drive: {why}"));
        }
        Verdict::Feasible
    }
}

/// Whether a variant can do its duty.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// It can.
    Feasible,
    /// It cannot: `reason: detail`, the reason one of `home_unreachable`,
    /// `workspace_not_covered`, `ill_conditioned`, `no_drive`, `invalid_robot`.
    Infeasible(String),
}

/// Lowest and highest `q` of actuator `i` over the cases with ok samples.
fn used_range(envelopes: &[CaseEnvelope], i: usize) -> (Real, Real) {
    envelopes
        .iter()
        .filter(|e| e.ok() > 0)
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), e| {
            (lo.min(e.actuators[i].q_min), hi.max(e.actuators[i].q_max))
        })
}
