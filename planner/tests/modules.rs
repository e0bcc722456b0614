//! The planner library's modules depend on each other one way. The crate docs
//! (`src/lib.rs`, "Module dependencies") list the library's modules in numbered layers; a
//! listed module holds its file and every module below it that is not listed itself
//! (`methods::orders` holds `methods/orders/*.rs`, `space::pairs` is listed on its own);
//! a folder's `mod.rs` that only declares its modules needs no place in the list.
//! Every use of another module (`crate::a::b`, `super::a`, `self::a` and a child's name,
//! `a::b`, in `use` trees and in paths alike) is read from the source with comments and
//! literals left out (a doc link is no dependency), and each listed module may use only
//! modules of the layers above its own, so the graph of uses has no cycle. `lib.rs` is the
//! crate's front: docs, module declarations and re-exports, at most 200 lines; no module
//! uses a re-export of the crate root (each names the module that holds what it uses).
//! Every file starts with its `//!` docs and has at most 800 lines.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// One source file: its module path (`[]` for `lib.rs`, `["a", "b"]` for `a/b.rs` or
/// `a/b/mod.rs`) and its text.
struct Source {
    file: PathBuf,
    module: Vec<String>,
    text: String,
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

/// The library's source files (the binary's `main.rs`, if any, is not part of it).
fn sources() -> Vec<Source> {
    let root = src();
    let mut all = Vec::new();
    files(&root, &mut all);
    all.sort();
    all.into_iter()
        .filter(|path| path.file_name().is_some_and(|n| n != "main.rs"))
        .map(|file| {
            let rel = file.strip_prefix(&root).expect("under src/");
            let mut module: Vec<String> = rel
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            let last = module.pop().expect("a file name");
            let stem = last.trim_end_matches(".rs");
            if stem != "mod" && stem != "lib" {
                module.push(stem.to_string());
            }
            let text = std::fs::read_to_string(&file).expect("read a source file");
            Source { file, module, text }
        })
        .collect()
}

/// `code` with comments, string literals and character literals blanked out (lines kept),
/// so that what is left is code whose braces balance.
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let ident = |x: char| x.is_ascii_alphanumeric() || x == '_';
    let mut k = 0;
    // Blanks c[from..to], keeping its newlines.
    let blank = |out: &mut String, from: usize, to: usize| {
        for &x in &c[from..to.min(c.len())] {
            out.push(if x == '\n' { '\n' } else { ' ' });
        }
    };
    while k < c.len() {
        let next = c.get(k + 1).copied();
        let prev_ident = k > 0 && ident(c[k - 1]);
        // A byte literal's `b` is no identifier before its quote.
        let byte = k > 0 && c[k - 1] == 'b' && (k < 2 || !ident(c[k - 2]));
        if c[k] == '/' && next == Some('/') {
            let end = c[k..]
                .iter()
                .position(|&x| x == '\n')
                .map_or(c.len(), |e| k + e);
            blank(&mut out, k, end);
            k = end;
        } else if c[k] == '/' && next == Some('*') {
            let end = (k + 2..c.len().saturating_sub(1))
                .find(|&e| c[e] == '*' && c[e + 1] == '/')
                .map_or(c.len(), |e| e + 2);
            blank(&mut out, k, end);
            k = end;
        } else if c[k] == 'r' && !prev_ident && matches!(next, Some('"') | Some('#')) {
            // A raw string: r"..." or r#"..."#.
            let hashes = c[k + 1..].iter().take_while(|&&x| x == '#').count();
            if c.get(k + 1 + hashes) != Some(&'"') {
                out.push(c[k]);
                k += 1;
                continue;
            }
            let mut e = k + 2 + hashes;
            while e < c.len()
                && !(c[e] == '"'
                    && c[e + 1..]
                        .iter()
                        .take(hashes)
                        .filter(|&&x| x == '#')
                        .count()
                        == hashes)
            {
                e += 1;
            }
            let end = (e + 1 + hashes).min(c.len());
            blank(&mut out, k, end);
            k = end;
        } else if c[k] == '"' {
            let mut e = k + 1;
            while e < c.len() && c[e] != '"' {
                e += if c[e] == '\\' { 2 } else { 1 };
            }
            blank(&mut out, k, e + 1);
            k = e + 1;
        } else if c[k] == '\'' && (!prev_ident || byte) {
            // A character literal ('x', '\n', '\u{..}'), or a lifetime (kept).
            let end = if next == Some('\\') {
                c[k + 2..]
                    .iter()
                    .position(|&x| x == '\'')
                    .map(|e| k + 3 + e)
            } else if c.get(k + 2) == Some(&'\'') {
                Some(k + 3)
            } else {
                None
            };
            match end {
                Some(end) => {
                    blank(&mut out, k, end);
                    k = end;
                }
                None => {
                    out.push(c[k]);
                    k += 1;
                }
            }
        } else {
            out.push(c[k]);
            k += 1;
        }
    }
    out
}

