//! Drive selection through `pardyn run` on real files: the choice per
//! actuator equals a selection made here from envelopes.parquet and the
//! catalogue, "no drive fits" says why, and a bad catalogue stops the run
//! before anything is written.

use crate::support::{root, run as pardyn};
use std::path::Path;

use arrow::array::{Array, Float64Array, StringArray, UInt8Array};
use arrow::record_batch::RecordBatch;

fn read(path: &Path) -> RecordBatch {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .expect("parquet")
        .build()
        .expect("reader");
    let batches: Vec<RecordBatch> = reader.map(|b| b.expect("batch")).collect();
    arrow::compute::concat_batches(&batches[0].schema(), &batches).expect("concat")
}

fn col<'a, T: 'static>(b: &'a RecordBatch, name: &str) -> &'a T {
    b.column_by_name(name)
        .unwrap_or_else(|| panic!("column {name}"))
        .as_any()
        .downcast_ref::<T>()
        .unwrap_or_else(|| panic!("type of {name}"))
}

/// The example workload, the box and one trajectory only, to keep it quick.
fn small_workload(dir: &Path) -> String {
    let text =
        std::fs::read_to_string(root().join("workloads/sizing-industrial.toml")).expect("workload");
    let text = text
        .replace("steps = 5", "steps = 2")
        .replace(
            "\"robots/",
            &format!("\"{}/workloads/robots/", root().display()),
        )
        .replace(
            "\"drives/",
            &format!("\"{}/workloads/drives/", root().display()),
        );
    let path = dir.join("w.toml");
    std::fs::write(&path, text).expect("write");
    path.display().to_string()
}

/// Per actuator, from envelopes.parquet: peak |tau|, RMS over the
/// trajectories, peak |qd| and stroke used over every case.
fn needs(env: &RecordBatch) -> [[f64; 4]; 6] {
    let actuator = col::<UInt8Array>(env, "actuator");
    let kind = col::<StringArray>(env, "source_kind");
    let f = |n: &str| col::<Float64Array>(env, n);
    let mut out = [[0.0_f64; 4]; 6];
    let mut range = [(f64::INFINITY, f64::NEG_INFINITY); 6];
    for r in 0..env.num_rows() {
        let i = actuator.value(r) as usize - 1;
        out[i][0] = out[i][0].max(f("peak_abs_tau").value(r));
        if kind.value(r) == "trajectory" {
            out[i][1] = out[i][1].max(f("rms_tau").value(r));
        }
        out[i][2] = out[i][2].max(f("peak_abs_qd").value(r));
        range[i].0 = range[i].0.min(f("q_min").value(r));
        range[i].1 = range[i].1.max(f("q_max").value(r));
    }
    for i in 0..6 {
        out[i][3] = range[i].1 - range[i].0;
    }
    out
}

#[test]
fn the_chosen_drive_is_the_lightest_that_covers_the_envelopes_with_the_margin() {
    let dir = tempfile::tempdir().expect("tempdir");
    let w = small_workload(dir.path());
    let out = dir.path().join("out");
    let o = pardyn(&[
        "run",
        &w,
        "--out",
        out.to_str().expect("utf8"),
        "--drive-choice",
        "per-actuator",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let drives = read(&out.join("drives.parquet"));
    let need = needs(&read(&out.join("envelopes.parquet")));
    check_lightest(&drives, &stdout, &need, |i| need[i]);
}

/// The common choice (the default): every actuator gets the lightest drive
/// covering the largest need of any actuator, criterion by criterion; each
/// actuator's binding criterion and utilisation are its own.
#[test]
fn one_part_number_covers_every_actuator_by_default() {
    let dir = tempfile::tempdir().expect("tempdir");
    let w = small_workload(dir.path());
    let out = dir.path().join("out");
    let o = pardyn(&["run", &w, "--out", out.to_str().expect("utf8")]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("one part number for every actuator"),
        "{stdout}"
    );
    let drives = read(&out.join("drives.parquet"));
    let need = needs(&read(&out.join("envelopes.parquet")));
    let largest: [f64; 4] = std::array::from_fn(|k| need.iter().map(|n| n[k]).fold(0.0, f64::max));
    check_lightest(&drives, &stdout, &need, |_| largest);
    let chosen = col::<StringArray>(&drives, "drive");
    assert!((1..6).all(|i| chosen.value(i) == chosen.value(0)));
}

/// Per actuator: the drive is the lightest covering `covered(i)` with the
/// example's 20 % margin; binding and utilisation follow from `need[i]`.
fn check_lightest(
    drives: &RecordBatch,
    stdout: &str,
    need: &[[f64; 4]; 6],
    covered: impl Fn(usize) -> [f64; 4],
) {
    // The catalogue as a table of numbers: peak, continuous, speed, stroke, mass.
    let text = std::fs::read_to_string(root().join("workloads/drives/example-catalogue.csv"))
        .expect("catalogue");
    let catalogue: Vec<(String, [f64; 5])> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("name,"))
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            let x: [f64; 5] = std::array::from_fn(|k| cells[k + 1].parse().expect("number"));
            (cells[0].to_string(), x)
        })
        .collect();
    let margin = 1.2;
    let criteria = ["peak_force", "continuous_force", "max_speed", "stroke"];
    for (i, need) in need.iter().enumerate() {
        let cover = covered(i);
        let fits: Vec<&(String, [f64; 5])> = catalogue
            .iter()
            .filter(|(_, d)| (0..4).all(|k| cover[k] * margin <= d[k]))
            .collect();
        let lightest = fits
            .iter()
            .fold(None, |m: Option<&&(String, [f64; 5])>, d| match m {
                Some(b) if b.1[4] <= d.1[4] => m,
                _ => Some(d),
            })
            .expect("the example catalogue fits the example robot");
        assert_eq!(col::<StringArray>(drives, "drive").value(i), lightest.0);
        let (k, u) = (0..4)
            .map(|k| (k, need[k] * margin / lightest.1[k]))
            .fold((0, 0.0), |m, x| if x.1 > m.1 { x } else { m });
        assert_eq!(col::<StringArray>(drives, "binding").value(i), criteria[k]);
        let got = col::<Float64Array>(drives, "utilisation").value(i);
        assert!(
            (got - u).abs() <= 1e-14 * u,
            "actuator {}: {got} vs {u}",
            i + 1
        );
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("{:<4} {}", i + 1, lightest.0)))
            .unwrap_or_else(|| panic!("no table line for actuator {}: {stdout}", i + 1));
        assert!(line.contains(criteria[k]), "{line}");
        assert_eq!(col::<StringArray>(drives, "status").value(i), "ok");
        assert!(col::<StringArray>(drives, "reason").is_null(i));
        assert_eq!(
            col::<Float64Array>(drives, "need_peak_abs_tau").value(i),
            need[0]
        );
    }
    let unit = |n: &str| {
        drives
            .schema()
            .field_with_name(n)
            .expect("field")
            .metadata()
            .get("unit")
            .cloned()
    };
    assert_eq!(unit("peak_force").as_deref(), Some("N"));
    assert_eq!(unit("need_peak_abs_qd").as_deref(), Some("m/s"));
}

