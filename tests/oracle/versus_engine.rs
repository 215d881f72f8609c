//! The engine (Khalil's structural decomposition, Newton-Euler over the
//! legs) against the oracle (closed-form geometry on jets + virtual work) on
//! seeded random robots of every leg kind, and the engine's output against
//! the oracle's energy balance.

use std::path::Path;

use pardyn::{inverse_dynamics, Robot, State, Status};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::generate::{random_robot, random_state, scaled_condition, Kind};
use super::model;
use super::robot::OracleRobot;
use super::self_checks::TSAI2000;

/// Relative tolerance of every engine-vs-oracle comparison.
pub const REL: f64 = 1e-9;

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn fmt_state(s: &[f64; 18]) -> String {
    let v: Vec<String> = s.iter().map(|x| format!("{x:?}")).collect();
    v.join(", ")
}

/// Engine output for one state, `None` unless its status is `ok`.
pub struct EngineOk {
    pub q: [f64; 6],
    pub qd: [f64; 6],
    pub tau: [f64; 6],
}

pub fn engine_ok(robot: &Robot, s: &[f64; 18]) -> Option<EngineOk> {
    let out = inverse_dynamics(robot, &State::from_array(s));
    if matches!(out.status, Status::Ok) {
        Some(EngineOk {
            q: out.q,
            qd: out.qd,
            tau: out.tau,
        })
    } else {
        eprintln!("engine status {:?} at state [{}]", out.status, fmt_state(s));
        None
    }
}

pub fn load_engine(text: &str, name: &str) -> Robot {
    Robot::from_toml_str(text, Path::new(name))
        .unwrap_or_else(|e| panic!("engine rejects {name}: {e}\n{text}"))
}

/// Difference of two angles or lengths; RUS angles are compared modulo 2 pi.
fn diff(a: f64, b: f64, angle: bool) -> f64 {
    if angle {
        let d = a - b;
        d.sin().atan2(d.cos())
    } else {
        a - b
    }
}

/// Compares engine and oracle on one sample; on disagreement returns a full
/// description (robot TOML, state, both vectors).
pub fn compare(
    text: &str,
    engine: &EngineOk,
    oracle: &model::Solution,
    s: &[f64; 18],
    angles: bool,
) -> Result<f64, String> {
    let tn = norm(&oracle.tau);
    let qn = norm(&oracle.q);
    let qdn = norm(&oracle.qd);
    let mut worst: f64 = 0.0;
    let mut bad = Vec::new();
    for i in 0..6 {
        let dt = (engine.tau[i] - oracle.tau[i]).abs();
        let dq = diff(engine.q[i], oracle.q[i], angles).abs();
        let dqd = (engine.qd[i] - oracle.qd[i]).abs();
        worst = worst.max(dt / tn.max(1e-300));
        if dt.is_nan() || dt > REL * tn {
            bad.push(format!("tau[{i}]: |d| = {dt:.3e} > {:.3e}", REL * tn));
        }
        if dq.is_nan() || dq > REL * qn + 1e-12 {
            bad.push(format!("q[{i}]: |d| = {dq:.3e}"));
        }
        if dqd.is_nan() || dqd > REL * qdn + 1e-12 {
            bad.push(format!("qd[{i}]: |d| = {dqd:.3e}"));
        }
    }
    if bad.is_empty() {
        Ok(worst)
    } else {
        Err(format!(
            "engine and oracle disagree: {}\nstate = [{}]\nengine tau = {:?}\noracle tau = {:?}\n\
             engine q = {:?}\noracle q = {:?}\nengine qd = {:?}\noracle qd = {:?}\nrobot:\n{text}",
            bad.join("; "),
            fmt_state(s),
            engine.tau,
            oracle.tau,
            engine.q,
            oracle.q,
            engine.qd,
            oracle.qd
        ))
    }
}

/// 50 robots x 4 states of one kind (one state in ten at rest).
fn run_kind(kind: Kind, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut total, mut ok) = (0usize, 0usize);
    let mut worst: f64 = 0.0;
    let mut worst_cond: f64 = 0.0;
    let mut failures = Vec::new();
    for r in 0..50 {
        let g = random_robot(&mut rng, kind);
        let oracle_robot = OracleRobot::parse(&g.toml).expect("oracle parses its robot");
        let engine_robot = load_engine(&g.toml, &format!("random-{kind:?}-{r}.toml"));
        for _ in 0..4 {
            let at_rest = rng.random_bool(0.1);
            let s = random_state(&mut rng, &oracle_robot, &g.nominal, at_rest);
            total += 1;
            let orc = model::inverse_dynamics(&oracle_robot, &s).expect("oracle evaluates");
            worst_cond = worst_cond.max(scaled_condition(&orc.d, g.radius));
            let Some(eng) = engine_ok(&engine_robot, &s) else {
                continue;
            };
            ok += 1;
            match compare(&g.toml, &eng, &orc, &s, kind.is_rus()) {
                Ok(w) => worst = worst.max(w),
                Err(msg) => failures.push(msg),
            }
        }
    }
    eprintln!(
        "{kind:?}: {ok}/{total} engine ok, {} disagreements, worst |d tau|/|tau| = {worst:.2e}, \
         worst scaled cond(D) = {worst_cond:.1}",
        failures.len()
    );
    assert!(
        ok * 10 >= total * 9,
        "{kind:?}: only {ok} of {total} samples are ok in the engine"
    );
    if let Some(first) = failures.first() {
        panic!(
            "{kind:?}: {} of {ok} samples disagree; first:\n{first}",
            failures.len()
        );
    }
}

