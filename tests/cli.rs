//! The `pardyn` command on real files: outputs, messages, exit codes, and
//! no output left behind when a command fails.

use crate::support::{root, run as pardyn, stderr};
use std::path::Path;
use std::process::{Command, Output};

const SEED: &str = "workloads/robots/seed.toml";

/// `pardyn inverse` of the seed robot on `states`, into `out`.
fn inverse(states: &str, out: &Path) -> Output {
    pardyn(&[
        "inverse",
        "-r",
        SEED,
        "-s",
        states,
        "-o",
        out.to_str().expect("utf8"),
    ])
}
const HEADER: &str = "x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,ax,ay,az,dwx,dwy,dwz";

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path.display().to_string()
}

#[test]
fn inverse_writes_one_row_per_state_in_order() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("f.csv");
    let o = pardyn(&[
        "inverse",
        "--robot",
        SEED,
        "--states",
        "workloads/states/seed-paper.csv",
        "--out",
        out.to_str().expect("utf8"),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).expect("output");
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    assert!(
        header.starts_with("t,x,y,z,"),
        "input columns first: {header}"
    );
    assert!(header.ends_with("tau_5,tau_6,status"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 401);
    assert!(rows[100].starts_with("1.0,"), "rows keep the input order");
    assert!(rows.iter().all(|r| r.ends_with(",ok")));
}

/// A regression pin of the shipped seed robot through `pardyn check`.
#[test]
fn regression_pin_check_prints_the_seed_robots_static_forces() {
    let o = pardyn(&["check", SEED]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(text.matches("1.650000 N").count(), 6, "{text}");
}

#[test]
fn a_bad_state_file_is_an_error_naming_row_and_column_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let good = "0,0,0.533,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0";
    for (name, text, expected) in [
        (
            "notnum.csv",
            format!("{HEADER}\n{good}\n0,0,abc,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n"),
            "row 2, column `z`",
        ),
        (
            "ragged.csv",
            format!("{HEADER}\n{good}\n0,0,0.533\n"),
            "row 2 has 3 fields",
        ),
        (
            "missing.csv",
            "x,y,z\n0,0,0.5\n".to_string(),
            "missing column `roll`",
        ),
    ] {
        let states = write(dir.path(), name, &text);
        let out = dir.path().join(format!("{name}.out.parquet"));
        let o = inverse(&states, &out);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(expected), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(name), "the message names the file");
        assert!(!out.exists(), "{name}: no output file");
        let leftovers: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
            .collect();
        assert!(leftovers.is_empty(), "no temporary file is left");
    }
}

#[test]
fn samples_that_cannot_be_computed_are_null_with_a_reason_and_exit_code_3() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = format!(
        "{HEADER}\n0,0,0.533,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\nnan,0,0.533,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n0,0,1.5,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n"
    );
    let states = write(dir.path(), "mixed.csv", &text);
    let out = dir.path().join("mixed.out.csv");
    let o = inverse(&states, &out);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 non_finite") && stderr(&o).contains("1 out_of_stroke"));
    let text = std::fs::read_to_string(&out).expect("output");
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert!(rows[0].ends_with(",ok"));
    assert!(
        rows[1].ends_with(",,,,,,,non_finite"),
        "null efforts: {}",
        rows[1]
    );
    assert!(
        rows[2].ends_with(",,,,,,,out_of_stroke"),
        "null efforts: {}",
        rows[2]
    );
    // The failed rows' empty efforts fed back to `direct` are non-finite samples.
    let accel = dir.path().join("mixed.accel.csv");
    let o = pardyn(&[
        "direct",
        "-r",
        SEED,
        "-s",
        &states,
        "--tau",
        out.to_str().expect("utf8"),
        "-o",
        accel.to_str().expect("utf8"),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let text = std::fs::read_to_string(&accel).expect("output");
    let status: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap_or(""))
        .collect();
    assert_eq!(status, ["ok", "non_finite", "non_finite"]);
}

#[test]
fn a_bad_robot_file_names_file_and_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(root().join(SEED))
        .expect("seed")
        .replacen("mass = 0.020", "masss = 0.020", 1);
    let robot = write(dir.path(), "typo.toml", &text);
    let o = pardyn(&["check", &robot]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("typo.toml")
            && e.contains("legs[1].cylinder.mass`")
            && e.contains("is `masss` a typo"),
        "{e}"
    );
}

