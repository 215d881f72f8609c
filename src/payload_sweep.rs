//! Payload sweeps: many payload variants of one motion (a trajectory, or
//! the grid poses of a sweep under one load) evaluated together. Per
//! sample, what does not depend on the payload (geometry, joint rates, the
//! efforts without payload `tau_0`, the 6x10 regressor `J_p^T Y`) is
//! computed once; each variant's efforts are `tau_0 + J_p^T Y pi_v` (see
//! `dynamics::payload_regressor`), reduced into its envelope at once.
//! Variants' parameters and running envelopes are kept as structure of
//! arrays (variants contiguous), so the per-variant work is a few
//! vectorisable loops and nothing is allocated per sample.

use rayon::prelude::*;

use crate::dynamics::payload_regressor::{actuator_regressor, inertial_parameters, Regressor};
use crate::dynamics::{actuator_efforts, Workspace};
use crate::envelope::{ActuatorEnvelope, CaseEnvelope, Place};
use crate::exec::REDUCTION_BLOCK;
use crate::kinematics::robot_geometry_into;
use crate::math::{Real, LEGS};
use crate::model::{RigidBody, Robot};
use crate::state::{State, Status};

/// A robot and the payload variants to evaluate it with.
#[derive(Clone, Debug)]
pub struct PayloadVariants {
    /// The robot without payload.
    bare: Robot,
    /// `pi_v`, parameter-major: `pi[k][v]`.
    pi: [Vec<Real>; 10],
}

impl PayloadVariants {
    /// `robot` (its own payload set aside) with each of `payloads`.
    pub fn new(robot: &Robot, payloads: &[Option<RigidBody>]) -> Self {
        let params: Vec<[Real; 10]> = payloads
            .iter()
            .map(|p| inertial_parameters(p.as_ref()))
            .collect();
        Self {
            bare: robot.with_payload(None),
            pi: std::array::from_fn(|k| params.iter().map(|p| p[k]).collect()),
        }
    }

    /// Number of variants.
    pub fn len(&self) -> usize {
        self.pi[0].len()
    }

    /// True if there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Running envelopes of every variant of a sweep, structure of arrays:
/// per actuator, one entry per variant. What does not depend on the
/// payload (status counts, speeds, stroke used) is kept once.
#[derive(Clone, Debug)]
pub struct VariantEnvelopes {
    min_tau: [Vec<Real>; LEGS],
    max_tau: [Vec<Real>; LEGS],
    peak_abs_tau: [Vec<Real>; LEGS],
    /// Sample number where `peak_abs_tau` first occurs (`u64::MAX`: none).
    peak_at: [Vec<u64>; LEGS],
    sum_sq_tau: [Vec<Real>; LEGS],
    peak_power: [Vec<Real>; LEGS],
    counts: [u64; 7],
    peak_abs_qd: [Real; LEGS],
    q_min: [Real; LEGS],
    q_max: [Real; LEGS],
}

impl VariantEnvelopes {
    /// Empty envelopes for `variants` variants.
    pub fn new(variants: usize) -> Self {
        let e = ActuatorEnvelope::default();
        let filled = |x: Real| std::array::from_fn(|_| vec![x; variants]);
        Self {
            min_tau: filled(e.min_tau),
            max_tau: filled(e.max_tau),
            peak_abs_tau: filled(e.peak_abs_tau),
            peak_at: std::array::from_fn(|_| vec![u64::MAX; variants]),
            sum_sq_tau: filled(e.sum_sq_tau),
            peak_power: filled(e.peak_power),
            counts: [0; 7],
            peak_abs_qd: [e.peak_abs_qd; LEGS],
            q_min: [e.q_min; LEGS],
            q_max: [e.q_max; LEGS],
        }
    }

    /// Adds sample `k` at `state` for every variant: the same statistics as
    /// [`CaseEnvelope::add`] on each variant's own inverse dynamics.
    pub fn add(&mut self, variants: &PayloadVariants, ws: &mut Workspace, k: u64, state: &State) {
        let status = self.sample(variants, ws, k, state);
        self.counts[status as usize] += 1;
    }

