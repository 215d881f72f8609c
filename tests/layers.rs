//! The module graph has no cycles: in each crate, among the children of
//! every module, no child reaches a sibling that reaches back to it
//! (`ARCHITECTURE.md`, "Invariants"). References are read from the source:
//! `crate::a::b` paths and `super::sibling` paths outside comments and unit
//! tests.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::support::root;

/// Module path (`["exec", "run"]`) of every `.rs` file under `src`.
fn modules(src: &Path) -> BTreeMap<Vec<String>, String> {
    fn walk(src: &Path, dir: &Path, out: &mut BTreeMap<Vec<String>, String>) {
        for entry in std::fs::read_dir(dir).expect("read_dir") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                walk(src, &path, out);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let rel = path.strip_prefix(src).expect("under src");
            let mut parts: Vec<String> = rel
                .with_extension("")
                .iter()
                .map(|p| p.to_string_lossy().into_owned())
                .collect();
            if matches!(
                parts.last().map(String::as_str),
                Some("mod" | "lib" | "main")
            ) {
                parts.pop();
            }
            out.insert(parts, std::fs::read_to_string(&path).expect("read"));
        }
    }
    let mut out = BTreeMap::new();
    walk(src, src, &mut out);
    out
}

/// The module paths a file refers to: `crate::x::y` and `super::x`.
fn references(module: &[String], text: &str, known: &BTreeSet<Vec<String>>) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let ident = |s: &str| -> Vec<String> {
        s.split("::")
            .map(|p| {
                p.chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect::<String>()
            })
            .take_while(|p| !p.is_empty())
            .collect()
    };
    for (i, _) in text.match_indices("crate::") {
        if text[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_') {
            continue; // `pardyn_core::` and the like
        }
        out.push(ident(&text[i + "crate::".len()..]));
    }
    // `super::` from a file means its parent module (or, from mod.rs, the
    // grandparent): only `super::sibling::...` can make a sibling edge.
    for (i, _) in text.match_indices("super::") {
        let mut base: Vec<String> = module.to_vec();
        base.pop();
        let tail = ident(&text[i + "super::".len()..]);
        base.extend(tail);
        out.push(base);
    }
    out.into_iter()
        .filter_map(|path| {
            (1..=path.len())
                .rev()
                .map(|n| path[..n].to_vec())
                .find(|p| known.contains(p))
        })
        .collect()
}

/// A cycle among the children of each module, if any.
fn cycles(src: &Path) -> Vec<String> {
    let files = modules(src);
    let known: BTreeSet<Vec<String>> = files.keys().cloned().collect();
    // Edges between siblings: child of P containing the file -> child of P
    // containing the target.
    let mut edges: BTreeMap<Vec<String>, BTreeSet<(String, String)>> = BTreeMap::new();
    for (module, text) in &files {
        // Unit tests may reach anywhere: only the code before them counts,
        // and comments (a doc link up the layers is no dependency) do not.
        let code: String = text
            .split("#[cfg(test)]")
            .next()
            .unwrap_or(text)
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        for target in references(module, &code, &known) {
            let common = module
                .iter()
                .zip(&target)
                .take_while(|(a, b)| a == b)
                .count();
            if common < module.len() && common < target.len() {
                edges
                    .entry(module[..common].to_vec())
                    .or_default()
                    .insert((module[common].clone(), target[common].clone()));
            }
        }
    }
    let mut found = Vec::new();
    for (parent, e) in &edges {
        let next = |a: &str| -> Vec<&str> {
            e.iter()
                .filter(|(x, _)| x == a)
                .map(|(_, y)| y.as_str())
                .collect()
        };
        for (a, b) in e {
            // A path from b back to a closes a cycle through the edge a -> b.
            let mut stack = vec![b.as_str()];
            let mut seen = BTreeSet::new();
            while let Some(n) = stack.pop() {
                if n == a {
                    found.push(format!(
                        "{}: {a} -> {b} -> ... -> {a}",
                        if parent.is_empty() {
                            "crate".to_string()
                        } else {
                            parent.join("::")
                        }
                    ));
                    break;
                }
                if seen.insert(n) {
                    stack.extend(next(n));
                }
            }
        }
    }
    found
}

#[test]
fn the_core_crate_has_no_module_cycles() {
    let c = cycles(&root().join("crates/pardyn-core/src"));
    assert!(
        c.is_empty(),
        "module cycles in pardyn-core:\n{}",
        c.join("\n")
    );
}

#[test]
fn the_pardyn_crate_has_no_module_cycles() {
    let c = cycles(&root().join("src"));
    assert!(c.is_empty(), "module cycles in pardyn:\n{}", c.join("\n"));
}

#[test]
fn the_cycle_check_sees_a_cycle() {
    let dir = crate::support::tmp();
    std::fs::write(dir.path().join("lib.rs"), "mod a;\nmod b;\n").expect("write");
    std::fs::write(dir.path().join("a.rs"), "use crate::b::B;\npub struct A;\n").expect("write");
    std::fs::write(dir.path().join("b.rs"), "use crate::a::A;\npub struct B;\n").expect("write");
    assert_eq!(cycles(dir.path()).len(), 2);
}

#[test]
fn the_core_crate_links_no_output_format_threads_or_command_line() {
    let manifest = std::fs::read_to_string(root().join("crates/pardyn-core/Cargo.toml"))
        .expect("core manifest");
    let deps = manifest
        .split("[dependencies]")
        .nth(1)
        .and_then(|d| d.split("\n[").next())
        .expect("[dependencies]");
    for banned in ["arrow", "parquet", "plotters", "clap", "rayon", "indicatif"] {
        assert!(
            !deps.lines().any(|l| l.trim_start().starts_with(banned)),
            "pardyn-core depends on {banned}"
        );
    }
}
