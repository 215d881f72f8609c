//! Property tests (proptest, the short version of `fuzz/`): the robot,
//! workload and state-file parsers on randomly damaged files never panic,
//! and the per-sample kernels on arbitrary states (NaN, infinities, huge
//! values, unreachable poses) never panic and give a finite result
//! whenever they report `ok` (and none otherwise); the batched kernel
//! computes the samples the per-sample kernel computes.

use crate::support::root;
use std::path::Path;

use proptest::prelude::*;

use pardyn::dynamics::{direct_dynamics_with, inverse_dynamics_with, Workspace};
use pardyn::exec::BatchScratch;
use pardyn::kernel::KernelModel;
use pardyn::workload::Workload;
use pardyn::{Robot, State, Status};

fn shipped(path: &str) -> String {
    std::fs::read_to_string(root().join(path)).expect("a shipped file")
}

/// One damage done to a text.
#[derive(Clone, Debug)]
enum Damage {
    /// Keep the first fraction of it.
    Truncate(f64),
    /// Replace the number-like token around a fraction of the text.
    Token(f64, &'static str),
    /// Remove line `i` (mod the line count).
    DeleteLine(usize),
    /// Repeat line `i`.
    DuplicateLine(usize),
    /// Insert a line before line `i`.
    InsertLine(usize, &'static str),
}

const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-0.0",
    "\"x\"",
    "[]",
    "[1, 2]",
    "{ a = 1 }",
    "true",
    "",
    "=",
    "1e400",
    "18446744073709551616",
    "-1",
    "3.5",
    "[[legs]]",
];

const LINES: &[&str] = &[
    "unknown = 1",
    "[platform]",
    "[[legs]]",
    "[[workspaces]]",
    "[[workspaces.loads]]",
    "kind = \"static\"",
    "x = [0.1, -0.1, 3]",
    "x = [-1e9, 1e9, 1000000000]",
    "mass = nan",
    "name = \"\"",
    "\u{0}",
    "a,b,c",
    "1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20",
    "x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,ax,ay,az,dwx,dwy,dwz",
];

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (0.0..1.0f64).prop_map(Damage::Truncate),
        (0.0..1.0f64, prop::sample::select(TOKENS)).prop_map(|(f, t)| Damage::Token(f, t)),
        any::<usize>().prop_map(Damage::DeleteLine),
        any::<usize>().prop_map(Damage::DuplicateLine),
        (any::<usize>(), prop::sample::select(LINES)).prop_map(|(i, l)| Damage::InsertLine(i, l)),
    ]
}

fn boundary(text: &str, fraction: f64) -> usize {
    let mut at = ((text.len() as f64) * fraction) as usize;
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn apply(text: &str, damage: &Damage) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    let n = lines.len().max(1);
    match damage {
        Damage::Truncate(f) => text[..boundary(text, *f)].to_string(),
        Damage::Token(f, token) => {
            let at = boundary(text, *f);
            let numeric = |c: char| c.is_ascii_alphanumeric() || "+-.".contains(c);
            let start = text[..at].rfind(|c| !numeric(c)).map_or(0, |i| i + 1);
            let end = text[at..]
                .find(|c| !numeric(c))
                .map_or(text.len(), |i| at + i);
            format!("{}{token}{}", &text[..start], &text[end..])
        }
        Damage::DeleteLine(i) => {
            if !lines.is_empty() {
                lines.remove(i % n);
            }
            lines.join("\n")
        }
        Damage::DuplicateLine(i) => {
            if let Some(line) = lines.get(i % n).copied() {
                lines.insert(i % n, line);
            }
            lines.join("\n")
        }
        Damage::InsertLine(i, line) => {
            lines.insert(i % n, line);
            lines.join("\n")
        }
    }
}

fn damaged(text: &str, damages: &[Damage]) -> String {
    damages.iter().fold(text.to_string(), |t, d| apply(&t, d))
}

/// A float that is sometimes not a reasonable one.
fn wild(reasonable: std::ops::Range<f64>) -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => reasonable,
        1 => prop::sample::select(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300, 0.0][..]),
        1 => any::<f64>(),
    ]
}

fn state() -> impl Strategy<Value = [f64; 18]> {
    let pose = (
        wild(-0.3..0.3),
        wild(-0.3..0.3),
        wild(0.0..1.2),
        wild(-0.6..0.6),
        wild(-0.6..0.6),
        wild(-3.2..3.2),
    );
    let motion = prop::array::uniform12(wild(-5.0..5.0));
    (pose, motion).prop_map(|((x, y, z, r, p, w), m)| {
        let mut s = [0.0; 18];
        s[..6].copy_from_slice(&[x, y, z, r, p, w]);
        s[6..].copy_from_slice(&m);
        s
    })
}

