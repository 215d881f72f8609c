//! Sizing: what the run's envelopes ask of each actuator's drive, the
//! input of drive selection ([`crate::drives::select`]).

use crate::drives::Requirement;
use crate::envelope::CaseEnvelope;
use crate::math::{Real, LEGS};
use crate::plan::{Plan, Source};

/// Each of the `actuators` actuators' requirement over the cases of
/// `plan`; `None` for an actuator no sample of any case was computed for,
/// and beyond the robot's actuators.
pub fn requirements(
    plan: &Plan,
    envelopes: &[CaseEnvelope],
    actuators: usize,
) -> [Option<Requirement>; LEGS] {
    std::array::from_fn(|i| {
        if i >= actuators {
            return None;
        }
        let mut r: Option<Requirement> = None;
        let (mut lo, mut hi) = (Real::INFINITY, Real::NEG_INFINITY);
        for (case, env) in plan.cases.iter().zip(envelopes) {
            if env.ok() == 0 {
                continue;
            }
            let e = &env.actuators[i];
            let rms = matches!(case.source, Source::Trajectory(_)).then(|| env.rms(i));
            let x = r.get_or_insert(Requirement {
                peak: 0.0,
                rms: None,
                speed: 0.0,
                stroke: 0.0,
            });
            x.peak = x.peak.max(e.peak_abs_tau);
            x.speed = x.speed.max(e.peak_abs_qd);
            x.rms = match (x.rms, rms) {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => a.or(b),
            };
            lo = lo.min(e.q_min);
            hi = hi.max(e.q_max);
        }
        r.map(|mut x| {
            x.stroke = hi - lo;
            x
        })
    })
}
