//! `pardyn export-mjcf` without MuJoCo: every shipped robot exports, the
//! model has what docs/mjcf.md says (six legs, six loop closures, six
//! motors, the actuated joints' reference values equal to pardyn's q at
//! home), and the errors name the file. MuJoCo itself checks the model's
//! physics in `tests/python/test_mjcf.py` (run by `tests/python_tools.rs`).

use pardyn::export::mjcf::{to_mjcf, MjcfError, MjcfOptions, DEFAULT_TIMESTEP};
use pardyn::math::Vec3;
use pardyn::{inverse_dynamics, Robot, State, Status};

use crate::support::{ok, root, run, s, stderr, tmp};

const ROBOTS: [&str; 5] = ["seed", "industrial", "rus", "pus", "tsai2000"];

fn robot(name: &str) -> Robot {
    Robot::from_file(&root().join(format!("workloads/robots/{name}.toml"))).expect("robot")
}

/// The value of `attribute` in the element whose `name` is `name`, if it
/// has one.
fn attribute(xml: &str, name: &str, attribute: &str) -> Option<String> {
    let start = xml
        .find(&format!("name=\"{name}\""))
        .unwrap_or_else(|| panic!("no element named {name}"));
    let element = &xml[xml[..start].rfind('<').expect("element")..];
    let element = &element[..element.find('>').expect("end of element")];
    let key = format!(" {attribute}=\"");
    let from = element.find(&key)? + key.len();
    Some(element[from..from + element[from..].find('"').expect("quote")].to_string())
}

#[test]
fn every_shipped_robot_exports_with_its_loops_motors_and_home_joint_values() {
    for name in ROBOTS {
        let robot = robot(name);
        let home = robot.home.expect("shipped robots have a home");
        let options = MjcfOptions {
            pose: home,
            timestep: DEFAULT_TIMESTEP,
        };
        let xml = to_mjcf(&robot, &options).expect("export");
        assert_eq!(xml.matches("<connect ").count(), 6, "{name}");
        assert_eq!(xml.matches("<motor ").count(), 6, "{name}");
        assert_eq!(xml.matches("<freejoint ").count(), 1, "{name}");
        assert_eq!(xml.matches("<joint name=").count(), 18, "{name}");
        assert_eq!(
            xml.matches("<body ").count(),
            xml.matches("</body>").count()
        );
        let state = State::at_rest(
            Vec3::new(home[0], home[1], home[2]),
            Vec3::new(home[3], home[4], home[5]),
        );
        let sample = inverse_dynamics(&robot, &state);
        assert_eq!(sample.status, Status::Ok, "{name}");
        for (i, leg) in robot.legs.iter().enumerate() {
            let joint = attribute(&xml, &format!("tau_{}", i + 1), "joint").expect("joint");
            assert_eq!(joint, format!("leg{}_q{}", i + 1, leg.chain.actuated + 1));
            let value: f64 = attribute(&xml, &joint, "ref")
                .expect("ref")
                .parse()
                .expect("number");
            assert!(
                (value - sample.q[i]).abs() <= 1e-12 * sample.q[i].abs().max(1.0),
                "{name} leg {}: ref {value}, q {}",
                i + 1,
                sample.q[i]
            );
            assert_eq!(
                attribute(&xml, &joint, "range"),
                leg.stroke.map(|[lo, hi]| format!("{lo:?} {hi:?}")),
                "{name} leg {}",
                i + 1
            );
        }
    }
}

#[test]
fn a_pose_the_legs_cannot_reach_or_a_bad_step_is_an_error() {
    let robot = robot("rus");
    let far = MjcfOptions {
        pose: [0.0, 0.0, 5.0, 0.0, 0.0, 0.0],
        timestep: DEFAULT_TIMESTEP,
    };
    let error = to_mjcf(&robot, &far).expect_err("unreachable");
    assert!(
        matches!(
            error,
            MjcfError::Pose {
                status: Status::Unreachable,
                ..
            }
        ),
        "{error}"
    );
    let home = robot.home.expect("home");
    for timestep in [0.0, -1e-3, f64::NAN] {
        let bad = MjcfOptions {
            pose: home,
            timestep,
        };
        assert!(matches!(to_mjcf(&robot, &bad), Err(MjcfError::Timestep(_))));
    }
}

#[test]
fn the_model_name_is_escaped() {
    let path = root().join("workloads/robots/seed.toml");
    let text = std::fs::read_to_string(&path)
        .expect("read")
        .replace("name = \"seed\"", "name = \"a<b>&\\\"c--d\"");
    let robot = Robot::from_toml_str(&text, &path).expect("robot");
    let options = MjcfOptions {
        pose: robot.home.expect("home"),
        timestep: DEFAULT_TIMESTEP,
    };
    let xml = to_mjcf(&robot, &options).expect("export");
    assert!(
        xml.starts_with("<mujoco model=\"a&lt;b&gt;&amp;&quot;c-&#45;d\">"),
        "{xml}"
    );
    assert!(!xml.contains("a<b"));
}

#[test]
fn the_command_writes_the_file_and_names_the_robot_file_in_errors() {
    let dir = tmp();
    let out = dir.path().join("seed.xml");
    ok(run(&[
        "export-mjcf",
        "workloads/robots/seed.toml",
        "--out",
        s(&out),
    ]));
    let xml = std::fs::read_to_string(&out).expect("written");
    assert!(xml.starts_with("<mujoco model=\"seed\">") && xml.ends_with("</mujoco>\n"));
    assert_eq!(
        std::fs::read_dir(dir.path()).expect("dir").count(),
        1,
        "no temporary file is left"
    );

    // No home and no --pose.
    let text = std::fs::read_to_string(root().join("workloads/robots/seed.toml"))
        .expect("read")
        .replace("home = [0.0, 0.0, 0.533, 0.0, 0.0, 0.0]\n", "");
    let homeless = dir.path().join("homeless.toml");
    std::fs::write(&homeless, text).expect("write");
    let o = run(&[
        "export-mjcf",
        s(&homeless),
        "--out",
        s(&dir.path().join("x.xml")),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("homeless.toml") && e.contains("--pose"), "{e}");

    // A pose out of reach.
    let o = run(&[
        "export-mjcf",
        "workloads/robots/rus.toml",
        "--out",
        s(&dir.path().join("y.xml")),
        "--pose",
        "0,0,5,0,0,0",
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("rus.toml") && e.contains("unreachable"), "{e}");
    assert!(!dir.path().join("x.xml").exists() && !dir.path().join("y.xml").exists());
}
