//! Actuator-force envelopes: per case and actuator, the extremes, RMS,
//! speeds, powers and stroke used, reduced sample by sample in sample
//! order so that the result never depends on threads or chunking.

use crate::math::{Real, ACTUATOR_TIE, LEGS};
use crate::state::Status;

/// One actuator's demand in one sample. For a set of loads (worst-case
/// accelerations) the effort is an interval `[tau_lo, tau_hi]`; for one
/// state both are the effort.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Demand {
    /// Joint variable, m or rad.
    pub q: Real,
    /// Joint rate.
    pub qd: Real,
    /// Lowest effort.
    pub tau_lo: Real,
    /// Highest effort.
    pub tau_hi: Real,
}

impl Demand {
    /// `max |tau|` over the sample's loads.
    // Called per sample from the engine, in another crate.
    #[inline]
    pub fn peak_abs(&self) -> Real {
        self.tau_lo.abs().max(self.tau_hi.abs())
    }
}

/// The most loaded actuator of a sample (0-based; the first of those
/// within [`ACTUATOR_TIE`] of the largest) and its `max |tau|`.
pub fn most_loaded(demand: &[Demand; LEGS]) -> (usize, Real) {
    let peak = demand
        .iter()
        .map(Demand::peak_abs)
        .fold(Real::NEG_INFINITY, Real::max);
    let i = demand
        .iter()
        .position(|d| d.peak_abs() >= peak * (1.0 - ACTUATOR_TIE))
        .unwrap_or(0);
    (i, peak)
}

/// Where a sample is: its time (trajectories) and pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Place {
    /// Time, s (NaN for workspace poses).
    pub t: Real,
    /// `x y z roll pitch yaw`.
    pub pose: [Real; 6],
}

/// Running envelope of one actuator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorEnvelope {
    /// Lowest effort.
    pub min_tau: Real,
    /// Highest effort.
    pub max_tau: Real,
    /// Largest `|tau|`.
    pub peak_abs_tau: Real,
    /// Where `peak_abs_tau` first occurs.
    pub peak_place: Place,
    /// Sum of `|tau|^2` over ok samples (for the RMS).
    pub sum_sq_tau: Real,
    /// Largest `|qd|`.
    pub peak_abs_qd: Real,
    /// Largest `|tau qd|`.
    pub peak_power: Real,
    /// Lowest `q`.
    pub q_min: Real,
    /// Highest `q`.
    pub q_max: Real,
}

impl Default for ActuatorEnvelope {
    fn default() -> Self {
        Self {
            min_tau: Real::INFINITY,
            max_tau: Real::NEG_INFINITY,
            peak_abs_tau: Real::NEG_INFINITY,
            peak_place: Place {
                t: Real::NAN,
                pose: [Real::NAN; 6],
            },
            sum_sq_tau: 0.0,
            peak_abs_qd: Real::NEG_INFINITY,
            peak_power: Real::NEG_INFINITY,
            q_min: Real::INFINITY,
            q_max: Real::NEG_INFINITY,
        }
    }
}

/// Running envelope of one case: every actuator and the status counts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaseEnvelope {
    /// Per actuator.
    pub actuators: [ActuatorEnvelope; LEGS],
    /// Samples per status, in `Status::ALL` order.
    pub counts: [u64; 7],
}

impl CaseEnvelope {
    /// Adds one sample; only `ok` samples enter the force statistics.
    // Called per sample from the engine, in another crate.
    #[inline]
    pub fn add(&mut self, status: Status, demand: &[Demand; LEGS], place: &Place) {
        self.counts[status as usize] += 1;
        if status != Status::Ok {
            return;
        }
        // Ok samples are finite, so plain comparisons stand for min and max.
        for (e, d) in self.actuators.iter_mut().zip(demand) {
            let peak = d.peak_abs();
            if d.tau_lo < e.min_tau {
                e.min_tau = d.tau_lo;
            }
            if d.tau_hi > e.max_tau {
                e.max_tau = d.tau_hi;
            }
            if peak > e.peak_abs_tau {
                e.peak_abs_tau = peak;
                e.peak_place = *place;
            }
            e.sum_sq_tau += peak * peak;
            let qd = d.qd.abs();
            if qd > e.peak_abs_qd {
                e.peak_abs_qd = qd;
            }
            if peak * qd > e.peak_power {
                e.peak_power = peak * qd;
            }
            if d.q < e.q_min {
                e.q_min = d.q;
            }
            if d.q > e.q_max {
                e.q_max = d.q;
            }
        }
    }

