//! The command line on the shipped robots with fewer than six degrees of
//! freedom: one column per actuator, direct of inverse through files, a
//! simulation driven by the inverse model's forces, and clear refusals.

use arrow::array::{Array, Float64Array, StringArray};

use pardyn::workload::Workload;

use crate::support::{ok, read_parquet, root, run, s, stderr, tmp};

fn robot(name: &str) -> String {
    root()
        .join("workloads/robots")
        .join(name)
        .display()
        .to_string()
}

/// A shipped workload's text with its robot named by absolute path, so
/// that it runs from a scratch folder.
fn shipped_workload(name: &str, robot_name: &str) -> String {
    std::fs::read_to_string(root().join("workloads").join(name))
        .expect("shipped workload")
        .replace(
            &format!("robot = \"robots/{robot_name}\""),
            &format!("robot = {:?}", robot(robot_name)),
        )
}

/// States translating the 3-UPU about its home, and one that turns.
fn write_states(path: &std::path::Path) {
    let mut text = String::from("x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,ax,ay,az,dwx,dwy,dwz\n");
    for k in 0..8 {
        let f = k as f64;
        let row = [
            0.01 * f - 0.04,
            0.03 - 0.005 * f,
            0.42 + 0.01 * f,
            0.0,
            0.0,
            0.0,
            0.1 * (f - 3.0),
            -0.05 * f,
            0.2,
            0.0,
            0.0,
            0.0,
            1.0 - 0.3 * f,
            0.5,
            -2.0 + 0.4 * f,
            0.0,
            0.0,
            0.0,
        ];
        let cells: Vec<String> = row.iter().map(|x| format!("{x:?}")).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    text.push_str("0,0,0.45,0.01,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n");
    std::fs::write(path, text).expect("write states");
}

fn column<'a>(batch: &'a arrow::record_batch::RecordBatch, name: &str) -> &'a Float64Array {
    batch
        .column_by_name(name)
        .unwrap_or_else(|| panic!("column {name}"))
        .as_any()
        .downcast_ref::<Float64Array>()
        .expect("float column")
}

