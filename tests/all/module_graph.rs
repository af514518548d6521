//! The import graph between the top-level modules of `src/` has no cycle (lower modules never reach up).
//!
//! The rules, from the source text alone:
//! - a top-level module is `src/X.rs` or any `.rs` file under `src/X/` (named `X`); `main.rs` and `lib.rs`
//!   are not modules;
//! - module `X` imports module `Y` if one of its files contains `crate::Y` (`use crate::Y…`, a path
//!   `crate::Y::…`, or an item of a grouped import `use crate::{Y, Z::w}`; a word character just before `crate`
//!   or an upper-case `Y` is no reference), `Y` a module other than `X` (stricter than
//!   `modgraph.py`, which does not see grouped imports);
//! - a file's unit tests do not count: the text from its first `#[cfg(test)] mod tests {` on is ignored;
//! - a cycle is a group of two or more modules each reachable from every other (a strongly connected
//!   component); the test prints each group as `cycle: a <-> b | edges: a->b, b->a` and fails.
//!
//! `file_graph` checks the same between the files.

use crate::common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use common::import_graph::{assert_acyclic, cycles, describe, graph, rust_files, summary, Graph};
use common::{root, tempdir};

/// The top-level modules of `src` with their files.
fn modules(src: &Path) -> BTreeMap<String, Vec<PathBuf>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut mods: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
    for p in files {
        let rel = p.strip_prefix(src).unwrap();
        let first = rel.components().next().unwrap().as_os_str().to_string_lossy().to_string();
        let top = first.strip_suffix(".rs").unwrap_or(&first).to_string();
        if top != "main" && top != "lib" {
            mods.entry(top).or_default().push(p);
        }
    }
    mods
}

/// `text` up to its first `#[cfg(test)] mod tests {` (any whitespace between the parts).
fn strip_unit_tests(text: &str) -> &str {
    const ATTR: &str = "#[cfg(test)]";
    let mut from = 0;
    while let Some(i) = text[from..].find(ATTR).map(|i| i + from) {
        let rest = text[i + ATTR.len()..].trim_start();
        if let Some(after) = rest.strip_prefix("mod tests") {
            if after.trim_start().starts_with('{') {
                return &text[..i];
            }
        }
        from = i + ATTR.len();
    }
    text
}

/// The `Y` of every `crate::Y` in `text` (`Y`: `[a-z_][a-z0-9_]*`, not preceded by a word character), and
/// of every item `Y…` of a grouped import `crate::{Y, Z::w, …}` (nested groups included).
fn crate_refs(text: &str) -> Vec<&str> {
    const PREFIX: &str = "crate::";
    let is_word = |c: char| c.is_alphanumeric() || c == '_';
    let mut out = Vec::new();
    for (i, _) in text.match_indices(PREFIX) {
        if text[..i].chars().next_back().is_some_and(is_word) {
            continue;
        }
        let rest = &text[i + PREFIX.len()..];
        if let Some(group) = rest.strip_prefix('{') {
            out.extend(group_items(group));
        } else if let Some(name) = leading_module_name(rest) {
            out.push(name);
        }
    }
    out
}

/// A lower-case identifier at the start of `s`.
fn leading_module_name(s: &str) -> Option<&str> {
    if !s.starts_with(|c: char| c.is_ascii_lowercase() || c == '_') {
        return None;
    }
    let len = s.find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')).unwrap_or(s.len());
    Some(&s[..len])
}

/// The first path segment of each top-level item of a group whose `{` was just consumed.
fn group_items(group: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut depth = 0usize;
    let mut item_start = 0;
    for (i, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => {
                out.extend(leading_module_name(group[item_start..i].trim_start()));
                break;
            }
            '}' => depth -= 1,
            ',' if depth == 0 => {
                out.extend(leading_module_name(group[item_start..i].trim_start()));
                item_start = i + 1;
            }
            _ => {}
        }
    }
    out.retain(|m| *m != "self");
    out
}

/// The import graph of the crate whose sources are in `src`.
fn graph_of(src: &Path) -> Graph {
    let mods = modules(src);
    let mut g: Graph = mods.keys().map(|m| (m.clone(), BTreeSet::new())).collect();
    for (m, files) in &mods {
        for p in files {
            let bytes = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            let text = String::from_utf8_lossy(&bytes);
            for t in crate_refs(strip_unit_tests(&text)) {
                if t != m && mods.contains_key(t) {
                    g.get_mut(m).unwrap().insert(t.to_string());
                }
            }
        }
    }
    g
}

