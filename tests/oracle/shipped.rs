//! The robots shipped in `workloads/robots/` against the oracle.
//!
//! NOTE: these tests read `workloads/robots/seed.toml` and
//! `workloads/robots/tsai2000.toml` from the repository and fail (they do not
//! skip) when a file is missing.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::generate::{nominal_state, random_state, scaled_condition};
use super::jet::*;
use super::model::{self, jacobians, within_strokes, Motion};
use super::robot::{LegKind, OracleRobot};
use super::versus_engine::{compare, engine_ok, load_engine};

fn read_shipped(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("workloads/robots")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The smallest distance of any `q_i` from its stroke's ends, as a fraction
/// of the stroke (1 without strokes; negative when outside).
fn stroke_slack(robot: &OracleRobot, q: &[f64; 6]) -> f64 {
    robot
        .legs
        .iter()
        .zip(q)
        .map(|(leg, &qi)| match leg.stroke {
            Some([lo, hi]) => (qi - lo).min(hi - qi) / (hi - lo),
            None => 1.0,
        })
        .fold(1.0, f64::min)
}

/// A zero-orientation pose straight above (or below) the base centroid,
/// chosen on a height scan as the best-conditioned one that the oracle finds
/// reachable, away from singularities and inside every stroke (preferably
/// 10% of the stroke away from its ends, and above the base).
fn find_nominal(robot: &OracleRobot, radius: f64) -> Option<[f64; 6]> {
    let mut cb = [0.0; 3];
    let mut cp = [0.0; 3];
    for leg in &robot.legs {
        let base = match &leg.kind {
            LegKind::Ups { base, .. } | LegKind::Rus { base, .. } | LegKind::Pus { base, .. } => {
                *base
            }
        };
        cb = f_add(cb, f_scale(base, 1.0 / 6.0));
        cp = f_add(cp, f_scale(leg.platform, 1.0 / 6.0));
    }
    let mut best: Option<((bool, bool, f64), [f64; 6])> = None;
    for n in -300..=300 {
        let z = n as f64 * 0.01;
        let p = f_add(f_sub(cb, cp), [0.0, 0.0, z]);
        let nominal = [p[0], p[1], p[2], 0.0, 0.0, 0.0];
        let m = Motion::from_state(&nominal_state(&nominal));
        let Ok(ev) = model::evaluate(robot, v_cst(m.p), m_cst(m.r0)) else {
            continue;
        };
        let q = ev.q.map(|x| x.c0);
        if ev.margin.iter().any(|&x| x < 0.2) || !within_strokes(robot, &q) {
            continue;
        }
        let roomy = stroke_slack(robot, &q) > 0.1;
        let Ok(jac) = jacobians(robot, &m) else {
            continue;
        };
        let c = scaled_condition(&jac.d, radius);
        // Prefer room in the strokes, then the platform above the base, then
        // conditioning.
        let score = (roomy, z > 0.0, -c);
        if c.is_finite() && best.is_none_or(|(b, _)| score > b) {
            best = Some((score, nominal));
        }
    }
    best.map(|(_, n)| n)
}

fn check_shipped(name: &str, extra_nominal: Option<[f64; 6]>) {
    let text = read_shipped(name);
    let oracle_robot = OracleRobot::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
    let engine_robot = load_engine(&text, name);
    let radius = oracle_robot
        .legs
        .iter()
        .map(|l| f_norm(l.platform))
        .fold(0.0, f64::max);
    let nominal = find_nominal(&oracle_robot, radius)
        .unwrap_or_else(|| panic!("{name}: no usable pose found on the height scan"));
    let kind_is_rus = matches!(oracle_robot.legs[0].kind, LegKind::Rus { .. });
    let mut rng = ChaCha8Rng::seed_from_u64(4001);
    let mut states = vec![nominal_state(&nominal)];
    if let Some(n) = extra_nominal {
        states.push(nominal_state(&n));
    }
    for k in 0..100 {
        states.push(random_state(&mut rng, &oracle_robot, &nominal, k % 10 == 0));
    }
    let mut worst: f64 = 0.0;
    for (n, s) in states.iter().enumerate() {
        let orc = model::inverse_dynamics(&oracle_robot, s).expect("oracle evaluates");
        let eng = engine_ok(&engine_robot, s)
            .unwrap_or_else(|| panic!("{name}: engine not ok at [{s:?}]"));
        if n == 1 && extra_nominal.is_some() {
            eprintln!(
                "{name} at {:?}: engine tau = {:?}, oracle tau = {:?}",
                &s[..6],
                eng.tau,
                orc.tau
            );
        }
        match compare(&text, &eng, &orc, s, kind_is_rus) {
            Ok(w) => worst = worst.max(w),
            Err(msg) => panic!("{name}: {msg}"),
        }
    }
    eprintln!(
        "{name}: nominal {nominal:?}, {} states agree, worst |d tau|/|tau| = {worst:.2e}",
        states.len()
    );
}

// Reads workloads/robots/seed.toml (must exist).
#[test]
fn oracle_vs_engine_shipped_seed() {
    // Also at its documented home pose p = (0, 0, 0.533), at rest.
    check_shipped("seed.toml", Some([0.0, 0.0, 0.533, 0.0, 0.0, 0.0]));
}

// Reads workloads/robots/tsai2000.toml (must exist); also at rest at Tsai's
// pose p = (-1.5, 0, 1), zero orientation.
#[test]
fn oracle_vs_engine_shipped_tsai2000() {
    check_shipped("tsai2000.toml", Some([-1.5, 0.0, 1.0, 0.0, 0.0, 0.0]));
}

// Reads workloads/robots/rus-tilted.toml (must exist): U-joint axes tilted in
// the cranks (`u_axis`); also at rest at its home.
#[test]
fn oracle_vs_engine_shipped_rus_tilted() {
    check_shipped("rus-tilted.toml", Some([0.0, 0.0, 0.34, 0.0, 0.0, 0.0]));
}