#[test]
fn inverse_and_direct_write_one_column_per_actuator_and_invert_each_other() {
    let dir = tmp();
    let states = dir.path().join("states.csv");
    write_states(&states);
    let inv = dir.path().join("inv.parquet");
    let r = robot("tsai-3upu.toml");
    // One of nine rows turns: not ok, so the exit code says some failed.
    let out = run(&[
        "inverse",
        "--robot",
        &r,
        "--states",
        s(&states),
        "--out",
        s(&inv),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let batch = read_parquet(&inv);
    let names: Vec<String> = batch
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert_eq!(
        names[18..],
        ["q_1", "q_2", "q_3", "qd_1", "qd_2", "qd_3", "tau_1", "tau_2", "tau_3", "status"]
    );
    let status = batch
        .column_by_name("status")
        .expect("status")
        .as_any()
        .downcast_ref::<StringArray>()
        .expect("strings");
    assert_eq!(status.value(8), "unreachable");
    assert!(column(&batch, "tau_1").is_null(8));
    assert!((0..8).all(|k| status.value(k) == "ok"));

    let acc = dir.path().join("acc.parquet");
    let out = run(&[
        "direct",
        "--robot",
        &r,
        "--states",
        s(&states),
        "--tau",
        s(&inv),
        "--out",
        s(&acc),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let back = read_parquet(&acc);
    for k in 0..8 {
        let (ax, az) = (column(&back, "ax").value(k), column(&back, "az").value(k));
        let f = k as f64;
        assert!((ax - (1.0 - 0.3 * f)).abs() < 1e-12, "row {k}: ax {ax}");
        assert!((az - (-2.0 + 0.4 * f)).abs() < 1e-12, "row {k}: az {az}");
        assert_eq!(column(&back, "dwx").value(k), 0.0);
    }
}

#[test]
fn a_reduced_robot_follows_its_inverse_forces_open_loop() {
    let dir = tmp();
    let workload = dir.path().join("tsai.toml");
    let text = shipped_workload("tsai-3upu.toml", "tsai-3upu.toml");
    let simulation = "\n[[simulations]]\nname = \"open\"\nduration = 1.0\nrate = 100.0\n\
                      integrator = \"dopri5\"\ntolerance = 1e-11\n\n[simulations.forces]\n\
                      kind = \"inverse\"\ntrajectory = \"helix\"\n";
    std::fs::write(&workload, format!("{text}{simulation}")).expect("write workload");
    let out_dir = dir.path().join("out");
    ok(run(&[
        "simulate",
        s(&workload),
        "--out",
        s(&out_dir),
        "--quiet",
        "--no-plots",
    ]));
    let batch = read_parquet(&out_dir.join("simulation.parquet"));
    assert!(batch.column_by_name("tau_4").is_none());
    for name in ["roll", "pitch", "yaw", "wx", "wy", "wz"] {
        let c = column(&batch, name);
        assert!((0..c.len()).all(|k| c.value(k) == 0.0), "{name} moved");
    }
    // The plant, driven by the inverse model's forces, stays on the helix
    // it was computed for (integrated to 1e-11).
    let reference =
        Workload::from_file(&workload, &pardyn::io::TableFiles).unwrap_or_else(|e| panic!("{e}"));
    let helix = &reference.trajectories[0];
    let t = column(&batch, "t");
    assert_eq!(t.len(), 101);
    for k in 0..t.len() {
        let want = helix.state_at(t.value(k)).position;
        for (j, name) in ["x", "y", "z"].iter().enumerate() {
            let got = column(&batch, name).value(k);
            assert!(
                (got - want[j]).abs() < 1e-9,
                "t = {}: {name} {got} vs {}",
                t.value(k),
                want[j]
            );
        }
    }
}

#[test]
fn mjcf_export_gives_each_platform_u_joint_a_cross_and_a_second_connect() {
    let dir = tmp();
    let path = dir.path().join("d.xml");
    let out = run(&["export-mjcf", &robot("delta.toml"), "--out", s(&path)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let xml = std::fs::read_to_string(&path).expect("read the model");
    for n in 1..=3 {
        for needle in [
            format!("<body name=\"leg{n}_cross\""),
            format!("<joint name=\"leg{n}_u\" type=\"hinge\""),
            format!("<connect name=\"leg{n}_s\""),
            format!("<connect name=\"leg{n}_u\" body1=\"platform\" body2=\"leg{n}_cross\""),
            format!("<motor name=\"tau_{n}\""),
        ] {
            assert!(xml.contains(&needle), "no `{needle}` in\n{xml}");
        }
    }
    assert!(!xml.contains("leg4"), "{xml}");
    assert_eq!(xml.matches("<connect ").count(), 6, "{xml}");
}

#[test]
fn sweeping_a_fixed_coordinate_is_refused() {
    let dir = tmp();
    let workload = dir.path().join("delta.toml");
    let text = shipped_workload("delta-pick.toml", "delta.toml").replace(
        "z = [-0.42, -0.30, 7]",
        "z = [-0.42, -0.30, 7]\nyaw = [-0.1, 0.1, 3]",
    );
    std::fs::write(&workload, text).expect("write workload");
    let out = run(&["run", s(&workload), "--out", s(&dir.path().join("o"))]);
    assert_eq!(out.status.code(), Some(1));
    let message = stderr(&out);
    assert!(
        message.contains("workspaces[1].yaw")
            && message.contains("not one of the robot's degrees of freedom"),
        "{message}"
    );
}

#[test]
fn check_names_the_degrees_of_freedom_and_three_efforts() {
    let out = ok(run(&["check", &robot("delta.toml")]));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(text.contains("dof        x, y, z (3 actuators"), "{text}");
    assert!(text.contains("tau_3 ="), "{text}");
    assert!(!text.contains("tau_4"), "{text}");
}

/// Malformed `dof` and platform joints: exit code 1 and the field named.
#[test]
fn malformed_degrees_of_freedom_name_the_field() {
    let text = std::fs::read_to_string(robot("tsai-3upu.toml")).expect("shipped robot");
    let dof = "dof = [\"x\", \"y\", \"z\"]";
    let cases = [
        (
            text.replace(dof, "dof = \"x\""),
            "`dof`: expected an array of strings",
        ),
        (
            text.replace(dof, "dof = [\"x\", 3, \"z\"]"),
            "`dof[1]`: expected a string",
        ),
        (
            text.replace(dof, "dof = [\"x\", \"y\", \"w\"]"),
            "unknown coordinate `w`",
        ),
        (
            text.replace(dof, "dof = [\"x\", \"y\", \"y\"]"),
            "`y` is named twice",
        ),
        (
            text.replace(dof, "dof = [\"x\", \"roll\", \"yaw\"]"),
            "two free angles",
        ),
        (
            text.replacen("platform_joint = \"U\"", "platform_joint = \"X\"", 1),
            "`legs[1].platform_joint`: unknown joint `X`",
        ),
        (
            text.replacen("home = [0.0, 0.0, 0.45, 0.0, 0.0, 0.0]\n", "", 1),
            "needs `home`",
        ),
    ];
    let dir = tmp();
    for (bad, expected) in cases {
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, &bad).expect("write robot");
        let out = run(&["check", s(&path)]);
        assert_eq!(out.status.code(), Some(1), "{expected}");
        assert!(
            stderr(&out).contains(expected),
            "{expected}: {}",
            stderr(&out)
        );
    }
}