#[test]
fn no_drive_fits_says_why_in_the_table_and_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let w = small_workload(dir.path());
    let catalogue = dir.path().join("tiny.csv");
    std::fs::write(
        &catalogue,
        "name,peak_force,continuous_force,max_speed,stroke,mass\n\
         tiny,5000,2000,1.0,0.4,9\nfast-weak,9000,9000,2,1,3\n",
    )
    .expect("write");
    let out = dir.path().join("out");
    let o = pardyn(&[
        "run",
        &w,
        "--out",
        out.to_str().expect("utf8"),
        "--drives",
        catalogue.to_str().expect("utf8"),
        "--drive-margin",
        "0",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let drives = read(&out.join("drives.parquet"));
    let need = needs(&read(&out.join("envelopes.parquet")));
    for (i, need) in need.iter().enumerate() {
        // Every actuator needs more than 9 kN peak (hand-checked against the
        // envelopes: 9.06 to 9.24 kN), the strongest drive here gives 9 kN.
        assert!(need[0] > 9000.0);
        assert_eq!(col::<StringArray>(&drives, "status").value(i), "no_fit");
        assert!(col::<StringArray>(&drives, "drive").is_null(i));
        let why = col::<StringArray>(&drives, "reason").value(i);
        assert!(
            why.starts_with("no drive fits: peak_force needs")
                && why.contains("the largest is 9000.000000 (`fast-weak`)")
                && !why.contains("max_speed"),
            "{why}"
        );
        assert!(stdout.contains(&format!("{:<4} {why}", i + 1)), "{stdout}");
    }
}

#[test]
fn a_bad_catalogue_stops_the_run_before_anything_is_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let w = small_workload(dir.path());
    let catalogue = dir.path().join("bad.csv");
    std::fs::write(
        &catalogue,
        "name,peak_force,continuous_force,max_speed,stroke,mass\nA,1000,500,fast,0.4,9\n",
    )
    .expect("write");
    let out = dir.path().join("out");
    let o = pardyn(&[
        "run",
        &w,
        "--out",
        out.to_str().expect("utf8"),
        "--drives",
        catalogue.to_str().expect("utf8"),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("bad.csv: line 2, column `max_speed`: `fast` is not a number"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing written");
    // The same catalogue named by the workload: the message names the field.
    let text = std::fs::read_to_string(&w).expect("read").replace(
        &format!(
            "{}/workloads/drives/example-catalogue.csv",
            root().display()
        ),
        "bad.csv",
    );
    std::fs::write(&w, text).expect("write");
    let o = pardyn(&["run", &w, "--out", out.to_str().expect("utf8")]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("w.toml: `drives.catalogue`: ") && stderr.contains("bad.csv: line 2"),
        "{stderr}"
    );
}

#[test]
fn a_margin_without_a_catalogue_is_an_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let o = pardyn(&[
        "run",
        "workloads/seed-paper.toml",
        "--out",
        out.to_str().expect("utf8"),
        "--drive-margin",
        "0.1",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("--drive-margin and --drive-choice need a catalogue"),
        "{stderr}"
    );
    assert!(!out.exists());
    let o = pardyn(&["run", "workloads/seed-paper.toml", "--drive-margin", "-1"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "a negative margin is a bad command line"
    );
}