#[test]
fn oracle_vs_engine_ups() {
    run_kind(Kind::Ups, 1001);
}

#[test]
fn oracle_vs_engine_rus() {
    run_kind(Kind::Rus, 1002);
}

#[test]
fn oracle_vs_engine_pus() {
    run_kind(Kind::Pus, 1003);
}

/// RUS legs whose U-joint's first axis is tilted in the crank (`u_axis`).
#[test]
fn oracle_vs_engine_rus_tilted() {
    run_kind(Kind::RusTilted, 1004);
}

/// The engine's own output satisfies the oracle's energy balance:
/// `sum (tau_i - friction_i(qd_i)) qd_i = dE/dt - P_ext`, to `REL` of
/// `|tau - friction| |qd|` (a bound on every such sum).
fn power_kind(kind: Kind, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut total, mut ok) = (0usize, 0usize);
    let mut worst: f64 = 0.0;
    for r in 0..50 {
        let g = random_robot(&mut rng, kind);
        let oracle_robot = OracleRobot::parse(&g.toml).expect("oracle parses its robot");
        let engine_robot = load_engine(&g.toml, &format!("power-{kind:?}-{r}.toml"));
        for _ in 0..4 {
            let s = random_state(&mut rng, &oracle_robot, &g.nominal, false);
            total += 1;
            let Some(eng) = engine_ok(&engine_robot, &s) else {
                continue;
            };
            ok += 1;
            let fr = model::friction(&oracle_robot, &eng.qd);
            let rigid: Vec<f64> = (0..6).map(|i| eng.tau[i] - fr[i]).collect();
            let lhs: f64 = (0..6).map(|i| rigid[i] * eng.qd[i]).sum();
            let pw = model::power(&oracle_robot, &s).expect("oracle evaluates");
            let rhs = pw.de_dt - pw.p_ext;
            let scale = norm(&rigid) * norm(&eng.qd);
            let rel = (lhs - rhs).abs() / scale;
            worst = worst.max(rel);
            assert!(
                rel <= REL,
                "{kind:?}: engine power {lhs} vs oracle dE/dt - P_ext {rhs} (scale {scale})\n\
                 state = [{}]\nengine tau = {:?}\nengine qd = {:?}\nrobot:\n{}",
                fmt_state(&s),
                eng.tau,
                eng.qd,
                g.toml
            );
        }
    }
    eprintln!("{kind:?} power balance: {ok}/{total} ok, worst relative residual {worst:.2e}");
    assert!(
        ok * 10 >= total * 9,
        "{kind:?}: only {ok} of {total} samples are ok in the engine"
    );
}

#[test]
fn oracle_power_balance_of_engine_ups() {
    power_kind(Kind::Ups, 2001);
}

#[test]
fn oracle_power_balance_of_engine_rus() {
    power_kind(Kind::Rus, 2002);
}

#[test]
fn oracle_power_balance_of_engine_pus() {
    power_kind(Kind::Pus, 2003);
}

#[test]
fn oracle_power_balance_of_engine_rus_tilted() {
    power_kind(Kind::RusTilted, 2004);
}

/// Tsai's example (embedded TOML): the engine at rest and moving near the
/// published pose agrees with the oracle.
#[test]
fn oracle_vs_engine_tsai2000_embedded() {
    let oracle_robot = OracleRobot::parse(TSAI2000).unwrap();
    let engine_robot = load_engine(TSAI2000, "tsai2000-embedded.toml");
    let mut rng = ChaCha8Rng::seed_from_u64(3001);
    let nominal = [-1.5, 0.0, 1.0, 0.0, 0.0, 0.0];
    for n in 0..50 {
        let s = if n == 0 {
            super::generate::nominal_state(&nominal)
        } else {
            random_state(&mut rng, &oracle_robot, &nominal, n % 10 == 0)
        };
        let orc = model::inverse_dynamics(&oracle_robot, &s).unwrap();
        let eng = engine_ok(&engine_robot, &s).expect("engine ok on Tsai's robot");
        if let Err(msg) = compare(TSAI2000, &eng, &orc, &s, false) {
            panic!("{msg}");
        }
    }
}
