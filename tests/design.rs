//! Design studies end to end: a variant's row is a plain run of its robot
//! file, shards merge to the unsharded file byte for byte (after a kill
//! too), infeasible variants say why, and bad input names the field.

use std::path::Path;

use arrow::array::{Array, BooleanArray, Float64Array, StringArray, UInt32Array, UInt64Array};
use arrow::record_batch::RecordBatch;

use crate::support::{ok, pardyn, read_parquet, root, run, s, spawn_quiet, stderr, tmp};

const STUDY: &str = "workloads/design-seed.toml";

fn f64s(b: &RecordBatch, name: &str) -> Vec<Option<f64>> {
    let a = b
        .column_by_name(name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .as_any()
        .downcast_ref::<Float64Array>()
        .expect("f64");
    (0..a.len())
        .map(|r| a.is_valid(r).then(|| a.value(r)))
        .collect()
}

fn column<'a, T: 'static>(b: &'a RecordBatch, name: &str) -> &'a T {
    b.column_by_name(name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .as_any()
        .downcast_ref::<T>()
        .expect("type")
}

/// `pardyn design STUDY --out OUT -q ARGS`, asserting success.
fn design(out: &Path, args: &[&str]) {
    let mut all = vec!["design", STUDY, "--out", s(out), "-q"];
    all.extend_from_slice(args);
    ok(run(&all));
}

/// The envelopes of the design workload `study`'s duty run as a plain
/// workload on `robot`, in `dir`.
fn plain_envelopes(dir: &Path, study: &str, robot: &Path) -> RecordBatch {
    let text = std::fs::read_to_string(root().join(study)).expect("study");
    let mut table: toml::Table = text.parse().expect("toml");
    table.remove("design");
    table.insert("robot".into(), toml::Value::String(s(robot).to_string()));
    let workload = dir.join("plain.toml");
    std::fs::write(&workload, toml::to_string(&table).expect("toml")).expect("write");
    let plain = dir.join("plain");
    ok(run(&[
        "run",
        s(&workload),
        "--out",
        s(&plain),
        "--no-plots",
        "-q",
    ]));
    read_parquet(&plain.join("envelopes.parquet"))
}

/// The largest value of a float column.
fn column_max(b: &RecordBatch, name: &str) -> f64 {
    f64s(b, name)
        .into_iter()
        .flatten()
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn a_variants_row_is_a_plain_run_of_the_robot_file_it_writes() {
    let dir = tmp();
    let out = dir.path().join("study");
    design(&out, &["--write-robots", "best:2", "--no-plots"]);
    let designs = read_parquet(&out.join("designs.parquet"));
    let rank = column::<UInt32Array>(&designs, "rank");
    let best = (0..designs.num_rows())
        .find(|&r| rank.is_valid(r) && rank.value(r) == 1)
        .expect("a best variant");
    let variant = column::<UInt32Array>(&designs, "variant").value(best);
    let robot = out.join(format!("robots/seed-family-{variant:06}.toml"));
    assert!(robot.exists(), "{} written", robot.display());

    // `pardyn family --set` with the row's parameters writes the same robot.
    let set: Vec<String> = pardyn::design::FamilyKind::Ups
        .parameters()
        .iter()
        .map(|p| format!("{p}={:?}", f64s(&designs, p)[best].expect("parameter")))
        .collect();
    let again = dir.path().join("again.toml");
    ok(run(&[
        "family",
        "workloads/families/seed.toml",
        "--set",
        &set.join(","),
        "--name",
        &format!("seed-family-{variant:06}"),
        "--out",
        s(&again),
    ]));
    assert_eq!(
        std::fs::read_to_string(&again).expect("family robot"),
        std::fs::read_to_string(&robot).expect("written robot")
    );

    let env = plain_envelopes(dir.path(), STUDY, &robot);
    let max = |name: &str| column_max(&env, name);
    let row = |name: &str| f64s(&designs, name)[best].expect(name);
    assert_eq!(row("peak_force"), max("peak_abs_tau"));
    assert_eq!(row("peak_speed"), max("peak_abs_qd"));
    assert_eq!(row("peak_power"), max("peak_power"));
    // Stroke used: per actuator over every case, then the largest.
    let actuator = column::<arrow::array::UInt8Array>(&env, "actuator");
    let (q_min, q_max) = (f64s(&env, "q_min"), f64s(&env, "q_max"));
    let stroke = (1..=6u8)
        .map(|a| {
            let rows = (0..env.num_rows()).filter(|&r| actuator.value(r) == a);
            let lo = rows
                .clone()
                .filter_map(|r| q_min[r])
                .fold(f64::INFINITY, f64::min);
            let hi = rows
                .filter_map(|r| q_max[r])
                .fold(f64::NEG_INFINITY, f64::max);
            hi - lo
        })
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(row("stroke_used"), stroke);
    // Coverage: the feasible best variant computed every sample.
    let samples = column::<UInt64Array>(&env, "samples");
    let n_ok = column::<UInt64Array>(&env, "n_ok");
    let per_actuator_1 = (0..env.num_rows()).filter(|&r| actuator.value(r) == 1);
    let (total, good): (u64, u64) = per_actuator_1
        .map(|r| (samples.value(r), n_ok.value(r)))
        .fold((0, 0), |(a, b), (x, y)| (a + x, b + y));
    assert_eq!(total, good);
    assert_eq!(row("coverage"), 1.0);
}

#[test]
fn sharded_and_killed_studies_merge_to_the_unsharded_file() {
    let dir = tmp();
    let whole = dir.path().join("whole");
    design(&whole, &["--no-plots"]);
    let expected = std::fs::read(whole.join("designs.parquet")).expect("designs");
    for n in [1u64, 3, 7] {
        let out = dir.path().join(format!("n{n}"));
        for k in 0..n {
            design(&out, &["--shard", &format!("{k}/{n}")]);
        }
        design(&out, &["--merge", "--no-plots"]);
        assert!(
            std::fs::read(out.join("designs.parquet")).expect("merged") == expected,
            "{n} shards merge to the unsharded designs.parquet"
        );
    }
    // A shard killed at some point, then rerun: the segments it completed
    // are kept, the rest computed, and the merge is the same file.
    let out = dir.path().join("killed");
    let mut child = spawn_quiet(&["design", STUDY, "--out", s(&out), "--shard", "0/1"]);
    std::thread::sleep(std::time::Duration::from_millis(60));
    let _ = child.kill();
    let _ = child.wait();
    design(&out, &["--shard", "0/1"]);
    design(&out, &["--merge", "--no-plots"]);
    assert!(std::fs::read(out.join("designs.parquet")).expect("merged") == expected);
    // Losing a segment: the merge names the missing variants.
    let segments = out.join("designs/shard=0");
    let lost = segments.join("variants-0000016-0000032.parquet");
    std::fs::remove_file(&lost).expect("remove a segment");
    let o = run(&["design", STUDY, "--out", s(&out), "--merge", "-q"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("variants 16..32 are missing"),
        "{}",
        stderr(&o)
    );
    // The rerun computes only that segment.
    let o = ok(pardyn()
        .args(["design", STUDY, "--out", s(&out), "--shard", "0/1"])
        .output()
        .expect("run"));
    assert!(
        stderr(&o).contains("16 computed now, 48 kept"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn infeasible_variants_carry_their_reason() {
    let dir = tmp();
    let family = root().join("workloads/families/seed.toml");
    // Stroke 0.45 m: the legs are about 0.60 m long at home. Stroke 0.7 m:
    // home is reached but not z = 0.75 m (legs about 0.80 m). 1.1 m: all.
    let study = format!(
        r#"name = "reasons"
[design]
family = "{}"
sampling = "grid"
[design.parameters]
stroke_max = [0.45, 1.1, 3]

[[workspaces]]
name = "column"
z = [0.50, 0.75, 6]
[[workspaces.loads]]
name = "static"
kind = "static"
"#,
        s(&family)
    );
    let path = dir.path().join("reasons.toml");
    std::fs::write(&path, study).expect("write");
    let out = dir.path().join("out");
    ok(run(&["design", s(&path), "--out", s(&out), "-q"]));
    let d = read_parquet(&out.join("designs.parquet"));
    let reason = column::<StringArray>(&d, "reason");
    let feasible = column::<BooleanArray>(&d, "feasible");
    assert_eq!(
        f64s(&d, "stroke_max"),
        // Grid steps are `min + (max - min) * k / (steps - 1)`.
        vec![Some(0.45), Some(0.45 + (1.1 - 0.45) * 0.5), Some(1.1)]
    );
    assert!(
        reason
            .value(0)
            .starts_with("home_unreachable: out_of_stroke"),
        "{}",
        reason.value(0)
    );
    assert!(f64s(&d, "peak_force")[0].is_none());
    assert!(
        reason.value(1).starts_with("workspace_not_covered"),
        "{}",
        reason.value(1)
    );
    assert!(f64s(&d, "coverage")[1].expect("coverage") < 1.0);
    assert!(feasible.value(2) && reason.is_null(2));
    let pareto = column::<BooleanArray>(&d, "pareto");
    assert_eq!(
        (pareto.value(0), pareto.value(1), pareto.value(2)),
        (false, false, true)
    );
}

#[test]
fn bad_studies_and_settings_name_the_field() {
    let family = "workloads/families/seed.toml";
    let commands: [(&[&str], &str); 3] = [
        (
            &["run", STUDY, "-q"],
            "`design`: this is a design study: run it with `pardyn design`",
        ),
        (
            &["family", family, "--set", "base_radius=-1"],
            "--set: `base_radius`: must be positive, found -1",
        ),
        (
            &["family", family, "--set", "radius=1"],
            "`radius` is not a parameter of this family",
        ),
    ];
    for (args, message) in commands {
        let o = run(args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(stderr(&o).contains(message), "{args:?}: {}", stderr(&o));
    }

    let dir = tmp();
    let text = std::fs::read_to_string(root().join(STUDY))
        .expect("study")
        .replace(
            "family = \"families/seed.toml\"",
            &format!(
                "family = \"{}\"",
                s(&root().join("workloads/families/seed.toml"))
            ),
        );
    let cases = [
        (
            "sampling = \"sobol\"",
            "sampling = \"random\"",
            "`design.sampling`: `random`",
        ),
        (
            "base_radius = [0.40, 0.60]",
            "base_radius = [0.60, 0.40]",
            "`design.parameters.base_radius`: expected [min, max]",
        ),
        (
            "base_radius = [0.40, 0.60]",
            "base_radius = [-0.1, 0.60]",
            "`design.parameters.base_radius`: must be positive",
        ),
        (
            "variants = 64",
            "variants = 64\nsamples = 3",
            "`design.samples`",
        ),
        (
            "sampling = \"sobol\"",
            "sampling = \"latin_hypercube\"\nseed = 1.5",
            "`design.seed`: a whole number from 0 to 2^53, found 1.5",
        ),
        (
            "[design]",
            "robot = \"robots/seed.toml\"\n[design]",
            "`robot`: a design study takes its robots",
        ),
    ];
    for (from, to, message) in cases {
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, text.replace(from, to)).expect("write");
        let o = run(&["design", s(&path), "--out", s(&dir.path().join("o")), "-q"]);
        assert_eq!(o.status.code(), Some(1), "{to}");
        assert!(stderr(&o).contains(message), "{to}: {}", stderr(&o));
        assert!(!dir.path().join("o/designs.parquet").exists());
    }
}

/// The shipped families' nominal members are the shipped robots: legs to
/// 1e-14 m, efforts at rest at home to 1e-12 relative.
#[test]
fn the_shipped_families_reproduce_the_shipped_robots() {
    use pardyn::design::Family;
    use pardyn::model::{LegKind, PlatformJoint};
    for name in ["seed", "industrial", "rus", "pus", "delta", "tsai-3upu"] {
        let f = Family::from_file(&root().join(format!("workloads/families/{name}.toml")))
            .expect("family");
        let member = f
            .member(&f.nominal, "nominal", Path::new("nominal"))
            .expect("member");
        let shipped =
            pardyn::Robot::from_file(&root().join(format!("workloads/robots/{name}.toml")))
                .expect("robot");
        let close = |a: &nalgebra::Vector3<f64>, b: &nalgebra::Vector3<f64>, what: &str| {
            assert!((a - b).amax() < 1e-14, "{name}: {what} {a:?} vs {b:?}");
        };
        for (a, b) in member.legs.iter().zip(&shipped.legs) {
            match (a.kind, b.kind) {
                (
                    LegKind::Ups {
                        base: pa,
                        u_axis: ua,
                        ..
                    },
                    LegKind::Ups {
                        base: pb,
                        u_axis: ub,
                        ..
                    },
                ) => {
                    close(&pa, &pb, "base");
                    close(&ua, &ub, "u_axis");
                }
                (
                    LegKind::Rus {
                        base: pa,
                        axis: xa,
                        crank_zero: za,
                        u_axis: ua,
                        crank_length: ra,
                        rod_length: la,
                        branch: ba,
                    },
                    LegKind::Rus {
                        base: pb,
                        axis: xb,
                        crank_zero: zb,
                        u_axis: ub,
                        crank_length: rb,
                        rod_length: lb,
                        branch: bb,
                    },
                ) => {
                    close(&pa, &pb, "base");
                    close(&xa, &xb, "axis");
                    close(&za, &zb, "crank_zero");
                    close(&ua, &ub, "u_axis");
                    assert_eq!((ra, la, ba), (rb, lb, bb), "{name}");
                }
                (
                    LegKind::Pus {
                        base: pa,
                        rail: ea,
                        u_axis: ua,
                        rod_length: la,
                        branch: ba,
                    },
                    LegKind::Pus {
                        base: pb,
                        rail: eb,
                        u_axis: ub,
                        rod_length: lb,
                        branch: bb,
                    },
                ) => {
                    close(&pa, &pb, "base");
                    close(&ea, &eb, "rail");
                    close(&ua, &ub, "u_axis");
                    assert_eq!((la, ba), (lb, bb), "{name}");
                }
                _ => panic!("{name}: leg kinds differ"),
            }
            close(&a.platform_point, &b.platform_point, "platform");
            match (a.platform_joint, b.platform_joint) {
                (PlatformJoint::Spherical, PlatformJoint::Spherical) => {}
                (PlatformJoint::Universal { axis: xa }, PlatformJoint::Universal { axis: xb }) => {
                    close(&xa, &xb, "platform_axis")
                }
                _ => panic!("{name}: platform joints differ"),
            }
            assert_eq!(
                (a.stroke, a.force_limit, a.viscous, a.coulomb, a.mass),
                (b.stroke, b.force_limit, b.viscous, b.coulomb, b.mass),
                "{name}"
            );
        }
        assert_eq!(member.legs.len(), shipped.legs.len(), "{name}");
        assert_eq!(member.dof, shipped.dof, "{name}");
        let home = shipped.home.expect("home");
        assert_eq!(member.home, Some(home));
        let state =
            pardyn::State::from_array(&std::array::from_fn(|k| if k < 6 { home[k] } else { 0.0 }));
        let (x, y) = (
            pardyn::inverse_dynamics(&member, &state),
            pardyn::inverse_dynamics(&shipped, &state),
        );
        assert_eq!(y.status, pardyn::Status::Ok);
        for i in 0..6 {
            assert!(
                (x.tau[i] - y.tau[i]).abs() <= 1e-12 * y.tau[i].abs(),
                "{name}: tau_{}: {} vs {}",
                i + 1,
                x.tau[i],
                y.tau[i]
            );
        }
    }
}

/// A 6-RUS study: rotary units, the kind's own parameters, a best variant.
#[test]
fn a_rus_family_study_ranks_its_variants_in_its_own_units() {
    let dir = tmp();
    let study = format!(
        r#"name = "rus-study"
[design]
family = "{}"
sampling = "halton"
variants = 12
[design.parameters]
crank_length = [0.12, 0.18]
rod_length = [0.36, 0.44]

[[workspaces]]
name = "box"
x = [-0.03, 0.03, 5]
y = [-0.03, 0.03, 5]
z = 0.34
[[workspaces.loads]]
name = "static"
kind = "static"
"#,
        s(&root().join("workloads/families/rus.toml"))
    );
    let path = dir.path().join("rus-study.toml");
    std::fs::write(&path, study).expect("write");
    let out = dir.path().join("out");
    ok(run(&["design", s(&path), "--out", s(&out), "-q"]));
    let d = read_parquet(&out.join("designs.parquet"));
    let unit = |n: &str| {
        d.schema()
            .field_with_name(n)
            .expect("field")
            .metadata()
            .get("unit")
            .cloned()
    };
    assert_eq!(unit("peak_force").as_deref(), Some("N m"));
    assert_eq!(unit("stroke_used").as_deref(), Some("rad"));
    assert_eq!(unit("crank_length").as_deref(), Some("m"));
    assert!(d.column_by_name("stroke_min").is_none());
    let rank = column::<UInt32Array>(&d, "rank");
    assert!((0..d.num_rows()).any(|r| rank.is_valid(r) && rank.value(r) == 1));
}

/// The shipped Delta study: three motors, the family's five parameters,
/// and its best variant's row is a plain run of the robot file it writes.
#[test]
fn the_delta_study_ranks_arm_layouts_and_its_best_row_is_a_plain_run() {
    let dir = tmp();
    let out = dir.path().join("study");
    ok(run(&[
        "design",
        "workloads/design-delta.toml",
        "--out",
        s(&out),
        "--write-robots",
        "best:1",
        "--no-plots",
        "-q",
    ]));
    let d = read_parquet(&out.join("designs.parquet"));
    for name in pardyn::design::FamilyKind::Delta.parameters() {
        assert!(d.column_by_name(name).is_some(), "{name}");
    }
    assert!(d.column_by_name("base_spacing").is_none());
    let unit = d
        .schema()
        .field_with_name("peak_force")
        .expect("field")
        .metadata()
        .get("unit")
        .cloned();
    assert_eq!(unit.as_deref(), Some("N m"));
    let rank = column::<UInt32Array>(&d, "rank");
    let best = (0..d.num_rows())
        .find(|&r| rank.is_valid(r) && rank.value(r) == 1)
        .expect("a best variant");
    let variant = column::<UInt32Array>(&d, "variant").value(best);
    let robot = out.join(format!("robots/delta-family-{variant:06}.toml"));
    let member = pardyn::Robot::from_file(&robot).expect("written robot");
    assert_eq!(member.legs.len(), 3);
    assert_eq!(member.dof.count(), 3);

    let env = plain_envelopes(dir.path(), "workloads/design-delta.toml", &robot);
    let actuator = column::<arrow::array::UInt8Array>(&env, "actuator");
    assert!((0..env.num_rows()).all(|r| (1..=3).contains(&actuator.value(r))));
    let max = |name: &str| column_max(&env, name);
    let row = |name: &str| f64s(&d, name)[best].expect(name);
    assert_eq!(row("peak_force"), max("peak_abs_tau"));
    assert_eq!(row("peak_speed"), max("peak_abs_qd"));
    assert_eq!(row("peak_power"), max("peak_power"));
    assert_eq!(row("coverage"), 1.0);
}
