//! `pardyn inverse` and `pardyn capacity` read their state files piece by
//! piece (`io::PIECE_ROWS` rows): a file of several pieces, Parquet in
//! small row groups or CSV, gives row for row the bits of the same states
//! read whole and computed in one go through the library, and an error in a
//! later piece names its row in the file and leaves no output.

use std::path::Path;
use std::process::Output;
use std::sync::Arc;

use arrow::array::{Array, ArrayRef, Float64Array, Int64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use pardyn::io::{PIECE_ROWS, STATE_COLUMNS};
use parquet::arrow::ArrowWriter;
use parquet::file::properties::WriterProperties;

use crate::support::{read_parquet, run, s, stderr, tmp};

/// Rows: two whole pieces and part of a third.
const ROWS: usize = 2 * PIECE_ROWS + 4321;

/// States about the seed robot's home, moving; every 1000th row far out of
/// reach (so that statuses vary within pieces).
fn state_columns() -> Vec<Vec<f64>> {
    let home = [0.0, 0.0, 0.533, 0.0, 0.0, 0.0];
    (0..18)
        .map(|c| {
            (0..ROWS)
                .map(|r| {
                    let wave = ((r * (c + 3)) as f64 * 0.001).sin();
                    match c {
                        2 if r % 1000 == 7 => 3.0,
                        0..6 => home[c] + 0.02 * wave,
                        _ => 0.5 * wave,
                    }
                })
                .collect()
        })
        .collect()
}

fn write_parquet(path: &Path, columns: &[Vec<f64>], null_at: Option<usize>) {
    let mut fields: Vec<Field> = STATE_COLUMNS
        .iter()
        .map(|n| Field::new(*n, DataType::Float64, true))
        .collect();
    fields.push(Field::new("id", DataType::Int64, false));
    let schema = Arc::new(Schema::new(fields));
    let mut arrays: Vec<ArrayRef> = columns
        .iter()
        .enumerate()
        .map(|(c, v)| {
            let values = v
                .iter()
                .enumerate()
                .map(|(r, x)| (null_at != Some(r) || c != 4).then_some(*x));
            Arc::new(Float64Array::from_iter(values)) as ArrayRef
        })
        .collect();
    arrays.push(Arc::new(Int64Array::from_iter_values(0..ROWS as i64)));
    let batch = RecordBatch::try_new(Arc::clone(&schema), arrays).expect("batch");
    let props = WriterProperties::builder()
        .set_max_row_group_row_count(Some(10_000))
        .build();
    let file = std::fs::File::create(path).expect("create");
    let mut w = ArrowWriter::try_new(file, schema, Some(props)).expect("writer");
    w.write(&batch).expect("write");
    w.close().expect("close");
}

fn write_csv(path: &Path, columns: &[Vec<f64>]) {
    let mut text = STATE_COLUMNS.join(",") + ",id\n";
    for r in 0..ROWS {
        for column in columns {
            text.push_str(&format!("{:?},", column[r]));
        }
        text.push_str(&format!("{r}\n"));
    }
    std::fs::write(path, text).expect("write csv");
}

/// Every Float64 output column, compared bit for bit (nulls included).
fn assert_same_results(a: &RecordBatch, b: &RecordBatch, from: &str) {
    assert_eq!(a.num_rows(), ROWS);
    assert_eq!(b.num_rows(), ROWS);
    let mut compared = 0;
    for field in a.schema().fields() {
        let name = field.name();
        if STATE_COLUMNS.contains(&name.as_str()) || name == "id" {
            continue;
        }
        let (x, y) = (
            a.column_by_name(name).expect("column"),
            b.column_by_name(name)
                .unwrap_or_else(|| panic!("{name} in {from}")),
        );
        if let (Some(x), Some(y)) = (
            x.as_any().downcast_ref::<Float64Array>(),
            y.as_any().downcast_ref::<Float64Array>(),
        ) {
            for r in 0..ROWS {
                assert_eq!(x.is_null(r), y.is_null(r), "{name} row {r}");
                if !x.is_null(r) {
                    assert_eq!(x.value(r).to_bits(), y.value(r).to_bits(), "{name} row {r}");
                }
            }
            compared += 1;
        } else {
            assert_eq!(x.as_ref(), y.as_ref(), "{name}");
        }
    }
    assert!(compared >= 10, "{compared} numeric output columns compared");
}

/// `pardyn inverse` of the seed robot on `states` into `out`, with `extra`
/// options.
fn seed_inverse(states: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "inverse",
        "-r",
        "workloads/robots/seed.toml",
        "-s",
        s(states),
        "-o",
        s(out),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

/// `command`'s output table for `input` read whole and computed at once.
fn whole_file(command: &str, robot: &str, input: &Path) -> RecordBatch {
    use pardyn::exec::StateColumns;
    let robot = pardyn::Robot::from_file(&crate::support::root().join(robot)).expect("robot");
    let table = pardyn::io::read_states(input).expect("states");
    assert_eq!(table.rows, ROWS);
    let states = StateColumns::new(table.columns.each_ref().map(Vec::as_slice)).expect("columns");
    if command == "inverse" {
        let results = pardyn::exec::inverse_columns(&robot, states, 1024, &|_| {});
        pardyn::output::inverse_table(&robot, &table.passthrough, &results).expect("table")
    } else {
        let model = pardyn::dynamics::CapacityModel::new(&robot);
        let samples = pardyn::exec::capacity::capacity_of_states(&model, states, 1024, &|_| {});
        pardyn::output::capacity_table(&table.passthrough, &samples).expect("table")
    }
}

#[test]
fn pieces_give_the_bits_of_the_whole_file() {
    let dir = tmp();
    let columns = state_columns();
    let (parquet, csv) = (dir.path().join("s.parquet"), dir.path().join("s.csv"));
    write_parquet(&parquet, &columns, None);
    write_csv(&csv, &columns);
    for command in ["inverse", "capacity"] {
        let robot = if command == "inverse" {
            "workloads/robots/seed.toml"
        } else {
            "workloads/robots/industrial.toml"
        };
        let outs = [&parquet, &csv].map(|input| {
            let out = dir.path().join(format!(
                "{command}-{}.parquet",
                input.extension().and_then(|e| e.to_str()).unwrap_or("")
            ));
            let o = run(&[command, "-r", robot, "-s", s(input), "-o", s(&out), "-q"]);
            assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
            out
        });
        let whole = whole_file(command, robot, &parquet);
        let (a, b) = (read_parquet(&outs[0]), read_parquet(&outs[1]));
        assert_same_results(&whole, &a, command);
        assert_same_results(&whole, &b, command);
        let ids = a
            .column_by_name("id")
            .and_then(|c| c.as_any().downcast_ref::<Int64Array>().cloned())
            .expect("id passes through");
        assert!(ids
            .values()
            .iter()
            .enumerate()
            .all(|(r, id)| *id == r as i64));
        let status = a.column_by_name("status").expect("status");
        assert_eq!(status.null_count(), 0);
    }
}

#[test]
fn an_error_in_a_later_piece_names_its_row_and_leaves_no_output() {
    let dir = tmp();
    let csv = dir.path().join("s.csv");
    write_csv(&csv, &state_columns());
    // A cell that is not a number, in the third piece (line 0 is the header).
    let bad_row = 2 * PIECE_ROWS + 5;
    let text = std::fs::read_to_string(&csv).expect("csv");
    let text: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| match i == bad_row {
            true => format!("oops{}\n", &l[l.find(',').expect("cells")..]),
            false => format!("{l}\n"),
        })
        .collect();
    std::fs::write(&csv, text).expect("write");
    let out = dir.path().join("out.parquet");
    let o = seed_inverse(&csv, &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let message = stderr(&o);
    assert!(
        message.contains(&format!("row {bad_row}")) && message.contains("oops"),
        "{message}"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .expect("list")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("s.csv")], "{left:?}");
}

/// A null in a state column (Parquet) or an empty cell (CSV) gives that row
/// the status `missing_input` and null efforts; every other row is computed
/// as if the row were not there, the summary counts it, the exit code is 3.
#[test]
fn missing_values_are_per_row() {
    let dir = tmp();
    let columns = state_columns();
    let row = PIECE_ROWS + 777;
    let parquet = dir.path().join("s.parquet");
    write_parquet(&parquet, &columns, Some(row));
    let csv = dir.path().join("s.csv");
    write_csv(&csv, &columns);
    let text = std::fs::read_to_string(&csv).expect("csv");
    // Empty the `pitch` cell (column 4) of data row `row + 1` (0-based `row`).
    let text: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| match i == row + 1 {
            true => {
                let mut cells: Vec<&str> = l.split(',').collect();
                cells[4] = "";
                format!("{}\n", cells.join(","))
            }
            false => format!("{l}\n"),
        })
        .collect();
    std::fs::write(&csv, text).expect("write");
    let seed = "workloads/robots/seed.toml";
    let intact = dir.path().join("intact.parquet");
    write_parquet(&intact, &columns, None);
    let reference = whole_file("inverse", seed, &intact);
    let text_of = |b: &RecordBatch| {
        let c = b.column_by_name("status").expect("status");
        c.as_any()
            .downcast_ref::<arrow::array::StringArray>()
            .expect("text")
            .clone()
    };
    let expected_status = text_of(&reference);
    for input in [&parquet, &csv] {
        let out = input.with_extension("out.parquet");
        let o = seed_inverse(input, &out, &[]);
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        assert!(stderr(&o).contains("  1 missing_input"), "{}", stderr(&o));
        let b = read_parquet(&out);
        let status = text_of(&b);
        for r in 0..ROWS {
            let want = if r == row {
                "missing_input"
            } else {
                expected_status.value(r)
            };
            assert_eq!(status.value(r), want, "row {r} of {}", input.display());
        }
        for i in 1..=6 {
            let name = format!("tau_{i}");
            let (x, y) = (
                reference.column_by_name(&name).expect("tau"),
                b.column_by_name(&name).expect("tau"),
            );
            let x = x.as_any().downcast_ref::<Float64Array>().expect("f64");
            let y = y.as_any().downcast_ref::<Float64Array>().expect("f64");
            assert!(y.is_null(row), "{name}: null where the input is missing");
            for r in (0..ROWS).filter(|&r| r != row) {
                assert_eq!(x.is_null(r), y.is_null(r), "{name} row {r}");
                if !x.is_null(r) {
                    assert_eq!(x.value(r).to_bits(), y.value(r).to_bits(), "{name} row {r}");
                }
            }
        }
    }
}

