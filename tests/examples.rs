//! Every command example of `pardyn --help` and of the README runs on the
//! shipped files (its outputs sent to a temporary folder) and succeeds.

use std::path::Path;

use crate::support::{pardyn, root, s, tmp};

/// The `pardyn ...` examples at the end of `pardyn --help`, unwrapped.
fn help_examples() -> Vec<Vec<String>> {
    let o = pardyn()
        .arg("--help")
        .env("COLUMNS", "1000")
        .output()
        .expect("pardyn --help");
    let text = String::from_utf8(o.stdout).expect("utf-8");
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("pardyn "))
        .map(|l| l.split_whitespace().map(str::to_string).collect())
        .collect()
}

/// The `cargo run --release -- ...` lines of the README's `sh` blocks,
/// continuation lines joined and comments dropped.
fn readme_examples() -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let mut out = Vec::new();
    let mut in_sh = false;
    let mut line = String::new();
    for l in text.lines() {
        if l.starts_with("```") {
            in_sh = l == "```sh";
            continue;
        }
        if !in_sh {
            continue;
        }
        let l = l.split(" #").next().unwrap_or("").trim_end();
        if let Some(head) = l.strip_suffix('\\') {
            line.push_str(head);
            continue;
        }
        line.push_str(l);
        if let Some(args) = line.trim().strip_prefix("cargo run --release -- ") {
            out.push(args.split_whitespace().map(str::to_string).collect());
        }
        line.clear();
    }
    out
}

/// The example with its outputs in `dir`: `--out X` becomes `dir/X`'s
/// file name, and a run or simulation without `--out` gets one.
fn redirected(args: &[String], dir: &Path, i: usize) -> Vec<String> {
    let mut out: Vec<String> = args.to_vec();
    match out.iter().position(|a| a == "--out" || a == "-o") {
        Some(k) => {
            let name = Path::new(&out[k + 1])
                .file_name()
                .expect("an output name")
                .to_owned();
            out[k + 1] = s(&dir.join(format!("{i}-{}", name.to_string_lossy()))).to_string();
        }
        None if matches!(args[0].as_str(), "run" | "simulate") => {
            out.push("--out".into());
            out.push(s(&dir.join(format!("{i}-{}", args[0]))).to_string());
        }
        None => {}
    }
    out
}

#[test]
fn every_example_of_the_help_and_the_readme_runs() {
    let help = help_examples();
    let readme = readme_examples();
    assert!(help.len() >= 5, "{help:?}");
    assert!(readme.len() >= 6, "{readme:?}");
    let dir = tmp();
    for (i, example) in help.iter().chain(&readme).enumerate() {
        let args = redirected(example, dir.path(), i);
        let mut command = pardyn();
        command.args(&args);
        if args[0] != "check" {
            command.arg("-q");
        }
        let o = command.output().expect("start pardyn");
        // 3: the output is written, some samples had no solution.
        assert!(
            matches!(o.status.code(), Some(0 | 3)),
            "`pardyn {}` failed ({}): {}",
            example.join(" "),
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
