//! Any bytes as the data file of a workload. The first byte picks options
//! (bit 0: the trajectory gives `rate`; bits 1-2: which rate), the rest is
//! a CSV table served, in memory, by a `DataFiles` that follows the rules
//! of pardyn's own reader (`src/io/states.rs`: trimmed header names, no
//! duplicate columns, the layout's required columns, no ragged rows, Rust
//! float syntax, empty cells NaN only where the layout allows, absent
//! optional columns 0). pardyn's reader itself (CSV and Parquet, with
//! arrow) lives in the root crate and is not built here.
//!
//! 1. A `kind = "file"` trajectory of a workload reads it as a state file:
//!    the workload is valid exactly when the table is readable with a
//!    finite, non-decreasing `t` (or none, and a rate); then every sample
//!    is its row, `state_at` / `state_before` at the sample times give the
//!    row that holds there, breakpoints lie inside the duration, and
//!    probing odd times (NaN, negative, past the end) does not panic.
//! 2. `ForceTable::from_file` reads it as a force file: valid exactly when
//!    it has rows, a strictly increasing finite `t` and finite efforts;
//!    then `at` gives each row's efforts at its time and values between
//!    the neighbours' in between.
//!
//! It also holds two findings fixed (docs/fuzzing.md, "Findings"): a file
//! trajectory past `usize::MAX` samples (`state_at(1e300)`, `state_at(inf)`
//! give the last row), and `ForceTable::at` where neighbouring efforts
//! differ by more than `f64::MAX`.
#![no_main]

use std::path::{Path, PathBuf};

use libfuzzer_sys::fuzz_target;
use pardyn_core::files::{DataFileError, DataFiles, NumericColumns, NumericLayout};
use pardyn_core::simulate::ForceTable;
use pardyn_core::workload::Workload;
use pardyn_core::State;

/// A `DataFiles` that serves the same CSV bytes for every path.
struct MemCsv<'a>(&'a [u8]);

impl DataFiles for MemCsv<'_> {
    fn read_numeric(
        &self,
        path: &Path,
        layout: &NumericLayout,
    ) -> Result<NumericColumns, DataFileError> {
        read_csv(self.0, layout).map_err(|e| format!("{}: {e}", path.display()).into())
    }
}

fn read_csv(bytes: &[u8], layout: &NumericLayout) -> Result<NumericColumns, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(bytes);
    let mut record = csv::ByteRecord::new();
    if !reader
        .read_byte_record(&mut record)
        .map_err(|e| e.to_string())?
    {
        return Err("empty".into());
    }
    let names = record
        .iter()
        .map(|f| std::str::from_utf8(f).map(|s| s.trim().to_string()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|_| "header not UTF-8")?;
    for (i, name) in names.iter().enumerate() {
        if names[..i].contains(name) {
            return Err(format!("duplicate column `{name}`"));
        }
    }
    if let Some(missing) = layout.names[..layout.required]
        .iter()
        .find(|c| !names.contains(c))
    {
        return Err(format!("missing column `{missing}`"));
    }
    // Where each file column goes: Some(k) layout column k, None for `t`.
    let roles: Vec<Option<Option<usize>>> = names
        .iter()
        .map(|n| {
            if n == "t" {
                Some(None)
            } else {
                layout.names.iter().position(|c| c == n).map(Some)
            }
        })
        .collect();
    let mut columns = vec![Vec::new(); layout.names.len()];
    let mut time = Vec::new();
    let mut rows = 0;
    while reader
        .read_byte_record(&mut record)
        .map_err(|e| e.to_string())?
    {
        rows += 1;
        if record.len() != names.len() {
            return Err(format!(
                "row {rows}: {} fields, expected {}",
                record.len(),
                names.len()
            ));
        }
        for (cell, role) in record.iter().zip(&roles) {
            let Some(role) = role else { continue };
            let text = std::str::from_utf8(cell).map_err(|_| "not UTF-8")?.trim();
            let value = match text.parse::<f64>() {
                Ok(v) => v,
                Err(_) if text.is_empty() && layout.missing_as_nan => f64::NAN,
                Err(_) => return Err(format!("row {rows}: `{text}` is not a number")),
            };
            match role {
                Some(k) => columns[*k].push(value),
                None => time.push(value),
            }
        }
    }
    for column in &mut columns {
        if column.is_empty() {
            *column = vec![0.0; rows];
        }
    }
    let has_time = roles.contains(&Some(None));
    Ok(NumericColumns {
        rows,
        columns,
        time: has_time.then_some(time),
    })
}

fn workload_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../workloads/fuzz.toml")
}

