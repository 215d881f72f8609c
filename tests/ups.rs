//! The closed-form UPS path (the kernel's default for UPS legs) against the
//! general MDH chain path with recursive Newton-Euler, on random robots and
//! states: equal to 1e-12 relative, statuses and joint variables included.

use pardyn::dynamics::{inverse_dynamics_with, Workspace};
use pardyn::kinematics::RobotGeometry;
use pardyn::math::Vec3;
use pardyn::{State, Status};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::identities::random::{random_robot, random_state, Kind, FULL};

fn chain_workspace() -> Workspace {
    Workspace {
        geometry: RobotGeometry {
            chain_only: true,
            ..RobotGeometry::default()
        },
    }
}

#[test]
fn closed_form_ups_equals_the_chain_path_to_1e_12() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let (mut closed, mut chain) = (Workspace::default(), chain_workspace());
    let mut compared = 0;
    for _ in 0..60 {
        let spec = random_robot(&mut rng, Kind::Ups, FULL);
        let robot = spec.robot();
        for k in 0..8 {
            let state = random_state(&mut rng, &spec, &robot, k == 0);
            let a = inverse_dynamics_with(&robot, &mut closed, &state);
            let b = inverse_dynamics_with(&robot, &mut chain, &state);
            assert!(
                closed.geometry.legs.iter().all(|l| l.closed),
                "UPS legs take the closed form"
            );
            assert!(chain.geometry.legs.iter().all(|l| !l.closed));
            assert_eq!(a.status, Status::Ok);
            assert_eq!(b.status, Status::Ok);
            let scale = b.tau.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            for i in 0..6 {
                assert!(
                    (a.tau[i] - b.tau[i]).abs() <= 1e-12 * scale,
                    "tau {:?} vs {:?}",
                    a.tau,
                    b.tau
                );
                assert!((a.q[i] - b.q[i]).abs() <= 1e-12 * b.q[i].abs());
                let qd_scale = b.qd.iter().fold(1e-300_f64, |m, x| m.max(x.abs()));
                assert!((a.qd[i] - b.qd[i]).abs() <= 1e-12 * qd_scale);
            }
            compared += 1;
        }
    }
    assert_eq!(compared, 480);
}

#[test]
fn closed_form_ups_reports_the_same_statuses_and_q() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/workloads/robots/seed.toml");
    let robot = pardyn::Robot::from_file(std::path::Path::new(path)).expect("seed");
    let (mut closed, mut chain) = (Workspace::default(), chain_workspace());
    let poses = [
        [0.0, 0.0, 0.533, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.5, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.3, 0.0, 0.2, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.533, 0.0, 0.0, 1.2],
        [f64::NAN, 0.0, 0.533, 0.0, 0.0, 0.0],
    ];
    let mut statuses = Vec::new();
    for p in poses {
        let s = State::at_rest(Vec3::new(p[0], p[1], p[2]), Vec3::new(p[3], p[4], p[5]));
        let a = inverse_dynamics_with(&robot, &mut closed, &s);
        let b = inverse_dynamics_with(&robot, &mut chain, &s);
        assert_eq!(a.status, b.status, "pose {p:?}");
        for i in 0..6 {
            assert!(a.q[i].is_nan() == b.q[i].is_nan());
            if !a.q[i].is_nan() {
                assert!((a.q[i] - b.q[i]).abs() <= 1e-12);
            }
        }
        statuses.push(a.status);
    }
    assert!(statuses.contains(&Status::OutOfStroke) && statuses.contains(&Status::NonFinite));
}

#[test]
fn every_kinds_mdh_chain_ends_at_its_s_joint_centre() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for kind in Kind::ALL {
        for _ in 0..10 {
            let spec = random_robot(&mut rng, kind, FULL);
            let robot = spec.robot();
            let state = random_state(&mut rng, &spec, &robot, true);
            let g = pardyn::kinematics::robot_geometry(&robot, &state)
                .geometry
                .expect("a well-posed state");
            let r = state.rotation();
            for (leg, lg) in robot.legs.iter().zip(&g.legs) {
                let b = state.position + r * leg.platform_point;
                assert!((lg.end_point(&leg.chain) - b).norm() < 1e-12, "{kind:?}");
            }
        }
    }
}
