//! Energy of simulated motions, computed by the oracle: without friction
//! and with only conservative forces (gravity and spring-like legs), the
//! kinetic plus potential energy of every body (platform and each leg
//! body) plus the legs' own potential stays constant to the integrator's
//! accuracy.

use super::jet::*;
use super::model::{evaluate, Motion};
use super::robot::OracleRobot;
use crate::simulate::{swinging_start, Springs};
use pardyn::simulate::{simulate, Method, Record, Settings};
use pardyn::Robot;

fn seed_text() -> String {
    std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("workloads/robots/seed.toml"),
    )
    .expect("seed robot")
}

/// `E` of a state (pose and twist): kinetic and gravitational energy of
/// every body, from the oracle's closed-form geometry on jets, plus the
/// springs' potential `sum k/2 (q_i - q0_i)^2 - preload q_i` (the work of
/// `tau_i = preload - k (q_i - q0_i)` is `tau_i dq_i`).
/// Returns `(E, kinetic energy)`.
fn energy(robot: &OracleRobot, springs: &Springs, s: &[f64; 18]) -> (f64, f64) {
    let (p, r) = Motion::from_state(s).curve();
    let ev = evaluate(robot, p, r).expect("the oracle evaluates the pose");
    let g = v_cst(robot.gravity);
    let mut e = 0.0;
    let mut kinetic = 0.0;
    for b in &ev.bodies {
        let cd = v_deriv(b.c);
        let kin_t = v_dot(cd, cd) * (0.5 * b.mass);
        let om = vee_j(m_mul(m_deriv(b.r), m_t(b.r)));
        let iw = m_mul(b.r, m_mul(m_cst(b.inertia), m_t(b.r)));
        let kin_r = v_dot(om, m_vec(iw, om)) * 0.5;
        let pot = v_dot(g, b.c) * (-b.mass);
        e += kin_t.c0 + kin_r.c0 + pot.c0;
        kinetic += kin_t.c0 + kin_r.c0;
    }
    for (i, q) in ev.q.iter().enumerate() {
        let dq = q.c0 - springs.rest[i];
        e += 0.5 * springs.stiffness * dq * dq - springs.preload * q.c0;
    }
    (e, kinetic)
}

/// Largest `|E(t) - E(0)|` over the rows, relative to the largest kinetic
/// energy.
fn drift(record: &Record) -> f64 {
    let oracle = OracleRobot::parse(&seed_text()).expect("oracle robot");
    let springs = Springs::seed(100.0);
    let values: Vec<(f64, f64)> = record
        .rows
        .iter()
        .map(|r| energy(&oracle, &springs, &r.state.to_array()))
        .collect();
    let scale = values.iter().map(|v| v.1).fold(0.0, f64::max);
    assert!(
        scale > 1e-5,
        "the platform moves: largest kinetic energy {scale} J"
    );
    values
        .iter()
        .map(|v| (v.0 - values[0].0).abs() / scale)
        .fold(0.0, f64::max)
}

fn run(method: Method) -> Record {
    let robot =
        Robot::from_toml_str(&seed_text(), std::path::Path::new("seed.toml")).expect("robot");
    assert!(robot
        .legs
        .iter()
        .all(|l| l.viscous == 0.0 && l.coulomb == 0.0));
    let settings = Settings {
        duration: 2.0,
        rate: 50.0,
        method,
        stop_resolution: 1e-7,
    };
    let r = simulate(
        &robot,
        &mut Springs::seed(100.0),
        &swinging_start(),
        &settings,
    )
    .expect("runs");
    assert_eq!(r.outcome, pardyn::simulate::Outcome::Ok);
    r
}

fn dopri(tol: f64) -> Method {
    Method::DormandPrince {
        relative: tol,
        absolute: tol,
        initial_step: 1e-3,
        max_step: 0.1,
    }
}

#[test]
fn energy_is_conserved_to_the_adaptive_integrators_accuracy() {
    let loose = drift(&run(dopri(1e-7)));
    let tight = drift(&run(dopri(1e-11)));
    assert!(
        tight < 1e-8,
        "relative energy drift {tight} at tolerance 1e-11"
    );
    // The drift is the integrator's: it falls with the tolerance.
    assert!(loose > 100.0 * tight, "{loose} vs {tight}");
}

#[test]
fn energy_drift_of_rk4_falls_with_the_step_to_at_least_the_fourth_power() {
    // RK4's energy error is O(h^4) in general and O(h^5) for a nearly
    // harmonic swing, where the h^5 term of |R(i h w)|^2 - 1 vanishes
    // (|R|^2 = 1 - (h w)^6 / 72 + ...): between the two.
    let coarse = drift(&run(Method::Rk4 { step: 4e-3 }));
    let fine = drift(&run(Method::Rk4 { step: 2e-3 }));
    let order = (coarse / fine).log2();
    assert!(
        (3.7..=5.3).contains(&order),
        "order {order}: {coarse} vs {fine}"
    );
    assert!(fine < 1e-5, "relative energy drift {fine} at h = 2 ms");
}
