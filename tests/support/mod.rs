//! Helpers the integration tests share: the project's folder, the built
//! command, and running it. The oracle (`tests/oracle`) keeps its own
//! reader and model and uses none of this.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

/// The repository's root (where `workloads/` is).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The built `pardyn` command, run from the repository's root.
pub fn pardyn() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_pardyn"));
    c.current_dir(root());
    c
}

/// Runs `pardyn ARGS` to completion.
pub fn run(args: &[&str]) -> Output {
    pardyn().args(args).output().expect("start pardyn")
}

/// Starts `pardyn ARGS` with its output discarded (to kill it mid-way).
pub fn spawn_quiet(args: &[&str]) -> Child {
    pardyn()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start pardyn")
}

/// What the command wrote on stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The output, after asserting that the command succeeded.
pub fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "pardyn failed ({}): {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// A path as the `&str` a command line takes.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// A whole Parquet file as one batch.
pub fn read_parquet(path: &Path) -> arrow::record_batch::RecordBatch {
    let file = std::fs::File::open(path).expect("open");
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .expect("parquet")
        .build()
        .expect("reader");
    let batches: Vec<_> = reader.map(|b| b.expect("batch")).collect();
    arrow::compute::concat_batches(&batches[0].schema(), &batches).expect("concat")
}

/// A fresh temporary folder.
pub fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("tempdir")
}

/// Every file under `dir`, as paths relative to it, sorted.
pub fn files_under(dir: &Path) -> Vec<PathBuf> {
    fn walk(base: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                walk(base, &path, out);
            } else {
                out.push(path.strip_prefix(base).expect("under base").to_path_buf());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// `b` holds exactly the files of `a`, each byte for byte the same.
pub fn assert_same_files(a: &Path, b: &Path) {
    let (fa, fb) = (files_under(a), files_under(b));
    assert_eq!(fa, fb, "the files of {} and {}", a.display(), b.display());
    for f in &fa {
        let (x, y) = (
            std::fs::read(a.join(f)).expect("read"),
            std::fs::read(b.join(f)).expect("read"),
        );
        assert!(
            x == y,
            "{} differs from {} ({} and {} bytes)",
            b.join(f).display(),
            a.join(f).display(),
            y.len(),
            x.len()
        );
    }
}
