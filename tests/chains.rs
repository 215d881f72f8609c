//! The MDH chains, every leg kind's one model (the batched kernel's UPS
//! lanes are held equal to them in `kernel`): each chain ends at its leg's
//! S-joint centre.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::identities::random::{random_robot, random_state, Kind, FULL};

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