#[test]
fn direct_inverts_inverse_through_files() {
    let dir = tempfile::tempdir().expect("tempdir");
    let forces = dir.path().join("forces.parquet");
    let accel = dir.path().join("accel.csv");
    let f = forces.to_str().expect("utf8");
    let o = pardyn(&[
        "inverse",
        "-r",
        SEED,
        "-s",
        "workloads/states/seed-paper.csv",
        "-o",
        f,
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = accel.to_str().expect("utf8");
    let o = pardyn(&[
        "direct",
        "-r",
        SEED,
        "-s",
        "workloads/states/seed-paper.csv",
        "--tau",
        f,
        "-o",
        a,
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&accel).expect("output");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect("column");
    let (t, ax, ay) = (col("t"), col("ax"), col("ay"));
    for line in text.lines().skip(1) {
        let v: Vec<&str> = line.split(',').collect();
        let time: f64 = v[t].parse().expect("t");
        let expected_ax = if time < 2.0 { 0.01 } else { -0.01 };
        let got_ax: f64 = v[ax].parse().expect("ax");
        let got_ay: f64 = v[ay].parse().expect("ay");
        assert!(
            (got_ax - expected_ax).abs() < 1e-9 && (got_ay - 0.05).abs() < 1e-9,
            "{line}"
        );
    }
}

#[test]
fn run_without_a_workload_explains_itself_and_lists_the_shipped_ones() {
    let o = pardyn(&["run"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for w in [
        "seed-paper.toml",
        "sizing-industrial.toml",
        "workspace-map.toml",
        "rus.toml",
        "pus.toml",
    ] {
        assert!(text.contains(w), "{w} listed: {text}");
    }
}

#[test]
fn every_shipped_workload_runs_as_it_is() {
    for w in [
        "seed-paper",
        "sizing-industrial",
        "workspace-map",
        "rus",
        "pus",
    ] {
        let dir = tempfile::tempdir().expect("tempdir");
        let o = pardyn(&[
            "run",
            &format!("workloads/{w}.toml"),
            "--out",
            dir.path().to_str().expect("utf8"),
            "-q",
        ]);
        assert!(o.status.success(), "{w}: {}", stderr(&o));
        assert!(dir.path().join("envelopes.parquet").exists(), "{w}");
    }
}

#[test]
fn a_bad_workload_names_file_and_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(root().join("workloads/seed-paper.toml"))
        .expect("workload")
        .replace(
            "robot = \"robots/seed.toml\"",
            &format!(
                "robot = \"{}\"",
                root().join("workloads/robots/seed.toml").display()
            ),
        )
        .replacen("duration = 2.0", "duration = -2.0", 1);
    let path = write(dir.path(), "bad-workload.toml", &text);
    let o = pardyn(&[
        "run",
        &path,
        "--out",
        dir.path().join("out").to_str().expect("utf8"),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("bad-workload.toml") && e.contains("trajectories[1].segments[1].duration"),
        "{e}"
    );
    assert!(!dir.path().join("out").join("envelopes.parquet").exists());
}

#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    // The reading end is closed before the command starts, as `| head -0`
    // would: its first write meets a closed pipe.
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    let o = Command::new(env!("CARGO_BIN_EXE_pardyn"))
        .args(["check", SEED])
        .current_dir(root())
        .stdout(writer)
        .output()
        .expect("the pardyn binary runs");
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

/// An `unreachable` sample has empty `q` cells, even for the legs that
/// reach (docs/robot-format.md: `q` is written for `out_of_stroke` and the
/// singular cases only).
#[test]
fn unreachable_rows_have_no_joint_positions() {
    let dir = tempfile::tempdir().expect("tempdir");
    let states = dir.path().join("far.csv");
    // Legs 1, 2, 4, 5 of the 6-RUS reach these poses; legs 3 and 6 do not.
    std::fs::write(
        &states,
        "x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,ax,ay,az,dwx,dwy,dwz\n\
         0.3,0,0.35,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n\
         0.25,0,0.3,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n",
    )
    .expect("write");
    let out = dir.path().join("out.csv");
    let o = pardyn(&[
        "inverse",
        "--robot",
        "workloads/robots/rus.toml",
        "--states",
        states.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).expect("output");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).expect(name);
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[at("status")], "unreachable");
        for i in 1..=6 {
            assert_eq!(cells[at(&format!("q_{i}"))], "", "q_{i} in {line}");
        }
    }
}