    fn sample(
        &mut self,
        variants: &PayloadVariants,
        ws: &mut Workspace,
        k: u64,
        state: &State,
    ) -> Status {
        let robot = &variants.bare;
        if !state.is_finite() {
            return Status::NonFinite;
        }
        let mut q = [Real::NAN; LEGS];
        if let Err(status) = robot_geometry_into(robot, state, &mut ws.geometry, &mut q) {
            return status;
        }
        let (tau0, qd) = actuator_efforts(robot, &ws.geometry, state);
        let r: Regressor = actuator_regressor(&ws.geometry, state, &robot.gravity);
        // Finite tau_0, rates and regressor with finite parameters give
        // finite efforts for every variant (short of overflow).
        if !(tau0.iter().chain(&qd).all(|x| x.is_finite()) && r.iter().all(|x| x.is_finite())) {
            return Status::NonFinite;
        }
        let n = variants.len();
        let pi: [&[Real]; 10] = std::array::from_fn(|j| &variants.pi[j][..n]);
        for i in 0..LEGS {
            let c: [Real; 10] = std::array::from_fn(|j| r[(i, j)]);
            let aqd = qd[i].abs();
            let min = &mut self.min_tau[i][..n];
            let max = &mut self.max_tau[i][..n];
            let peak = &mut self.peak_abs_tau[i][..n];
            let at = &mut self.peak_at[i][..n];
            let sum = &mut self.sum_sq_tau[i][..n];
            let power = &mut self.peak_power[i][..n];
            for v in 0..n {
                let mut t = tau0[i];
                for j in 0..10 {
                    t += c[j] * pi[j][v];
                }
                let a = t.abs();
                // Selects rather than `min`/`max`, so that the loop vectorises.
                min[v] = if t < min[v] { t } else { min[v] };
                max[v] = if t > max[v] { t } else { max[v] };
                let higher = a > peak[v];
                peak[v] = if higher { a } else { peak[v] };
                at[v] = if higher { k } else { at[v] };
                sum[v] += a * a;
                let p = a * aqd;
                power[v] = if p > power[v] { p } else { power[v] };
            }
            self.peak_abs_qd[i] = self.peak_abs_qd[i].max(aqd);
            self.q_min[i] = self.q_min[i].min(q[i]);
            self.q_max[i] = self.q_max[i].max(q[i]);
        }
        Status::Ok
    }

    /// Variant `v`'s envelope; `place` gives where sample `k` is.
    pub fn envelope(&self, v: usize, place: impl Fn(u64) -> Place) -> CaseEnvelope {
        let mut e = CaseEnvelope {
            counts: self.counts,
            ..CaseEnvelope::default()
        };
        if self.counts[Status::Ok as usize] == 0 {
            return e;
        }
        for (i, a) in e.actuators.iter_mut().enumerate() {
            *a = ActuatorEnvelope {
                min_tau: self.min_tau[i][v],
                max_tau: self.max_tau[i][v],
                peak_abs_tau: self.peak_abs_tau[i][v],
                peak_place: place(self.peak_at[i][v]),
                sum_sq_tau: self.sum_sq_tau[i][v],
                peak_abs_qd: self.peak_abs_qd[i],
                peak_power: self.peak_power[i][v],
                q_min: self.q_min[i],
                q_max: self.q_max[i],
            };
        }
        e
    }
}

/// Every variant's envelope over samples `0..n` of a motion, `motion(k)`
/// giving sample k's place and state: blocks of [`REDUCTION_BLOCK`] samples
/// across rayon's threads, merged in order (so the result does not depend
/// on the threads), one envelope per variant in order.
pub fn payload_variant_envelopes(
    variants: &PayloadVariants,
    n: u64,
    motion: impl Fn(u64) -> (Place, State) + Sync,
) -> Vec<CaseEnvelope> {
    let block = REDUCTION_BLOCK as u64;
    let blocks: Vec<Vec<CaseEnvelope>> = (0..n.div_ceil(block))
        .into_par_iter()
        .map_init(Workspace::default, |ws, b| {
            let mut acc = VariantEnvelopes::new(variants.len());
            for k in b * block..((b + 1) * block).min(n) {
                let (_, state) = motion(k);
                acc.add(variants, ws, k, &state);
            }
            (0..variants.len())
                .map(|v| acc.envelope(v, |k| place_of(&motion, k)))
                .collect()
        })
        .collect();
    let mut out = vec![CaseEnvelope::default(); variants.len()];
    for block in &blocks {
        for (e, partial) in out.iter_mut().zip(block) {
            e.merge(partial);
        }
    }
    out
}

fn place_of(motion: &impl Fn(u64) -> (Place, State), k: u64) -> Place {
    if k == u64::MAX {
        ActuatorEnvelope::default().peak_place
    } else {
        motion(k).0
    }
}