/// A scanner over code (see [`code_only`]).
struct Scan<'a> {
    c: &'a [char],
    k: usize,
}

impl Scan<'_> {
    fn skip_space(&mut self) {
        while self.k < self.c.len() && self.c[self.k].is_whitespace() {
            self.k += 1;
        }
    }

    fn ident(&mut self) -> Option<String> {
        let start = self.k;
        while self.k < self.c.len()
            && (self.c[self.k].is_ascii_alphanumeric() || self.c[self.k] == '_')
        {
            self.k += 1;
        }
        (self.k > start).then(|| self.c[start..self.k].iter().collect())
    }

    /// Whether `::` follows (after spaces); consumes it if so.
    fn colons(&mut self) -> bool {
        let at = self.k;
        self.skip_space();
        if self.c.get(self.k) == Some(&':') && self.c.get(self.k + 1) == Some(&':') {
            self.k += 2;
            self.skip_space();
            true
        } else {
            self.k = at;
            false
        }
    }

    /// The paths of a use tree or a path after its first segments `prefix` and `::`: each
    /// leaf as its full list of segments (a glob or a group's `self` ends at its parent).
    fn tree(&mut self, prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
        match self.c.get(self.k) {
            Some('{') => {
                self.k += 1;
                loop {
                    self.skip_space();
                    match self.c.get(self.k) {
                        Some('}') => {
                            self.k += 1;
                            return;
                        }
                        Some(',') => self.k += 1,
                        None => return,
                        _ => {
                            let at = self.k;
                            self.branch(prefix.clone(), out);
                            if self.k == at {
                                self.k += 1;
                            }
                        }
                    }
                }
            }
            Some('*') => {
                self.k += 1;
                out.push(prefix);
            }
            _ => self.branch(prefix, out),
        }
    }

    /// One branch of a tree: segments, then perhaps `::` and a group or a glob.
    fn branch(&mut self, mut path: Vec<String>, out: &mut Vec<Vec<String>>) {
        loop {
            if matches!(self.c.get(self.k), Some('{') | Some('*')) {
                self.tree(path, out);
                return;
            }
            let Some(segment) = self.ident() else {
                out.push(path);
                return;
            };
            if segment != "self" {
                path.push(segment);
            }
            if !self.colons() {
                out.push(path);
                return;
            }
        }
    }
}

/// Every module path a source file names: `(the module it is written in, the path it
/// names from the crate root)`. `crate::` starts at the root, `super::` and `self::` at the
/// module the code is in (the file's, or an inline `mod name { .. }` inside it), and a
/// bare first segment counts when it names a child module of that module.
fn named_paths(s: &Source, modules: &BTreeSet<Vec<String>>) -> Vec<(Vec<String>, Vec<String>)> {
    let code = code_only(&s.text);
    let c: Vec<char> = code.chars().collect();
    let mut scan = Scan { c: &c, k: 0 };
    // Inline modules open now: (name, the brace depth inside them).
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let mut last_word: (String, String) = Default::default();
    let mut out = Vec::new();
    while scan.k < c.len() {
        let x = c[scan.k];
        if x == '{' {
            depth += 1;
            if last_word.0 == "mod" && !last_word.1.is_empty() {
                inline.push((last_word.1.clone(), depth));
            }
            last_word = Default::default();
            scan.k += 1;
            continue;
        }
        if x == '}' {
            if inline.last().is_some_and(|(_, d)| *d == depth) {
                inline.pop();
            }
            depth = depth.saturating_sub(1);
            scan.k += 1;
            continue;
        }
        let after_colons = scan.k >= 2 && c[scan.k - 1] == ':' && c[scan.k - 2] == ':';
        let starts = (x.is_ascii_alphabetic() || x == '_')
            && (scan.k == 0 || !(c[scan.k - 1].is_ascii_alphanumeric() || c[scan.k - 1] == '_'));
        if !starts {
            if !x.is_whitespace() {
                last_word = Default::default();
            }
            scan.k += 1;
            continue;
        }
        let word = scan.ident().expect("an identifier");
        let mut here = s.module.clone();
        here.extend(inline.iter().map(|(n, _)| n.clone()));
        last_word = (last_word.1.clone(), word.clone());
        if after_colons || !scan.colons() {
            continue;
        }
        let base: Option<Vec<String>> = match word.as_str() {
            "crate" => Some(Vec::new()),
            "self" => Some(here.clone()),
            "super" => {
                let mut b = here.clone();
                b.pop();
                // super::super::...
                loop {
                    let at = scan.k;
                    if scan.ident().as_deref() == Some("super") && scan.colons() {
                        b.pop();
                    } else {
                        scan.k = at;
                        break;
                    }
                }
                Some(b)
            }
            child => {
                let mut b = here.clone();
                b.push(child.to_string());
                modules.contains(&b).then_some(b)
            }
        };
        let Some(base) = base else { continue };
        let mut paths = Vec::new();
        scan.tree(base, &mut paths);
        out.extend(paths.into_iter().map(|p| (here.clone(), p)));
        last_word = Default::default();
    }
    out
}

