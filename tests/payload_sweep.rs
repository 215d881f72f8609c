//! Payload variants evaluated together (shared `tau_0` and regressor, one
//! 6x10 product per variant) equal each variant evaluated on its own by
//! the full inverse model, to 1e-12 relative.

use std::path::Path;

use pardyn::envelope::{CaseEnvelope, Demand, Place};
use pardyn::math::{Mat3, Real, Vec3, LEGS};
use pardyn::model::RigidBody;
use pardyn::payload_sweep::{payload_variant_envelopes, PayloadVariants};
use pardyn::workload::Workload;
use pardyn::{inverse_dynamics, Robot, State};

fn workload() -> Workload {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("workloads/sizing-industrial.toml");
    Workload::from_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Twelve payloads: none, centred blocks, off-centre ones with full
/// (non-diagonal) inertia.
fn payloads() -> Vec<Option<RigidBody>> {
    let mut out = vec![None];
    for k in 1..12 {
        let m = 90.0 * k as Real;
        let off = if k % 2 == 0 {
            0.0
        } else {
            0.05 * k as Real / 11.0
        };
        let i = Mat3::new(0.12, 0.01, -0.02, 0.01, 0.13, 0.015, -0.02, 0.015, 0.16) * m;
        out.push(Some(RigidBody {
            mass: m,
            com: Vec3::new(off, -0.5 * off, 0.3),
            inertia: i,
        }));
    }
    out
}

/// Each variant on its own: the full inverse model and `CaseEnvelope::add`.
fn one_by_one(
    robot: &Robot,
    payload: Option<RigidBody>,
    n: u64,
    motion: &dyn Fn(u64) -> (Place, State),
) -> CaseEnvelope {
    let robot = robot.with_payload(payload);
    let mut e = CaseEnvelope::default();
    for k in 0..n {
        let (place, state) = motion(k);
        let out = inverse_dynamics(&robot, &state);
        let d: [Demand; LEGS] = std::array::from_fn(|i| Demand {
            q: out.q[i],
            qd: out.qd[i],
            tau_lo: out.tau[i],
            tau_hi: out.tau[i],
        });
        e.add(out.status, &d, &place);
    }
    e
}

/// Relative agreement: each statistic against its own size, the signed
/// extremes against the actuator's peak |tau| (they may be near zero).
fn assert_same(a: &CaseEnvelope, b: &CaseEnvelope, what: &str) {
    assert_eq!(a.counts, b.counts, "{what}");
    for i in 0..LEGS {
        let (x, y) = (&a.actuators[i], &b.actuators[i]);
        let scale = y.peak_abs_tau;
        let close = |p: Real, q: Real, s: Real| (p - q).abs() <= 1e-12 * s;
        assert!(close(x.min_tau, y.min_tau, scale), "{what} {i} min");
        assert!(close(x.max_tau, y.max_tau, scale), "{what} {i} max");
        assert!(
            close(x.peak_abs_tau, y.peak_abs_tau, scale),
            "{what} {i} peak"
        );
        assert!(
            close(x.sum_sq_tau, y.sum_sq_tau, y.sum_sq_tau),
            "{what} {i} sum of squares"
        );
        assert!(
            close(x.peak_power, y.peak_power, y.peak_power),
            "{what} {i} power"
        );
        // Grid poses have no time (NaN), so compare its bits.
        assert_eq!(
            x.peak_place.pose, y.peak_place.pose,
            "{what} {i} peak place"
        );
        assert_eq!(
            x.peak_place.t.to_bits(),
            y.peak_place.t.to_bits(),
            "{what} {i} peak time"
        );
        assert_eq!(
            (x.q_min, x.q_max, x.peak_abs_qd),
            (y.q_min, y.q_max, y.peak_abs_qd)
        );
    }
}

#[test]
fn variants_of_a_trajectory_equal_each_variant_on_its_own() {
    let w = workload();
    let trajectory = &w.trajectories[0];
    let motion = |k: u64| {
        let (t, s) = trajectory.sample(k as usize);
        let a = s.to_array();
        (
            Place {
                t,
                pose: std::array::from_fn(|j| a[j]),
            },
            s,
        )
    };
    let n = trajectory.sample_count() as u64;
    let payloads = payloads();
    let together = payload_variant_envelopes(&PayloadVariants::new(&w.robot, &payloads), n, motion);
    assert_eq!(together.len(), payloads.len());
    for (v, p) in payloads.iter().enumerate() {
        let alone = one_by_one(&w.robot, *p, n, &motion);
        assert!(alone.ok() == n && alone.actuators[0].peak_abs_tau > 0.0);
        assert_same(&together[v], &alone, &format!("variant {v}"));
    }
}

#[test]
fn variants_of_a_grid_keep_the_statuses_of_each_pose() {
    let w = workload();
    // The box, widened in z until its top and bottom layers leave the stroke.
    let mut sweep = w.workspaces[0].clone();
    sweep.axes[2].lo = 0.9;
    sweep.axes[2].hi = 1.9;
    let lift = State {
        acceleration: Vec3::new(1.0, 0.0, 4.0),
        angular_acceleration: Vec3::new(0.0, 0.5, 2.0),
        angular_velocity: Vec3::new(0.1, 0.0, 0.3),
        ..State::default()
    };
    let motion = |k: u64| {
        let pose = sweep.pose(k);
        let a = pose.to_array();
        let state = State {
            position: pose.position,
            orientation: pose.orientation,
            ..lift
        };
        (
            Place {
                t: Real::NAN,
                pose: std::array::from_fn(|j| a[j]),
            },
            state,
        )
    };
    let payloads = payloads();
    let together = payload_variant_envelopes(
        &PayloadVariants::new(&w.robot, &payloads),
        sweep.poses(),
        motion,
    );
    for (v, p) in payloads.iter().enumerate() {
        let alone = one_by_one(&w.robot, *p, sweep.poses(), &motion);
        assert!(
            alone.ok() > 0 && alone.ok() < sweep.poses(),
            "some poses fail"
        );
        assert_same(&together[v], &alone, &format!("variant {v}"));
    }
}
