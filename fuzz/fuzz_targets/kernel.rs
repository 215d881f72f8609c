//! Any 24 floats (192 bytes, little-endian f64) as a state (18) and
//! actuator efforts (6), on each shipped robot:
//!
//! - the scalar inverse and direct dynamics never panic, and give finite
//!   numbers whenever they say `ok` and NaN efforts otherwise;
//! - the batched kernel (`pardyn_core::kernel`, UPS robots only), scalar
//!   lanes and the widest unit of this processor, never panics, keeps the
//!   same `ok` contract, and gives a sample the same result bit for bit
//!   wherever it sits in a batch (first lane of a full chunk, or alone in
//!   the padded tail), next to home states that keep their own results.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use pardyn_core::dynamics::{direct_dynamics_with, inverse_dynamics_with, Workspace};
use pardyn_core::kernel::{KernelOutput, KernelModel};
use pardyn_core::lanes::Isa;
use pardyn_core::{Robot, State, Status};

struct Shipped {
    robot: Robot,
    kernel: Option<KernelModel>,
    home: [f64; 18],
}

fn robots() -> &'static [Shipped] {
    static ROBOTS: OnceLock<Vec<Shipped>> = OnceLock::new();
    ROBOTS.get_or_init(|| {
        ["seed", "tsai2000", "industrial", "rus", "pus"]
            .iter()
            .map(|name| {
                let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join(format!("../workloads/robots/{name}.toml"));
                let text = std::fs::read_to_string(&path).expect("a shipped robot");
                let robot = Robot::from_toml_str(&text, &path).expect("a valid robot");
                let h = robot.home.unwrap_or([0.0; 6]);
                let mut home = [0.0; 18];
                home[..6].copy_from_slice(&h);
                Shipped {
                    kernel: KernelModel::new(&robot),
                    robot,
                    home,
                }
            })
            .collect()
    })
}

/// Same value, NaN equal to NaN.
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Row `k` of a kernel output: status and every value.
fn row(out: &KernelOutput, k: usize) -> (Status, Vec<f64>) {
    let values = out
        .q
        .iter()
        .chain(&out.qd)
        .chain(&out.tau)
        .map(|c| c[k])
        .chain([out.condition[k]])
        .collect();
    (out.status[k], values)
}

fn same_row(a: &(Status, Vec<f64>), b: &(Status, Vec<f64>)) -> bool {
    a.0 == b.0 && a.1.iter().zip(&b.1).all(|(x, y)| same(*x, *y))
}

fn check_kernel(kernel: &KernelModel, isa: Isa, s: &[f64; 18], home: &[f64; 18]) {
    // Lanes 0 and 9 the fuzzed state, 1..=8 home: with eight lanes the
    // first chunk mixes it with home states and the tail (9) is padded.
    const N: usize = 10;
    let columns: Vec<Vec<f64>> = (0..18)
        .map(|c| {
            (0..N)
                .map(|k| if k == 0 || k == N - 1 { s[c] } else { home[c] })
                .collect()
        })
        .collect();
    let mut out = KernelOutput::default();
    kernel.inverse(
        isa,
        std::array::from_fn(|c| columns[c].as_slice()),
        &mut out,
    );
    assert_eq!(out.len(), N);
    let mut alone = KernelOutput::default();
    let single: [Vec<f64>; 18] = std::array::from_fn(|c| vec![s[c]]);
    kernel.inverse(
        isa,
        std::array::from_fn(|c| single[c].as_slice()),
        &mut alone,
    );
    let mut home_alone = KernelOutput::default();
    let home_single: [Vec<f64>; 18] = std::array::from_fn(|c| vec![home[c]]);
    kernel.inverse(
        isa,
        std::array::from_fn(|c| home_single[c].as_slice()),
        &mut home_alone,
    );
    let fuzzed = row(&alone, 0);
    assert!(
        same_row(&row(&out, 0), &fuzzed),
        "{isa:?}: lane 0 differs from the sample alone"
    );
    assert!(
        same_row(&row(&out, N - 1), &fuzzed),
        "{isa:?}: the tail lane differs from the sample alone"
    );
    let home_row = row(&home_alone, 0);
    for k in 1..N - 1 {
        assert!(
            same_row(&row(&out, k), &home_row),
            "{isa:?}: home lane {k} changed by its neighbour"
        );
    }
    let (status, values) = fuzzed;
    if status == Status::Ok {
        // q, qd, tau (the condition number may be NaN, it is not promised).
        assert!(
            values[..18].iter().all(|v| v.is_finite()),
            "{isa:?}: ok but not finite"
        );
    } else {
        assert!(
            values[6..18].iter().all(|v| v.is_nan()),
            "{isa:?}: {status:?} but qd/tau given"
        );
    }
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
    for shipped in robots() {
        let robot = &shipped.robot;
        let out = inverse_dynamics_with(robot, &mut ws, &state);
        if out.status == Status::Ok {
            assert!(out
                .q
                .iter()
                .chain(&out.qd)
                .chain(&out.tau)
                .all(|v| v.is_finite()));
        } else {
            assert!(out.tau.iter().all(|v| v.is_nan()));
        }
        let direct = direct_dynamics_with(robot, &mut ws, &state, &tau);
        if direct.status == Status::Ok {
            assert!(direct.acceleration.iter().all(|v| v.is_finite()));
        } else {
            assert!(direct.acceleration.iter().all(|v| v.is_nan()));
        }
        if let Some(kernel) = &shipped.kernel {
            check_kernel(kernel, Isa::Scalar, &s, &shipped.home);
            let widest = Isa::detect();
            if widest != Isa::Scalar {
                check_kernel(kernel, widest, &s, &shipped.home);
            }
        }
    }
});
