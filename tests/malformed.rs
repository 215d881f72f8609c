//! Malformed robot, workload and state files, table-driven through the
//! command: each gives a message naming the file and what is wrong, with
//! exit code 1 (bad input) or 3 (samples that could not be computed,
//! whose efforts are then empty, never a number), and never a panic.

use std::path::{Path, PathBuf};
use std::process::Command;

fn shipped(path: &str) -> String {
    let full = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("{}: {e}", full.display()))
}

fn robot_path(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("workloads/robots")
        .join(name)
        .display()
        .to_string()
}

/// `text` with `from` replaced once by `to`; the case is void if `from`
/// is not there, so that is a failure.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` is not in the file");
    text.replacen(from, to, 1)
}

const STATE_HEADER: &str = "x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,ax,ay,az,dwx,dwy,dwz";

fn at_rest(pose: &str) -> String {
    format!("{pose},0,0,0,0,0,0,0,0,0,0,0,0")
}

fn small_workload() -> String {
    format!(
        "name = \"w\"\nrobot = {:?}\n[[workspaces]]\nname = \"g\"\nx = [-0.1, 0.1, 3]\n\
         z = 0.533\n[[workspaces.loads]]\nname = \"static\"\nkind = \"static\"\n",
        robot_path("seed.toml")
    )
}

/// What is run on the file.
#[derive(Clone, Copy, Debug)]
enum Kind {
    /// `pardyn check FILE`.
    Robot,
    /// `pardyn run FILE`.
    Workload,
    /// `pardyn inverse --robot ROBOT --states FILE`.
    States(&'static str),
}

struct Case {
    name: &'static str,
    kind: Kind,
    extension: &'static str,
    text: String,
    code: i32,
    /// Each must be in stderr.
    says: &'static [&'static str],
}