/// `--compression`, `--row-group-rows` and `--columns` shape the file, not
/// its values: the chosen columns, in the given order, with their units and
/// the provenance, equal the full output's.
#[test]
fn output_options_choose_codec_row_groups_and_columns() {
    use parquet::basic::Compression;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let dir = tmp();
    let input = dir.path().join("s.parquet");
    write_parquet(&input, &state_columns(), None);
    let (full, some) = (
        dir.path().join("full.parquet"),
        dir.path().join("some.parquet"),
    );
    let o = seed_inverse(&input, &full, &["-q"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let o = seed_inverse(
        &input,
        &some,
        &[
            "-q",
            "--compression",
            "snappy",
            "--row-group-rows",
            "50000",
            "--columns",
            "tau_3,status,id",
        ],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let (a, b) = (read_parquet(&full), read_parquet(&some));
    let names: Vec<String> = b
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert_eq!(names, ["tau_3", "status", "id"]);
    for name in &names {
        assert_eq!(
            a.column_by_name(name).expect("in the full output").as_ref(),
            b.column_by_name(name).expect("chosen").as_ref(),
            "{name}"
        );
    }
    let unit = b.schema().field(0).metadata().get("unit").cloned();
    assert_eq!(unit.as_deref(), Some("N"));
    let reader =
        SerializedFileReader::new(std::fs::File::open(&some).expect("open")).expect("read");
    let meta = reader.metadata();
    assert_eq!(meta.num_row_groups(), ROWS.div_ceil(50_000));
    assert_eq!(meta.row_group(0).num_rows(), 50_000);
    assert_eq!(
        meta.row_group(0).column(0).compression(),
        Compression::SNAPPY
    );
    let keys: Vec<&str> = meta
        .file_metadata()
        .key_value_metadata()
        .map(|kv| kv.iter().map(|k| k.key.as_str()).collect())
        .unwrap_or_default();
    assert!(keys.contains(&"pardyn.robot_sha256"), "{keys:?}");

    let o = seed_inverse(&input, &some, &["--columns", "tau_7"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no column `tau_7`") && stderr(&o).contains("tau_6"));
    let o = seed_inverse(&input, &some, &["--compression", "zip"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("snappy"), "{}", stderr(&o));
}

/// `--part-rows` writes a folder of Parquet parts: every part but the last
/// full, each with the provenance, and read back in order (by pardyn
/// itself, as a state file) they are the single file's rows. A `.csv`
/// output, or a file where the folder would go, is refused and left as it
/// was.
#[test]
fn part_rows_write_a_folder_of_parts_that_reads_as_the_one_file() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let dir = tmp();
    let input = dir.path().join("s.parquet");
    write_parquet(&input, &state_columns(), None);
    let (whole, parts) = (dir.path().join("whole.parquet"), dir.path().join("parts"));
    let o = seed_inverse(&input, &whole, &["-q"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let part_rows = 60_000;
    let o = seed_inverse(
        &input,
        &parts,
        &["-q", "--part-rows", &part_rows.to_string()],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let mut names: Vec<String> = std::fs::read_dir(&parts)
        .expect("a folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let expected: Vec<String> = (0..ROWS.div_ceil(part_rows))
        .map(|k| format!("part-{k:06}.parquet"))
        .collect();
    assert_eq!(names, expected);
    for (k, name) in names.iter().enumerate() {
        let file = std::fs::File::open(parts.join(name)).expect("open");
        let meta = SerializedFileReader::new(file)
            .expect("read")
            .metadata()
            .clone();
        let rows = meta.file_metadata().num_rows() as usize;
        assert_eq!(rows, part_rows.min(ROWS - k * part_rows), "{name}");
        let keys = meta
            .file_metadata()
            .key_value_metadata()
            .cloned()
            .unwrap_or_default();
        assert!(
            keys.iter().any(|kv| kv.key == "pardyn.robot_sha256"),
            "{name}"
        );
    }
    let batches: Vec<RecordBatch> = names.iter().map(|n| read_parquet(&parts.join(n))).collect();
    let joined = arrow::compute::concat_batches(&batches[0].schema(), &batches).expect("concat");
    let a = read_parquet(&whole);
    assert_eq!(joined.num_columns(), a.num_columns());
    for (c, field) in a.schema().fields().iter().enumerate() {
        assert_eq!(
            joined.column(c).as_ref(),
            a.column(c).as_ref(),
            "{}",
            field.name()
        );
    }
    // Parts of the state columns, read back by pardyn as one state file,
    // give the single file's rows in order.
    let states = dir.path().join("states");
    let columns = format!("{},id", STATE_COLUMNS.join(","));
    let o = seed_inverse(
        &input,
        &states,
        &["-q", "--part-rows", "50000", "--columns", &columns],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let again = dir.path().join("again.parquet");
    let o = seed_inverse(&states, &again, &["-q"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let b = read_parquet(&again);
    for name in ["id", "tau_1", "q_6", "status"] {
        assert_eq!(
            a.column_by_name(name).expect("whole").as_ref(),
            b.column_by_name(name).expect("from the parts").as_ref(),
            "{name}"
        );
    }

    let csv = dir.path().join("out.csv");
    let o = seed_inverse(&input, &csv, &["--part-rows", "10"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--part-rows"), "{}", stderr(&o));
    assert!(!csv.exists());
    let o = seed_inverse(&input, &whole, &["-q", "--part-rows", "10"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("folder"), "{}", stderr(&o));
    assert!(whole.is_file(), "the file there is left as it was");
}

/// `pardyn direct` reads its two row-aligned files in step, whatever
/// pieces each comes in: the efforts of `pardyn inverse` (Parquet, small
/// row groups) give back the states' accelerations beside the states as
/// CSV; a shorter effort file is an error naming both and leaves no output.
#[test]
fn direct_reads_states_and_efforts_in_step() {
    let dir = tmp();
    let columns = state_columns();
    let (parquet, csv) = (dir.path().join("s.parquet"), dir.path().join("s.csv"));
    write_parquet(&parquet, &columns, None);
    write_csv(&csv, &columns);
    let seed = "workloads/robots/seed.toml";
    let efforts = dir.path().join("tau.parquet");
    let o = seed_inverse(
        &parquet,
        &efforts,
        &[
            "-q",
            "--row-group-rows",
            "7000",
            "--columns",
            "tau_1,tau_2,tau_3,tau_4,tau_5,tau_6",
        ],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let out = dir.path().join("direct.parquet");
    let o = run(&[
        "direct",
        "-r",
        seed,
        "-s",
        s(&csv),
        "-t",
        s(&efforts),
        "-o",
        s(&out),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let b = read_parquet(&out);
    assert_eq!(b.num_rows(), ROWS);
    let status = b.column_by_name("status").expect("status");
    let status = status
        .as_any()
        .downcast_ref::<arrow::array::StringArray>()
        .expect("text");
    let mut checked = 0;
    for (k, name) in ["ax", "ay", "az", "dwx", "dwy", "dwz"].iter().enumerate() {
        let a = b.column_by_name(name).expect("acceleration");
        let a = a.as_any().downcast_ref::<Float64Array>().expect("f64");
        for (r, expected) in columns[12 + k].iter().enumerate() {
            let expected = *expected;
            if status.value(r) == "ok" {
                assert!(
                    (a.value(r) - expected).abs() <= 1e-9 * (1.0 + expected.abs()),
                    "{name} row {r}"
                );
                checked += 1;
            } else {
                assert!(a.is_null(r));
            }
        }
    }
    assert!(checked > 6 * ROWS * 9 / 10, "{checked}");

    let short = dir.path().join("short.csv");
    let text = std::fs::read_to_string(&csv).expect("csv");
    let keep: String = text
        .lines()
        .take(PIECE_ROWS + 11)
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&short, keep).expect("write");
    std::fs::remove_file(&out).expect("remove");
    let o = run(&[
        "direct",
        "-r",
        seed,
        "-s",
        s(&short),
        "-t",
        s(&efforts),
        "-o",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let message = stderr(&o);
    assert!(
        message.contains("short.csv")
            && message.contains("tau.parquet")
            && message.contains(&format!("{} rows", PIECE_ROWS + 10)),
        "{message}"
    );
    assert!(!out.exists());
}