    /// Adds the envelope of the samples that follow this one's: the same
    /// result as adding them one by one, but for the order of the sums of
    /// squares (which merging in a fixed block order keeps reproducible).
    pub fn merge(&mut self, later: &CaseEnvelope) {
        for (c, n) in self.counts.iter_mut().zip(later.counts) {
            *c += n;
        }
        for (e, l) in self.actuators.iter_mut().zip(&later.actuators) {
            e.min_tau = e.min_tau.min(l.min_tau);
            e.max_tau = e.max_tau.max(l.max_tau);
            if l.peak_abs_tau > e.peak_abs_tau {
                e.peak_abs_tau = l.peak_abs_tau;
                e.peak_place = l.peak_place;
            }
            e.sum_sq_tau += l.sum_sq_tau;
            e.peak_abs_qd = e.peak_abs_qd.max(l.peak_abs_qd);
            e.peak_power = e.peak_power.max(l.peak_power);
            e.q_min = e.q_min.min(l.q_min);
            e.q_max = e.q_max.max(l.q_max);
        }
    }

    /// Samples seen.
    pub fn samples(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// Samples that entered the statistics.
    pub fn ok(&self) -> u64 {
        self.counts[Status::Ok as usize]
    }

    /// RMS of `|tau|` over ok samples of actuator `i`; NaN if none.
    pub fn rms(&self, i: usize) -> Real {
        if self.ok() == 0 {
            Real::NAN
        } else {
            (self.actuators[i].sum_sq_tau / self.ok() as Real).sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demand(tau: Real, qd: Real, q: Real) -> [Demand; LEGS] {
        [Demand {
            q,
            qd,
            tau_lo: tau,
            tau_hi: tau,
        }; LEGS]
    }

    #[test]
    fn statistics_follow_their_definitions() {
        let mut e = CaseEnvelope::default();
        let at = |t| Place { t, pose: [t; 6] };
        e.add(Status::Ok, &demand(3.0, -1.0, 0.5), &at(0.0));
        e.add(Status::Ok, &demand(-4.0, 0.5, 0.7), &at(1.0));
        e.add(Status::OutOfStroke, &demand(100.0, 9.0, 9.0), &at(2.0));
        e.add(Status::Ok, &demand(4.0, 2.0, 0.6), &at(3.0));
        let a = &e.actuators[0];
        assert_eq!((a.min_tau, a.max_tau, a.peak_abs_tau), (-4.0, 4.0, 4.0));
        assert_eq!(a.peak_place.t, 1.0, "the first occurrence of the peak wins");
        assert_eq!((a.q_min, a.q_max), (0.5, 0.7));
        assert_eq!(a.peak_abs_qd, 2.0);
        assert_eq!(a.peak_power, 8.0);
        assert!((e.rms(0) - ((9.0 + 16.0 + 16.0) / 3.0_f64).sqrt()).abs() < 1e-15);
        assert_eq!(e.samples(), 4);
        assert_eq!(e.counts[Status::OutOfStroke as usize], 1);
    }

    #[test]
    fn merging_in_order_equals_adding_one_by_one() {
        let taus = [3.0, -4.0, 4.0, 0.5, -4.0, 2.0];
        let at = |t| Place { t, pose: [t; 6] };
        let mut whole = CaseEnvelope::default();
        let (mut first, mut second) = (CaseEnvelope::default(), CaseEnvelope::default());
        for (k, tau) in taus.iter().enumerate() {
            let d = demand(*tau, tau * 0.1, 0.5 + k as Real * 0.01);
            let status = if k == 3 {
                Status::SingularLeg
            } else {
                Status::Ok
            };
            whole.add(status, &d, &at(k as Real));
            let part = if k < 2 { &mut first } else { &mut second };
            part.add(status, &d, &at(k as Real));
        }
        first.merge(&second);
        assert_eq!(first.counts, whole.counts);
        let (a, b) = (&first.actuators[2], &whole.actuators[2]);
        assert_eq!(
            (a.min_tau, a.max_tau, a.peak_abs_tau),
            (b.min_tau, b.max_tau, b.peak_abs_tau)
        );
        assert_eq!(a.peak_place.t, 1.0, "the earlier of two equal peaks wins");
        assert_eq!(a.peak_place, b.peak_place);
        assert_eq!(
            (a.q_min, a.q_max, a.peak_power),
            (b.q_min, b.q_max, b.peak_power)
        );
        assert!((a.sum_sq_tau - b.sum_sq_tau).abs() < 1e-15 * b.sum_sq_tau);
    }
}
