//! `pardyn bench`: its JSON figures and its refusal of a robot without
//! `home`.

use crate::support::run as pardyn;

const SEED: &str = "workloads/robots/seed.toml";

/// The number after `"key":` in a flat JSON object.
fn number(json: &str, key: &str) -> f64 {
    let tag = format!("\"{key}\":");
    let at = json
        .find(&tag)
        .unwrap_or_else(|| panic!("no key {key} in {json}"));
    let rest = json[at + tag.len()..].trim_start();
    let end = rest
        .find(|c: char| c == ',' || c == '}' || c.is_whitespace())
        .unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|e| panic!("{key}: {e} in {json}"))
}

#[test]
fn bench_json_has_every_figure_and_the_leg_kind() {
    let o = pardyn(&[
        "bench",
        "--robot",
        SEED,
        "--samples",
        "20000",
        "--threads",
        "2",
        "--rounds",
        "3",
        "--json",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let stdout = String::from_utf8(o.stdout).expect("utf8");
    let json = stdout.trim();
    assert_eq!(stdout.lines().count(), 1, "one line: {stdout}");
    assert!(json.starts_with('{') && json.ends_with('}'), "{json}");
    assert_eq!(json.matches('{').count(), 1, "one flat object: {json}");
    assert_eq!(number(json, "samples"), 20000.0);
    assert_eq!(number(json, "threads"), 2.0);
    assert_eq!(number(json, "rounds"), 3.0);
    for key in [
        "scalar_ns_per_sample",
        "batched_ns_per_sample",
        "sweep_ns_per_sample",
        "payload_variants_ns_per_sample",
        "batched_one_thread_ns_per_sample_ups",
        "batched_one_thread_ns_per_sample_rus",
        "batched_one_thread_ns_per_sample_pus",
    ] {
        let ns = number(json, key);
        assert!(ns.is_finite() && ns > 0.0, "{key} = {ns}");
    }
    assert_eq!(number(json, "payload_variants"), 100.0);
    assert!(json.contains("\"leg_kind\": \"ups\""), "{json}");
    assert!(!stderr.contains("warning"), "all states ok: {stderr}");
}

#[test]
fn bench_needs_a_home_pose() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(SEED))
        .expect("seed robot");
    let without: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("home"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(without, text, "the seed robot has a home line");
    let robot = dir.path().join("no-home.toml");
    std::fs::write(&robot, without).expect("write");
    let o = pardyn(&[
        "bench",
        "--robot",
        robot.to_str().expect("utf8"),
        "--samples",
        "10",
        "--json",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("home"), "{stderr}");
    assert!(o.stdout.is_empty(), "nothing on stdout");
}

#[test]
fn bench_rejects_zero_samples() {
    let o = pardyn(&["bench", "--robot", SEED, "--samples", "0"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn bench_rejects_zero_rounds() {
    let o = pardyn(&["bench", "--robot", SEED, "--rounds", "0"]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("--rounds"), "{stderr}");
}
