//! Shipped robots' static forces.

use super::*;

/// A regression pin of the shipped seed robot (1.65 N per actuator at home
/// is what this engine gave when the robot was shipped); the independent
/// check of the value is the oracle's (`tests/oracle`).
#[test]
fn regression_pin_seed_robot_holds_1_65_n_per_actuator_at_home() {
    let robot = load(&read_shipped("seed.toml"), "seed.toml");
    let s = State::at_rest(V3::new(0.0, 0.0, 0.533), V3::zeros());
    let out = inverse_dynamics(&robot, &s);
    assert_eq!(out.status, Status::Ok);
    for (i, t) in out.tau.iter().enumerate() {
        assert!(
            (t - 1.65).abs() <= REL * 1.65,
            "tau[{i}] = {t}, expected 1.65 N"
        );
    }
}

#[test]
fn tsai2000_static_forces_at_the_published_pose() {
    let robot = load(&read_shipped("tsai2000.toml"), "tsai2000.toml");
    let s = State::at_rest(V3::new(-1.5, 0.0, 1.0), V3::zeros());
    let out = inverse_dynamics(&robot, &s);
    assert_eq!(out.status, Status::Ok);
    for (i, t) in out.tau.iter().enumerate() {
        assert!(
            (7.2154..=7.2178).contains(t),
            "tau[{i}] = {t} N, expected 7.2154..7.2178 ({:?})",
            out.tau
        );
    }
}