/// The longest prefix of `path` that `set` holds.
fn longest<'a>(path: &[String], set: &'a BTreeSet<Vec<String>>) -> Option<&'a Vec<String>> {
    (0..=path.len()).rev().find_map(|n| set.get(&path[..n]))
}

fn name(path: &[String]) -> String {
    if path.is_empty() {
        "the crate root".to_string()
    } else {
        path.join("::")
    }
}

/// The layers of the crate docs' "Module dependencies" list: the modules linked on each
/// numbered item, as module paths.
fn documented_layers() -> Vec<Vec<Vec<String>>> {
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
                        names.push(rest[2..end].split("::").map(str::to_string).collect());
                    }
                    _ => {}
                }
                rest = &rest[c.len_utf8()..];
            }
            names
        })
        .collect()
}

/// Whether `s` only declares modules (a folder's `mod.rs` with nothing but its docs and
/// `mod name;` lines), which needs no place in the list.
fn folder_index(s: &Source) -> bool {
    code_only(&s.text).lines().all(|line| {
        let line = line.trim();
        let decl = line.strip_prefix("pub ").unwrap_or(line);
        line.is_empty()
            || decl
                .strip_prefix("mod ")
                .and_then(|d| d.strip_suffix(';'))
                .is_some_and(|n| n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
    })
}

/// The listed modules, and what each uses of the others; with every problem found on the
/// way (a module in no listed one, a listed module that does not exist).
struct Graph {
    uses: BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
    problems: Vec<String>,
}

fn graph() -> Graph {
    let sources = sources();
    let modules: BTreeSet<Vec<String>> = sources.iter().map(|s| s.module.clone()).collect();
    let listed: BTreeSet<Vec<String>> = documented_layers().into_iter().flatten().collect();
    let mut problems = Vec::new();
    for m in &listed {
        if !modules.contains(m) {
            problems.push(format!("{} is listed in lib.rs but has no file", name(m)));
        }
    }
    let mut uses: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = listed
        .iter()
        .map(|m| (m.clone(), BTreeSet::new()))
        .collect();
    for s in &sources {
        // The library root uses everything.
        if s.module.is_empty() {
            continue;
        }
        let Some(unit) = longest(&s.module, &listed) else {
            if folder_index(s) {
                continue;
            }
            problems.push(format!(
                "{} ({}) is in no module of the list of lib.rs",
                name(&s.module),
                s.file.display()
            ));
            continue;
        };
        for (_, path) in named_paths(s, &modules) {
            let Some(used) = longest(&path, &modules) else {
                continue;
            };
            if used.is_empty() && !path.is_empty() {
                problems.push(format!(
                    "{} uses {}, a re-export of the crate root: name the module it lives in",
                    s.file.display(),
                    name(&path)
                ));
                continue;
            }
            match longest(used, &listed) {
                Some(u) if u != unit => {
                    uses.get_mut(unit).unwrap().insert(u.clone());
                }
                _ => {}
            }
        }
    }
    Graph { uses, problems }
}

#[test]
fn module_uses_have_no_cycle() {
    let graph = graph();
    let uses = &graph.uses;
    assert!(uses.keys().any(|m| m.last().is_some_and(|n| n == "space")));
    // Depth-first search; a module met again while still on the stack closes a cycle.
    fn visit(
        m: &Vec<String>,
        uses: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        stack: &mut Vec<Vec<String>>,
        done: &mut BTreeSet<Vec<String>>,
    ) {
        if done.contains(m) {
            return;
        }
        if let Some(at) = stack.iter().position(|s| s == m) {
            let names: Vec<String> = stack[at..].iter().map(|s| name(s)).collect();
            panic!("import cycle: {} -> {}", names.join(" -> "), name(m));
        }
        stack.push(m.clone());
        for d in &uses[m] {
            visit(d, uses, stack, done);
        }
        stack.pop();
        done.insert(m.clone());
    }
    let mut done = BTreeSet::new();
    for m in uses.keys() {
        visit(m, uses, &mut Vec::new(), &mut done);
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
    let mut wrong = graph.problems.clone();
    for (m, uses) in &graph.uses {
        let lm = layer_of[m];
        for u in uses {
            let lu = layer_of[u];
            if lu >= lm {
                wrong.push(format!(
                    "{} (layer {}) uses {} (layer {})",
                    name(m),
                    lm + 1,
                    name(u),
                    lu + 1
                ));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "the module order of lib.rs does not hold:\n{}",
        wrong.join("\n")
    );
}

/// The reader itself: uses in groups over several lines, `super::`, children, inline
/// modules, and nothing from comments or strings.
#[test]
fn the_reader_finds_every_kind_of_use() {
    let text = "//! docs: crate::a::x\n\
                use crate::{\n    a::{self, b::C},\n    c::*,\n};\n\
                use super::d;\n\
                fn f() { let s = \"crate::e::x\"; let c = '{'; child::g(); }\n\
                #[cfg(test)]\nmod tests {\n    use super::*;\n    use super::super::h;\n}\n";
    let s = Source {
        file: PathBuf::from("x/y.rs"),
        module: vec!["x".into(), "y".into()],
        text: text.to_string(),
    };
    let modules: BTreeSet<Vec<String>> = [vec!["x".to_string(), "y".into(), "child".into()]]
        .into_iter()
        .collect();
    let found: Vec<String> = named_paths(&s, &modules)
        .into_iter()
        .map(|(here, p)| format!("{} @ {}", p.join("::"), here.join("::")))
        .collect();
    assert_eq!(
        found,
        [
            "a @ x::y",
            "a::b::C @ x::y",
            "c @ x::y",
            "x::d @ x::y",
            "x::y::child::g @ x::y",
            "x::y @ x::y::tests",
            "x::h @ x::y::tests",
        ]
    );
}

/// Longest `lib.rs`, lines.
const FRONT_LINES: usize = 200;

/// `lib.rs` is the crate's front: its docs (the map of the pipeline and the layers), the
/// module declarations and the re-exports of the public API, nothing else (no item of its
/// own, so that every use inside the crate names the module that holds what it uses).
#[test]
fn lib_rs_is_a_front_of_declarations_and_re_exports() {
    let text = std::fs::read_to_string(src().join("lib.rs")).expect("read lib.rs");
    let lines = text.lines().count();
    assert!(
        lines <= FRONT_LINES,
        "lib.rs has {lines} lines, more than {FRONT_LINES}"
    );
    let mut wrong = Vec::new();
    // Inside a `pub use` that goes on over several lines.
    let mut open = false;
    for (k, line) in code_only(&text).lines().enumerate() {
        let line = line.trim();
        let declaration = open
            || line.is_empty()
            || line.starts_with("#![")
            || ["pub mod ", "mod ", "pub use "]
                .iter()
                .any(|p| line.starts_with(p));
        if !declaration {
            wrong.push(format!("lib.rs:{}: {line}", k + 1));
        }
        if line.starts_with("pub use ") || open {
            open = !line.ends_with(';');
        }
    }
    assert!(
        wrong.is_empty(),
        "lib.rs holds more than docs, declarations and re-exports:\n{}",
        wrong.join("\n")
    );
}

/// Longest source file, lines.
const MAX_LINES: usize = 800;

/// Every file of the library says what it holds (its first line is a `//!` doc) and is at
/// most [`MAX_LINES`] long.
#[test]
fn every_file_is_documented_and_at_most_800_lines() {
    let mut wrong = Vec::new();
    for s in sources() {
        let lines = s.text.lines().count();
        if lines > MAX_LINES {
            wrong.push(format!("{}: {lines} lines", s.file.display()));
        }
        if !s.text.starts_with("//!") {
            wrong.push(format!("{}: no //! docs first", s.file.display()));
        }
    }
    assert!(
        wrong.is_empty(),
        "files over {MAX_LINES} lines or without docs:\n{}",
        wrong.join("\n")
    );
}