fn cases() -> Vec<Case> {
    let seed = shipped("workloads/robots/seed.toml");
    let states = shipped("workloads/states/seed-paper.csv");
    let lines: Vec<&str> = states.lines().collect();
    let w = small_workload();
    let robot = |name, text: String, code, says| Case {
        name,
        kind: Kind::Robot,
        extension: "toml",
        text,
        code,
        says,
    };
    let workload = |name, text: String, says| Case {
        name,
        kind: Kind::Workload,
        extension: "toml",
        text,
        code: 1,
        says,
    };
    let state = |name, robot, text: String, code, says| Case {
        name,
        kind: Kind::States(robot),
        extension: "csv",
        text,
        code,
        says,
    };
    let row3 = |f: &dyn Fn(&str) -> String| {
        let mut v: Vec<String> = lines[..10].iter().map(|s| s.to_string()).collect();
        v[3] = f(lines[3]);
        v.join("\n")
    };
    let mass = "mass = 0.8294487223190397";
    vec![
        robot("robot truncated", seed[..seed.len() / 2].to_string(), 1, &["not a valid TOML file", "line"]),
        robot("robot truncated after a table", seed[..seed.find("[[legs]]").expect("legs")].to_string(), 1, &["`legs`"]),
        robot("robot empty", String::new(), 1, &["`platform`: missing"]),
        robot("robot binary", "\u{0}\u{ff} [[[".to_string(), 1, &["not a valid TOML file"]),
        robot("robot wrong type", edit(&seed, mass, "mass = \"heavy\""), 1, &["`platform.mass`", "expected a number"]),
        robot("robot NaN", edit(&seed, mass, "mass = nan"), 1, &["`platform.mass`", "finite"]),
        robot("robot inf", edit(&seed, "gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, 0.0, -inf]"), 1, &["`gravity[2]`", "finite"]),
        robot("robot overflow", edit(&seed, mass, "mass = 1e400"), 1, &["not a valid TOML file"]),
        robot("robot negative mass", edit(&seed, mass, "mass = -1.0"), 1, &["`platform.mass`", "positive"]),
        robot("robot unknown key", edit(&seed, "name = \"seed\"", "name = \"seed\"\ncolour = \"red\""), 1, &["`colour`", "unknown key"]),
        robot("robot misspelt leg key", edit(&seed, "force_limit", "force_limt"), 1, &["`legs[1].force_limt`", "unknown key"]),
        robot("robot short vector", edit(&seed, "base = [0.482962913144534, -0.12940952255126, 0.0]", "base = [0.48, -0.12]"), 1, &["`legs[1].base`", "3 numbers"]),
        robot("robot ragged matrix", edit(&seed, "inertia = [[0.0080, 0.0, 0.0]", "inertia = [[0.0080, 0.0]"), 1, &["`platform.inertia[0]`"]),
        robot("robot five legs", seed[..seed.rfind("[[legs]]").expect("legs")].to_string(), 1, &["exactly 6", "found 5"]),
        workload("workload truncated", w[..w.find("[[workspaces.loads]]").expect("loads")].to_string(), &["`workspaces[1].loads`", "missing"]),
        workload("workload unknown key", edit(&w, "name = \"g\"", "name = \"g\"\nsteps = 3"), &["`workspaces[1].steps`", "unknown key"]),
        workload("workload wrong type", edit(&w, "x = [-0.1, 0.1, 3]", "x = \"wide\""), &["`workspaces[1].x`", "expected a number"]),
        workload("workload NaN", edit(&w, "x = [-0.1, 0.1, 3]", "x = [nan, 0.1, 3]"), &["`workspaces[1].x[0]`", "finite"]),
        workload("workload inf", edit(&w, "x = [-0.1, 0.1, 3]", "x = [-inf, 0.1, 3]"), &["`workspaces[1].x[0]`", "finite"]),
        workload("workload fractional steps", edit(&w, "x = [-0.1, 0.1, 3]", "x = [-0.1, 0.1, 2.5]"), &["steps must be a positive integer"]),
        workload("workload grid beyond u64", edit(&w, "x = [-0.1, 0.1, 3]", "x = [-0.1, 0.1, 100000]\ny = [-0.1, 0.1, 100000]\nroll = [0, 0.1, 100000]\npitch = [0, 0.1, 100000]"), &["more than 1e15 poses"]),
        workload("workload unknown load kind", edit(&w, "kind = \"static\"", "kind = \"dynamic\""), &["`workspaces[1].loads[1].kind`", "unknown load kind"]),
        workload("workload missing robot", edit(&w, &format!("{:?}", robot_path("seed.toml")), "\"nope.toml\""), &["`robot`", "nope.toml"]),
        workload("workload bad robot", edit(&w, "seed.toml", "no-such-robot.toml"), &["`robot`", "no-such-robot.toml"]),
        workload("workload rotation too fast to integrate", format!("{w}[[trajectories]]\nname = \"t\"\nkind = \"segments\"\nrate = 10.0\nstart = [0.0, 0.0, 0.533, 0.0, 0.0, 0.0]\n[[trajectories.segments]]\nduration = 1.0\nacceleration = [0.0, 0.0, 0.0, 0.0, 0.0, 0.1]\n[[trajectories.segments]]\nduration = 1.0\nacceleration = [0.0, 0.0, 0.0, 0.0, 0.0, 1e308]\n"), &["`trajectories[1].segments[2].acceleration`", "too fast to integrate"]),
        workload("workload not TOML", "name = = 3".to_string(), &["not a valid TOML file"]),
        // Found by fuzzing: 10^18 payload variants were built up front.
        workload("workload payload range too fine", format!("{w}[payload_range]\nmass = [0.0, 1.0]\nsteps = 1000000000000000000\n"), &["`payload_range.steps`", "at most 10000 payload variants"]),
        // Found by fuzzing: each trajectory kept under the step limit, all of them 2 GB.
        workload("workload segments beyond the step budget", format!("{w}{}", (1..=20).map(|i| format!("[[trajectories]]\nname = \"t{i}\"\nkind = \"segments\"\nrate = 1.0\nstart = [0.0, 0.0, 0.533, 0.0, 0.0, 0.0]\nstart_velocity = [0.0, 0.0, 0.0, 41.0, 0.0, 0.0]\n[[trajectories.segments]]\nduration = 1000.0\nacceleration = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n")).collect::<String>()), &["`trajectories[2].segments[1].acceleration`", "in all"]),
        state("states truncated", "seed.toml", states[..states.len() / 3].to_string(), 1, &["fields, the header has 19"]),
        state("states ragged row", "seed.toml", row3(&|l| format!("{l},1.0")), 1, &["row 3 has 20 fields"]),
        state("states short row", "seed.toml", row3(&|l| l.rsplitn(3, ',').nth(2).unwrap_or("").to_string()), 1, &["row 3 has 17 fields"]),
        state("states wrong column name", "seed.toml", edit(&states, "roll", "rol"), 1, &["missing column `roll`"]),
        state("states duplicate column", "seed.toml", format!("{},x\n{},0", lines[0], lines[1]), 1, &["column `x` appears more than once"]),
        state("states text value", "seed.toml", row3(&|l| edit(l, "0.533", "high")), 1, &["row 3, column `z`", "not a number"]),
        state("states empty", "seed.toml", String::new(), 1, &["the file is empty"]),
        state("states NaN value", "seed.toml", row3(&|l| edit(l, "0.533", "NaN")), 3, &["non_finite"]),
        state("states inf value", "seed.toml", row3(&|l| edit(l, "0.533", "inf")), 3, &["non_finite"]),
        state("states out of stroke", "seed.toml", format!("{STATE_HEADER}\n{}", at_rest("0,0,0.0,0,0,0")), 3, &["out_of_stroke"]),
        state("states unreachable (RUS)", "rus.toml", format!("{STATE_HEADER}\n{}\n{}", at_rest("3,0,0.5,0,0,0"), at_rest("0,0,0.34,0,0,0")), 3, &["unreachable"]),
        state("states singular (no strokes)", "free", format!("{STATE_HEADER}\n{}\n{}", at_rest("0,0,0.533,0,0,1.5707963267948966"), at_rest("0,0,0.533,0,0,0")), 3, &["singular_jacobian"]),
    ]
}

