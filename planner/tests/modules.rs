//! The planner library's modules depend on each other one way: the graph of `crate::NAME`
//! uses between the top-level modules of `src/` has no cycle, and every module uses only
//! modules of the layers above its own in the order the crate docs (`src/lib.rs`, "Module
//! dependencies") state. Comments are ignored (a doc link is no dependency).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every `.rs` file under `dir`.
fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("read src/") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// The identifiers that follow `crate::` in `code`, including each of a group
/// `crate::{a, b::c}` (only its first path segments count, which is enough here).
fn crate_uses(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(at) = rest.find("crate::") {
        rest = &rest[at + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for item in group[..end].split(',') {
                let name: String = item
                    .trim()
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                out.push(name);
            }
        } else {
            out.push(
                rest.chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect(),
            );
        }
    }
    out
}

/// The top-level modules of the library and the other top-level modules each uses.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let root = src();
    let mut all = Vec::new();
    files(&root, &mut all);
    let module_of = |path: &Path| -> String {
        let rel = path.strip_prefix(&root).expect("under src/");
        let first = rel.components().next().expect("a file name");
        let name = first.as_os_str().to_string_lossy();
        name.trim_end_matches(".rs").to_string()
    };
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for path in &all {
        let m = module_of(path);
        // The library root uses everything; the binary is not part of the library.
        if m == "lib" || m == "main" {
            continue;
        }
        graph.entry(m).or_default();
    }
    for path in &all {
        let m = module_of(path);
        if !graph.contains_key(&m) {
            continue;
        }
        let text = std::fs::read_to_string(path).expect("read a source file");
        for line in text.lines() {
            let code = line.split("//").next().unwrap_or("");
            for used in crate_uses(code) {
                if used != m && graph.contains_key(&used) {
                    graph.get_mut(&m).unwrap().insert(used);
                }
            }
        }
    }
    graph
}

/// The layers of the crate docs' "Module dependencies" list: the modules linked on each
/// numbered item.
fn documented_layers() -> Vec<Vec<String>> {
    let lib = std::fs::read_to_string(src().join("lib.rs")).expect("read lib.rs");
    let section = lib
        .split("//! # Module dependencies")
        .nth(1)
        .expect("lib.rs has a \"Module dependencies\" section");
    // Each item is `N. text`, continued on lines indented under it; anything else after
    // the first item ends the list.
    let mut layers: Vec<String> = Vec::new();
    for line in section.lines() {
        let doc = line.trim_start().strip_prefix("//!").unwrap_or("");
        let item = doc
            .trim_start()
            .split_once(". ")
            .filter(|(n, _)| !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()));
        if let Some((_, text)) = item {
            layers.push(text.to_string());
        } else if doc.starts_with("    ") && !layers.is_empty() {
            layers.last_mut().unwrap().push_str(doc);
        } else if !layers.is_empty() {
            break;
        }
    }
    layers
        .iter()
        .map(|item| {
            // Only the modules the item names first, before any parenthesis (which may
            // mention others).
            let mut names = Vec::new();
            let mut depth = 0usize;
            let mut rest = item.as_str();
            while let Some(c) = rest.chars().next() {
                match c {
                    '(' => depth += 1,
                    ')' => depth = depth.saturating_sub(1),
                    '[' if depth == 0 && rest.starts_with("[`") => {
                        let end = rest[2..].find('`').map(|e| e + 2).unwrap_or(rest.len());
                        names.push(rest[2..end].to_string());
                    }
                    _ => {}
                }
                rest = &rest[c.len_utf8()..];
            }
            names
        })
        .collect()
}

#[test]
fn module_uses_have_no_cycle() {
    let graph = graph();
    assert!(graph.contains_key("space") && graph.contains_key("scenario"));
    // Depth-first search; a module met again while still on the stack closes a cycle.
    fn visit(
        m: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) {
        if done.contains(m) {
            return;
        }
        if let Some(at) = stack.iter().position(|s| s == m) {
            panic!("import cycle: {} -> {m}", stack[at..].join(" -> "));
        }
        stack.push(m.to_string());
        for d in &graph[m] {
            visit(d, graph, stack, done);
        }
        stack.pop();
        done.insert(m.to_string());
    }
    let mut done = BTreeSet::new();
    for m in graph.keys() {
        visit(m, &graph, &mut Vec::new(), &mut done);
    }
}

#[test]
fn modules_use_only_the_layers_above_their_own_as_documented() {
    let graph = graph();
    let layers = documented_layers();
    let mut layer_of = BTreeMap::new();
    for (k, names) in layers.iter().enumerate() {
        for n in names {
            layer_of.insert(n.clone(), k);
        }
    }
    let mut wrong = Vec::new();
    for (m, uses) in &graph {
        let Some(&lm) = layer_of.get(m) else {
            wrong.push(format!("{m} is not in the list of lib.rs"));
            continue;
        };
        for u in uses {
            match layer_of.get(u) {
                Some(&lu) if lu < lm => {}
                Some(&lu) => wrong.push(format!(
                    "{m} (layer {}) uses {u} (layer {})",
                    lm + 1,
                    lu + 1
                )),
                None => wrong.push(format!("{u} is not in the list of lib.rs")),
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "the module order of lib.rs does not hold:\n{}",
        wrong.join("\n")
    );
}
