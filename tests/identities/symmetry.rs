//! Symmetry.

use super::*;

/// The seed robot is symmetric under 120-degree turns and a mirror; in pure
/// vertical translation its six actuators carry equal forces.
#[test]
fn seed_in_vertical_translation_loads_every_actuator_alike() {
    let robot = load(&read_shipped("seed.toml"), "seed.toml");
    for (z, vz, az) in [
        (0.45, 0.3, -2.0),
        (0.533, -0.1, 5.0),
        (0.62, 0.8, 0.7),
        (0.75, -0.5, -9.0),
        (0.9, 0.05, 1.5),
    ] {
        let s = State {
            position: V3::new(0.0, 0.0, z),
            velocity: V3::new(0.0, 0.0, vz),
            acceleration: V3::new(0.0, 0.0, az),
            ..State::default()
        };
        let out = inverse_dynamics(&robot, &s);
        assert_eq!(out.status, Status::Ok, "z = {z}");
        let mean = out.tau.iter().sum::<f64>() / 6.0;
        for (i, t) in out.tau.iter().enumerate() {
            assert!(
                (t - mean).abs() <= REL * mean.abs(),
                "z = {z}, vz = {vz}, az = {az}: tau[{i}] = {t} vs mean {mean} ({:?})",
                out.tau
            );
        }
        let q0 = out.q[0];
        assert!(
            out.q.iter().all(|q| (q - q0).abs() <= 1e-12 * q0),
            "{:?}",
            out.q
        );
        assert!(
            out.qd
                .iter()
                .all(|qd| (qd - out.qd[0]).abs() <= 1e-12 * vz.abs()),
            "{:?}",
            out.qd
        );
    }
}