fn robot_for(dir: &Path, which: &str) -> PathBuf {
    if which == "free" {
        // The seed robot without strokes: nothing stops it at a singular pose.
        let text: String = shipped("workloads/robots/seed.toml")
            .lines()
            .filter(|l| !l.starts_with("stroke"))
            .map(|l| format!("{l}\n"))
            .collect();
        let path = dir.join("free.toml");
        std::fs::write(&path, text).expect("write");
        path
    } else {
        PathBuf::from(robot_path(which))
    }
}

#[test]
fn every_malformed_file_gets_a_clear_message_and_exit_code() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut failures = Vec::new();
    for (i, case) in cases().into_iter().enumerate() {
        let file = dir.path().join(format!("case-{i}.{}", case.extension));
        std::fs::write(&file, &case.text).expect("write");
        let out = dir.path().join(format!("out-{i}.csv"));
        let mut command = Command::new(env!("CARGO_BIN_EXE_pardyn"));
        match case.kind {
            Kind::Robot => command.arg("check").arg(&file),
            Kind::Workload => command
                .arg("run")
                .arg(&file)
                .arg("--out")
                .arg(dir.path().join(format!("run-{i}")))
                .arg("-q"),
            Kind::States(robot) => command
                .arg("inverse")
                .arg("--robot")
                .arg(robot_for(dir.path(), robot))
                .arg("--states")
                .arg(&file)
                .arg("--out")
                .arg(&out),
        };
        let o = command.output().expect("start pardyn");
        let stderr = String::from_utf8_lossy(&o.stderr);
        let mut wrong = Vec::new();
        if o.status.code() != Some(case.code) {
            wrong.push(format!("exit {:?}, not {}", o.status.code(), case.code));
        }
        if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
            wrong.push("a panic".to_string());
        }
        for s in case.says {
            if !stderr.contains(s) {
                wrong.push(format!("no `{s}`"));
            }
        }
        if case.code == 1
            && !matches!(case.kind, Kind::Workload)
            && !stderr.contains(&*file.to_string_lossy())
        {
            wrong.push("the file is not named".to_string());
        }
        if case.code == 3 {
            wrong.extend(uncomputed_rows_with_numbers(&out));
        }
        if !wrong.is_empty() {
            failures.push(format!(
                "{}: {}\n  stderr: {stderr}",
                case.name,
                wrong.join("; ")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Rows of an `inverse` output whose status is not ok but which carry an effort.
fn uncomputed_rows_with_numbers(out: &Path) -> Vec<String> {
    let mut reader = match csv::Reader::from_path(out) {
        Ok(r) => r,
        Err(e) => return vec![format!("{}: {e}", out.display())],
    };
    let header = reader.headers().expect("header").clone();
    let status = header
        .iter()
        .position(|h| h == "status")
        .expect("status column");
    let taus: Vec<usize> = (0..header.len())
        .filter(|&i| header[i].starts_with("tau_"))
        .collect();
    let mut wrong = Vec::new();
    let mut failed = 0;
    for (r, record) in reader.records().enumerate() {
        let record = record.expect("record");
        if &record[status] != "ok" {
            failed += 1;
            if taus.iter().any(|&i| !record[i].is_empty()) {
                wrong.push(format!(
                    "row {} is {} but has an effort",
                    r + 1,
                    &record[status]
                ));
            }
        } else if taus
            .iter()
            .any(|&i| !record[i].parse::<f64>().is_ok_and(f64::is_finite))
        {
            wrong.push(format!("row {} is ok with a non-finite effort", r + 1));
        }
    }
    if failed == 0 {
        wrong.push("no row failed".to_string());
    }
    wrong
}
