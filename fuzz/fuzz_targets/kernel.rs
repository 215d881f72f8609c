//! Any 24 floats as a state (18) and actuator efforts (6), on each shipped
//! robot: the inverse and direct kernels never panic, and give finite
//! numbers whenever they say `ok` and none otherwise.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use pardyn::dynamics::{direct_dynamics_with, inverse_dynamics_with, Workspace};
use pardyn::{Robot, State, Status};

fn robots() -> &'static [Robot] {
    static ROBOTS: OnceLock<Vec<Robot>> = OnceLock::new();
    ROBOTS.get_or_init(|| {
        ["seed", "tsai2000", "industrial", "rus", "pus"]
            .iter()
            .map(|name| {
                let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join(format!("../workloads/robots/{name}.toml"));
                let text = std::fs::read_to_string(&path).expect("a shipped robot");
                Robot::from_toml_str(&text, &path).expect("a valid robot")
            })
            .collect()
    })
}

fuzz_target!(|data: &[u8]| {
    let mut x = [0.0f64; 24];
    for (v, bytes) in x.iter_mut().zip(data.chunks_exact(8)) {
        *v = f64::from_le_bytes(bytes.try_into().expect("8 bytes"));
    }
    let mut s = [0.0; 18];
    s.copy_from_slice(&x[..18]);
    let mut tau = [0.0; 6];
    tau.copy_from_slice(&x[18..]);
    let state = State::from_array(&s);
    let mut ws = Workspace::default();
    for robot in robots() {
        let out = inverse_dynamics_with(robot, &mut ws, &state);
        if out.status == Status::Ok {
            assert!(out.q.iter().chain(&out.qd).chain(&out.tau).all(|v| v.is_finite()));
        } else {
            assert!(out.tau.iter().all(|v| v.is_nan()));
        }
        let direct = direct_dynamics_with(robot, &mut ws, &state, &tau);
        if direct.status == Status::Ok {
            assert!(direct.acceleration.iter().all(|v| v.is_finite()));
        } else {
            assert!(direct.acceleration.iter().all(|v| v.is_nan()));
        }
    }
});