/// Same bits (NaN equal to NaN).
fn same_state(a: &State, b: &State) -> bool {
    a.to_array()
        .iter()
        .zip(b.to_array())
        .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

fn check_states(options: u8, csv: &[u8]) {
    let rate = (options & 1 == 1).then(|| [100.0, 1.0, 3.0, 0.001][usize::from(options >> 1 & 3)]);
    let text = format!(
        "name = \"fuzz\"\nrobot = \"robots/seed.toml\"\n\n[[trajectories]]\nname = \"file\"\nkind = \"file\"\npath = \"fuzz.csv\"\n{}",
        rate.map_or(String::new(), |r| format!("rate = {r:?}\n"))
    );
    let result = Workload::from_toml_str(&text, &workload_path(), &MemCsv(csv));
    let table = read_csv(csv, &NumericLayout::states());
    let valid = match &table {
        Err(_) => false,
        Ok(t) => match &t.time {
            Some(time) => {
                time.iter().all(|x| x.is_finite()) && time.windows(2).all(|w| w[0] <= w[1])
            }
            None => rate.is_some(),
        },
    };
    let workload = match result {
        Ok(w) => {
            assert!(valid, "accepted an invalid state file: {table:?}");
            w
        }
        Err(e) => {
            assert!(!valid, "refused a valid state file: {e}");
            return;
        }
    };
    let table = table.expect("valid");
    let traj = &workload.trajectories[0];
    assert_eq!(traj.kind(), "file");
    let n = table.rows;
    assert_eq!(traj.sample_count(), n);
    let row = |k: usize| State::from_array(&std::array::from_fn(|c| table.columns[c][k]));
    match (rate, &table.time) {
        (Some(r), _) => assert_eq!(traj.rate, r),
        (None, _) => assert!(
            traj.rate.is_finite() && traj.rate >= 0.0,
            "rate {}",
            traj.rate
        ),
    }
    let duration = traj.duration();
    assert!(duration >= 0.0, "duration {duration}");
    for k in 0..n {
        let (t, s) = traj.sample(k);
        assert!(same_state(&s, &row(k)), "sample {k} is not row {k}");
        match &table.time {
            Some(time) => {
                assert_eq!(t.to_bits(), time[k].to_bits());
                // The row that holds at t: the last one of that time; just
                // before it, the one before the first of that time.
                let last = time.iter().rposition(|x| *x == t).expect("t is a row's");
                let first = time.iter().position(|x| *x == t).expect("t is a row's");
                assert!(same_state(&traj.state_at(t), &row(last)), "state_at(t_{k})");
                let before = traj.state_before(t);
                assert!(
                    same_state(&before, &row(first.max(1) - 1)),
                    "state_before(t_{k})"
                );
            }
            None => {
                assert_eq!(t, k as f64 / traj.rate);
                assert!(
                    same_state(&traj.state_at(t), &row(k)),
                    "state_at({t}), row {k}"
                );
                let before = traj.state_before(t);
                assert!(
                    same_state(&before, &row(k.max(1) - 1)),
                    "state_before({t}), row {k}"
                );
            }
        }
    }
    let breakpoints = traj.breakpoints();
    assert!(breakpoints.iter().all(|b| *b > 0.0 && *b < duration));
    assert!(breakpoints.windows(2).all(|w| w[0] <= w[1]));
    for t in [
        f64::NAN,
        -1.0,
        -0.0,
        0.0,
        duration / 2.0,
        duration,
        duration + 1.0,
    ] {
        let s = traj.state_at(t);
        let b = traj.state_before(t);
        if n == 0 {
            assert!(s.to_array().iter().chain(&b.to_array()).all(|x| x.is_nan()));
        }
    }
    if n > 0 && duration.is_finite() {
        // Past the end the last row holds.
        assert!(
            same_state(&traj.state_at(duration + 1.0), &row(n - 1)),
            "past the end"
        );
    }
    if n > 0 {
        for t in [1e300, f64::INFINITY] {
            assert!(same_state(&traj.state_at(t), &row(n - 1)), "state_at({t})");
            assert!(
                same_state(&traj.state_before(t), &row(n - 1)),
                "state_before({t})"
            );
        }
    }
}

fn check_forces(csv: &[u8]) {
    let names: Vec<String> = (1..=6).map(|i| format!("tau_{i}")).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let layout = NumericLayout::new(&names, &["N"; 6], 6, "a force file");
    let table = read_csv(csv, &layout);
    let valid = match &table {
        Err(_) => false,
        Ok(t) => match &t.time {
            None => false,
            Some(time) => {
                t.rows > 0
                    && time
                        .iter()
                        .chain(t.columns.iter().flatten())
                        .all(|x| x.is_finite())
                    && time.windows(2).all(|w| w[0] < w[1])
            }
        },
    };
    let forces = match ForceTable::from_file(Path::new("fuzz.csv"), &MemCsv(csv)) {
        Ok(f) => {
            assert!(valid, "accepted an invalid force file: {table:?}");
            f
        }
        Err(e) => {
            assert!(!valid, "refused a valid force file: {e}");
            return;
        }
    };
    let table = table.expect("valid");
    let time = table.time.as_ref().expect("a t column");
    assert_eq!(&forces.time, time);
    for (k, t) in time.iter().enumerate() {
        let tau = forces.at(*t);
        for (i, v) in tau.iter().enumerate() {
            assert_eq!(*v, table.columns[i][k], "at(t_{k}), tau_{}", i + 1);
        }
        if let Some(t1) = time.get(k + 1) {
            let mid = t / 2.0 + t1 / 2.0; // no overflow, in [t, t1]
            let tau = forces.at(mid);
            for (i, v) in tau.iter().enumerate() {
                let (a, b) = (table.columns[i][k], table.columns[i][k + 1]);
                let slack = 4.0 * f64::EPSILON * a.abs().max(b.abs());
                assert!(
                    *v >= a.min(b) - slack && *v <= a.max(b) + slack,
                    "at({mid}) = {v}, tau_{} between {a} and {b}",
                    i + 1
                );
            }
        }
    }
    let first = forces.at(f64::NEG_INFINITY);
    let last = forces.at(f64::INFINITY);
    for i in 0..6 {
        assert_eq!(first[i], table.columns[i][0]);
        assert_eq!(last[i], table.columns[i][table.rows - 1]);
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&options, csv)) = data.split_first() else {
        return;
    };
    check_states(options, csv);
    check_forces(csv);
});