fn robots() -> Vec<Robot> {
    ["seed", "tsai2000", "industrial", "rus", "pus"]
        .iter()
        .map(|name| {
            let path = root().join(format!("workloads/robots/{name}.toml"));
            Robot::from_toml_str(&shipped(&format!("workloads/robots/{name}.toml")), &path)
                .expect("a shipped robot")
        })
        .collect()
}

/// 256 cases each in CI; `PROPTEST_CASES=N` for a longer run.
fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|n| n.parse().ok())
            .unwrap_or(256),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn the_robot_parser_never_panics(damages in prop::collection::vec(damage(), 1..4)) {
        let text = damaged(&shipped("workloads/robots/seed.toml"), &damages);
        let _ = Robot::from_toml_str(&text, Path::new("damaged.toml"));
    }

    #[test]
    fn the_workload_parser_never_panics(damages in prop::collection::vec(damage(), 1..4)) {
        // Next to the shipped robots, so that `robot = ...` resolves.
        let path = root().join("workloads/damaged.toml");
        for name in ["workspace-map", "seed-paper", "sizing-industrial"] {
            let text = damaged(&shipped(&format!("workloads/{name}.toml")), &damages);
            let _ = Workload::from_toml_str(&text, &path, &pardyn::io::TableFiles);
        }
    }

    #[test]
    fn the_state_reader_never_panics(damages in prop::collection::vec(damage(), 1..4)) {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("states.csv");
        let text = shipped("workloads/states/seed-paper.csv");
        let head: String = text.lines().take(20).map(|l| format!("{l}\n")).collect();
        std::fs::write(&path, damaged(&head, &damages)).expect("write");
        if let Ok(table) = pardyn::io::read_states(&path) {
            prop_assert!(table.rows <= 40);
        }
    }

    #[test]
    fn the_kernels_give_finite_results_or_a_status(s in state(), tau in prop::array::uniform6(wild(-100.0..100.0))) {
        let state = State::from_array(&s);
        let mut ws = Workspace::default();
        for robot in robots() {
            let out = inverse_dynamics_with(&robot, &mut ws, &state);
            if out.status == Status::Ok {
                prop_assert!(out.q.iter().chain(&out.qd).chain(&out.tau).all(|x| x.is_finite()),
                    "{}: ok with {out:?} at {s:?}", robot.name);
            } else {
                prop_assert!(out.tau.iter().all(|x| x.is_nan()), "{}: {:?} with {:?}", robot.name, out.status, out.tau);
            }
            let direct = direct_dynamics_with(&robot, &mut ws, &state, &tau);
            if direct.status == Status::Ok {
                prop_assert!(direct.acceleration.iter().all(|x| x.is_finite()),
                    "{}: ok with {direct:?} at {s:?}, tau {tau:?}", robot.name);
            } else {
                prop_assert!(direct.acceleration.iter().all(|x| x.is_nan()));
            }
        }
    }

    #[test]
    fn the_batched_kernel_gives_finite_results_or_a_status(states in prop::collection::vec(state(), 1..19)) {
        // 1 to 18 states: whole and partial SIMD lanes of every width.
        let mut batch = BatchScratch::default();
        for robot in robots() {
            let Some(model) = KernelModel::new(&robot) else {
                continue;
            };
            batch.resize(states.len());
            for (row, s) in states.iter().enumerate() {
                batch.set(row, &State::from_array(s));
            }
            batch.run(&model, pardyn::kernel::Condition::Exact);
            let o = &batch.out;
            for (row, s) in states.iter().enumerate() {
                let values = (0..6).flat_map(|i| [o.q[i][row], o.qd[i][row], o.tau[i][row]]);
                if o.status[row] == Status::Ok {
                    prop_assert!(values.clone().all(f64::is_finite) && o.condition[row].is_finite(),
                        "{}: ok with a non-finite result at {s:?}", robot.name);
                } else {
                    prop_assert!((0..6).all(|i| o.tau[i][row].is_nan()),
                        "{}: {:?} with efforts at {s:?}", robot.name, o.status[row]);
                }
                // Both kernels compute the same samples. (Which reason they
                // give for one they cannot compute may differ at absurd
                // poses: at x = 1e300 the scalar kernel says
                // singular_ujoint and the batched one singular_jacobian.
                // And within a few orders of the largest float, where
                // one's efforts are about 1e308, the other's intermediates
                // may overflow first: the two orders of operations differ.)
                let scalar = pardyn::inverse_dynamics(&robot, &State::from_array(s));
                let huge = |tau: [f64; 6]| tau.iter().any(|t| t.abs() > 1e300);
                let batched: [f64; 6] = std::array::from_fn(|i| o.tau[i][row]);
                let near_overflow = (scalar.status == Status::Ok && huge(scalar.tau))
                    || (o.status[row] == Status::Ok && huge(batched));
                if !near_overflow {
                    prop_assert_eq!(scalar.status == Status::Ok, o.status[row] == Status::Ok,
                        "{}: {:?} and {:?} at {:?}", robot.name, scalar.status, o.status[row], s);
                }
            }
        }
    }
}