#[test]
fn src_top_level_modules_import_each_other_without_a_cycle() {
    let g = graph_of(&root().join("src"));
    assert_acyclic("modgraph", "modules", &g, "top-level modules of src/");
}

#[test]
fn a_layered_graph_has_no_cycle() {
    let g =
        graph(&[("cli", "bench"), ("bench", "sim"), ("bench", "model"), ("sim", "model"), ("cli", "model")], &["seed"]);
    assert!(cycles(&g).is_empty());
    assert_eq!(
        summary("modgraph", "modules", &g, &[]),
        "modgraph: 5 modules, 5 edges, 0 cyclic groups (0 modules in cycles)"
    );
}

#[test]
fn cycles_are_the_groups_that_reach_each_other() {
    let g = graph(
        &[("a", "b"), ("b", "c"), ("c", "a"), ("c", "d"), ("d", "e"), ("e", "d"), ("e", "f"), ("g", "a")],
        &["h"],
    );
    let found = cycles(&g);
    assert_eq!(found, [vec!["a", "b", "c"], vec!["d", "e"]]);
    assert_eq!(describe(&g, &found[0]), "cycle: a <-> b <-> c | edges: a->b, b->c, c->a");
    assert_eq!(describe(&g, &found[1]), "cycle: d <-> e | edges: d->e, e->d");
    assert_eq!(
        summary("modgraph", "modules", &g, &found),
        "modgraph: 8 modules, 8 edges, 2 cyclic groups (5 modules in cycles)"
    );
    // one edge back closes a cycle through a whole chain
    let chain = graph(&[("a", "b"), ("b", "c"), ("c", "d")], &[]);
    assert!(cycles(&chain).is_empty());
    let closed = graph(&[("a", "b"), ("b", "c"), ("c", "d"), ("d", "a")], &[]);
    assert_eq!(cycles(&closed), [vec!["a", "b", "c", "d"]]);
}

#[test]
fn references_are_crate_paths_outside_unit_tests() {
    let text = "use crate::model::Robot;\nlet x = crate::sim::step();\nuse my_crate::bench;\nuse crate::Foo;\n\
                $crate::io::write\nuse crate::{score, report};\ncrate::seed";
    assert_eq!(crate_refs(text), ["model", "sim", "io", "score", "report", "seed"]);
    let nested = "use crate::{seed, State, sim::{Episode, Observer}, model::{self, wrap}};";
    assert_eq!(crate_refs(nested), ["seed", "sim", "model"]);
    assert_eq!(crate_refs("crate::bench2x::y crate::ab_cD"), ["bench2x", "ab_c"]);
    let with_tests = "use crate::a;\n#[cfg(test)]\nmod helpers { use crate::b; }\n#[cfg(test)]\n  mod tests\n{ use crate::c; }\nuse crate::d;";
    assert_eq!(crate_refs(strip_unit_tests(with_tests)), ["a", "b"]);
    assert_eq!(
        strip_unit_tests("#[cfg(test)] mod tests_more { crate::x }"),
        "#[cfg(test)] mod tests_more { crate::x }"
    );
}

#[test]
fn a_source_tree_gives_its_graph() {
    let dir = tempdir();
    let src = dir.path().join("src");
    std::fs::create_dir_all(src.join("b/deep")).unwrap();
    let write = |rel: &str, text: &str| std::fs::write(src.join(rel), text).unwrap();
    write("lib.rs", "pub mod a; pub mod b; pub mod c; use crate::a::X;\n");
    write("main.rs", "use crate::c::Z;\n");
    write("a.rs", "//! a\nuse crate::b::Y;\nuse crate::a::X;\nuse crate::nowhere::W;\n");
    write("b/mod.rs", "//! b\npub mod deep;\n");
    write("b/deep/x.rs", "use crate::c::Z;\n");
    write("c.rs", "//! c\n#[cfg(test)]\nmod tests {\n    use crate::a::X;\n}\n");
    let g = graph_of(&src);
    assert_eq!(g, graph(&[("a", "b"), ("b", "c")], &[]));
    assert!(cycles(&g).is_empty());
    write("c.rs", "//! c\nuse crate::a::X;\n");
    let g = graph_of(&src);
    let found = cycles(&g);
    assert_eq!(found, [vec!["a", "b", "c"]]);
    assert_eq!(describe(&g, &found[0]), "cycle: a <-> b <-> c | edges: a->b, b->c, c->a");
}
