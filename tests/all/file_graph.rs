//! The import graph between the files of `src/` has no cycle (no two files reach each other through
//! their imports), read from the source text alone:
//! - the crates are `src/lib.rs` and `src/main.rs`; a file belongs to the crate whose root reaches it
//!   through `mod NAME;` items (`NAME.rs` or `NAME/mod.rs` in the folder of a root or a `mod.rs`, in
//!   `STEM/` beside any other file `STEM.rs`), and its module path is that chain of names;
//! - comments, string and character literals are blanked first, and the test-only inline modules
//!   (`#[cfg(test)] mod NAME { … }`) are left out;
//! - a path that starts with `crate::`, `self::` or `super::` (`super::` repeated too; grouped imports
//!   `crate::{a, b::{c, self}}` expanded; an inline `mod m { … }` moves `self` and `super` into `m`) names
//!   the file of its longest module prefix in the same crate;
//! - file A imports file B when A names B and neither is a module of the other (a module's file declares
//!   and re-exports its children, which use its items: one unit);
//! - a cycle is a group of two or more files each reachable from every other; the test prints each as
//!   `cycle: a.rs <-> b/c.rs | edges: …` with the summary line `filegraph: …` and fails.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::import_graph::{assert_acyclic, cycles, describe, graph, Graph};
use common::{root, tempdir};

/// `text` with its comments, string literals (raw and byte strings too) and character literals replaced
/// by one space each, so neither a path nor a brace inside them counts.
fn blank(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let is_word = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let prev_word = i > 0 && is_word(c[i - 1]);
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
            out.push(' ');
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push(' ');
        } else if !prev_word && raw_string_start(&c, i).is_some() {
            let (hashes, open) = raw_string_start(&c, i).unwrap();
            i = open + 1;
            while i < c.len() && !(c[i] == '"' && (1..=hashes).all(|k| c.get(i + k) == Some(&'#'))) {
                i += 1;
            }
            i += 1 + hashes;
            out.push(' ');
        } else if c[i] == '\'' && c.get(i + 1) == Some(&'\\') {
            // an escape: the character after the backslash (maybe a quote) is part of it
            i += 3;
            while i < c.len() && c[i] != '\'' {
                i += 1;
            }
            i += 1;
            out.push(' ');
        } else if c[i] == '\'' && c.get(i + 2) == Some(&'\'') {
            i += 3;
            out.push(' ');
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// At `i`, a raw string's prefix `r`, `br` or `cr`, then `#…#"`: its number of `#` and the index of `"`.
fn raw_string_start(c: &[char], i: usize) -> Option<(usize, usize)> {
    let r = match c[i] {
        'r' => i,
        'b' | 'c' if c.get(i + 1) == Some(&'r') => i + 1,
        _ => return None,
    };
    let hashes = c[r + 1..].iter().take_while(|ch| **ch == '#').count();
    (c.get(r + 1 + hashes) == Some(&'"')).then_some((hashes, r + 1 + hashes))
}

/// The tokens that matter here: identifiers, `::` and single punctuation characters.
fn tokens(text: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(ch) = rest.chars().next() {
        let len = if ch.is_alphanumeric() || ch == '_' {
            rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len())
        } else if rest.starts_with("::") {
            2
        } else {
            ch.len_utf8()
        };
        if !ch.is_whitespace() {
            out.push(&rest[..len]);
        }
        rest = &rest[len..];
    }
    out
}

/// What one file says: the files it declares (`mod NAME;`, with the inline modules around the item) and
/// the module paths it names, each already resolved against the file's own module path `here`.
#[derive(Debug, Default, PartialEq)]
struct FileRefs {
    declares: Vec<Vec<String>>,
    names: Vec<Vec<String>>,
}

/// The declarations and named paths of a file with module path `here` and source `text`.
fn file_refs(text: &str, here: &[String]) -> FileRefs {
    let blanked = blank(text);
    let t = tokens(&blanked);
    let mut refs = FileRefs::default();
    // inline modules open around the current token: (name, brace depth inside it)
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let mut i = 0;
    while i < t.len() {
        let current = || here.iter().cloned().chain(inline.iter().map(|(n, _)| n.clone())).collect::<Vec<_>>();
        match t[i] {
            "{" => depth += 1,
            "}" => {
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
                depth = depth.saturating_sub(1);
            }
            "#" if t[i..].starts_with(&["#", "[", "cfg", "(", "test", ")", "]"]) => {
                // a test-only inline module is skipped whole
                let mut j = i + 7;
                if t.get(j) == Some(&"pub") {
                    j += 1;
                }
                if t.get(j) == Some(&"mod") && t.get(j + 2) == Some(&"{") {
                    let mut d = 0usize;
                    j += 2;
                    while j < t.len() {
                        match t[j] {
                            "{" => d += 1,
                            "}" => {
                                d -= 1;
                                if d == 0 {
                                    break;
                                }
                            }
                            _ => {}
                        }
                        j += 1;
                    }
                    i = j + 1;
                    continue;
                }
            }
            "mod" if t.get(i + 1).is_some_and(|n| is_ident(n)) => match t.get(i + 2) {
                Some(&";") => {
                    let mut decl: Vec<String> = inline.iter().map(|(n, _)| n.clone()).collect();
                    decl.push(t[i + 1].to_string());
                    refs.declares.push(decl);
                    i += 3;
                    continue;
                }
                Some(&"{") => {
                    depth += 1;
                    inline.push((t[i + 1].to_string(), depth));
                    i += 3;
                    continue;
                }
                _ => {}
            },
            head @ ("crate" | "self" | "super") if i == 0 || !matches!(t[i - 1], "::" | "$") => {
                let mut base = match head {
                    "crate" => Vec::new(),
                    "self" => current(),
                    _ => {
                        let mut b = current();
                        b.pop();
                        b
                    }
                };
                let mut j = i + 1;
                while t.get(j) == Some(&"::") && t.get(j + 1) == Some(&"super") {
                    base.pop();
                    j += 2;
                }
                i = path_tail(&t, j, base, &mut refs.names);
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    refs
}

/// A Rust identifier (not punctuation).
fn is_ident(s: &str) -> bool {
    s.starts_with(|c: char| c.is_alphabetic() || c == '_')
}

/// Reads `::a::b`, `::{a, b::{c, self}}` … from token `j` on, appending each full path (`prefix` plus its
/// segments; `self` in a group is the group's prefix) to `out`; returns the index after the path.
fn path_tail(t: &[&str], mut j: usize, mut prefix: Vec<String>, out: &mut Vec<Vec<String>>) -> usize {
    while t.get(j) == Some(&"::") {
        match t.get(j + 1) {
            Some(&"{") => {
                j += 2;
                loop {
                    match t.get(j) {
                        None => return j,
                        Some(&"}") => return j + 1,
                        Some(&",") => j += 1,
                        Some(&"self") => {
                            out.push(prefix.clone());
                            j += 1;
                        }
                        Some(s) if is_ident(s) => {
                            let mut item = prefix.clone();
                            item.push(s.to_string());
                            j = path_tail(t, j + 1, item, out);
                        }
                        Some(_) => j += 1,
                    }
                }
            }
            Some(s) if is_ident(s) => {
                prefix.push(s.to_string());
                j += 2;
            }
            _ => break,
        }
    }
    out.push(prefix);
    j
}

/// One crate's files: module path → file (relative to `src`, `/`-separated).
type Tree = BTreeMap<Vec<String>, String>;

/// The files the root `root_file` reaches through `mod NAME;` items, with their module paths.
fn crate_tree(src: &Path, root_file: &str) -> Tree {
    let mut tree = Tree::new();
    let mut todo = vec![(Vec::<String>::new(), PathBuf::from(root_file))];
    while let Some((module, rel)) = todo.pop() {
        let path = src.join(&rel);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let name = rel.file_name().unwrap().to_string_lossy().to_string();
        let dir = rel.parent().unwrap_or(Path::new("")).to_path_buf();
        let children_dir = if matches!(name.as_str(), "mod.rs" | "lib.rs" | "main.rs") {
            dir
        } else {
            dir.join(name.trim_end_matches(".rs"))
        };
        for decl in file_refs(&text, &module).declares {
            let (child, inline) = decl.split_last().unwrap();
            let folder = inline.iter().fold(children_dir.clone(), |d, m| d.join(m));
            let file = [folder.join(format!("{child}.rs")), folder.join(child).join("mod.rs")]
                .into_iter()
                .find(|f| src.join(f).is_file());
            if let Some(file) = file {
                let mut path = module.clone();
                path.extend(decl.iter().cloned());
                todo.push((path, file));
            }
        }
        tree.insert(module, rel.to_string_lossy().replace('\\', "/"));
    }
    tree
}

/// The file graph of the crates `lib.rs` and `main.rs` (those present) in `src`.
fn graph_of(src: &Path) -> Graph {
    let mut g = Graph::new();
    for root_file in ["lib.rs", "main.rs"].into_iter().filter(|f| src.join(f).is_file()) {
        let tree = crate_tree(src, root_file);
        for (module, file) in &tree {
            let text = std::fs::read_to_string(src.join(file)).unwrap();
            let edges = g.entry(file.clone()).or_default();
            for named in file_refs(&text, module).names {
                let target = (0..=named.len()).rev().find_map(|k| tree.get_key_value(&named[..k]));
                if let Some((target_module, target_file)) = target {
                    let related = target_module.starts_with(module) || module.starts_with(target_module);
                    if !related {
                        edges.insert(target_file.clone());
                    }
                }
            }
        }
    }
    g
}

#[test]
fn src_files_import_each_other_without_a_cycle() {
    let g = graph_of(&root().join("src"));
    assert!(g.len() > 100 && g.contains_key("bench/one_run.rs"), "the tree of src/ was read: {} files", g.len());
    assert_acyclic("filegraph", "files", &g, "files of src/");
}

#[test]
fn comments_strings_and_characters_are_blanked() {
    let text =
        "a // crate::x\nb /* c /* nested */ crate::y */ d \"crate::z \\\" {\" e r#\"crate::w\"# f '{' g 'a h b'\\''";
    assert_eq!(blank(text), "a  \nb   d   e   f   g 'a h b ");
    assert_eq!(blank("br##\"x\"# y\"## z r#type"), "  z r#type");
    assert_eq!(tokens("use crate::{a, b::c};"), ["use", "crate", "::", "{", "a", ",", "b", "::", "c", "}", ";"]);
}

#[test]
fn paths_resolve_from_the_file_and_its_inline_modules() {
    let here = ["bench".to_string(), "runner".to_string()];
    let p = |s: &str| s.split("::").filter(|x| !x.is_empty()).map(String::from).collect::<Vec<_>>();
    let text = "mod one;\npub mod two;\nuse crate::sim::{Episode, model::{self, wrap}};\nuse super::super::seed;\n\
                fn f(self) { self.x; $crate::no::path; }\nmod inner { use super::plan; mod deep; }\n\
                #[cfg(test)]\nmod tests { use crate::report; mod hidden; }\npub(crate) fn g() {}\n\
                // use crate::comment;\nlet s = \"crate::string\";";
    let refs = file_refs(text, &here);
    assert_eq!(refs.declares, [p("one"), p("two"), p("inner::deep")]);
    assert_eq!(
        refs.names,
        [
            p("sim::Episode"),
            p("sim::model"),
            p("sim::model::wrap"),
            p("seed"),
            p("bench::runner"),
            p("bench::runner"),
            p("bench::runner::plan"),
            p(""),
        ]
    );
}

#[test]
fn a_source_tree_gives_its_graph_and_its_cycles() {
    let dir = tempdir();
    let src = dir.path().join("src");
    std::fs::create_dir_all(src.join("b/deep")).unwrap();
    std::fs::create_dir_all(src.join("cli")).unwrap();
    let write = |rel: &str, text: &str| std::fs::write(src.join(rel), text).unwrap();
    write("lib.rs", "pub mod a;\npub mod b;\npub mod c;\nmod orphan_is_declared_nowhere_else;\n");
    write("main.rs", "mod cli;\n");
    write("cli/mod.rs", "mod run;\n");
    // the binary's `crate::` is its own crate: `crate::a` names nothing there
    write("cli/run.rs", "use crate::a::X;\nuse dpbench::b::Y;\nuse super::Z;\n");
    write("a.rs", "//! a\nuse crate::b::deep::Y;\nuse crate::a::X;\nuse crate::nowhere::W;\n");
    write("b/mod.rs", "//! b\npub mod deep;\npub use deep::Y;\nuse crate::b::deep::Y;\n");
    write("b/deep.rs", "use super::super::c::Z;\nuse super::Parent;\n");
    write(
        "c.rs",
        "//! c\n#[cfg(test)]\nmod tests {\n    use crate::a::X;\n}\n// crate::a\nconst S: &str = \"crate::a\";\n",
    );
    write("stray.rs", "use crate::a::X;\n");
    let g = graph_of(&src);
    let expect = graph(
        &[("a.rs", "b/deep.rs"), ("b/deep.rs", "c.rs")],
        &["lib.rs", "main.rs", "b/mod.rs", "cli/mod.rs", "cli/run.rs"],
    );
    assert_eq!(g, expect);
    assert!(cycles(&g).is_empty());
    // one import back, through an inline module and a grouped import, closes the circle
    write("c.rs", "//! c\nmod inner {\n    use super::super::{b, a::{self}};\n}\n");
    let g = graph_of(&src);
    let found = cycles(&g);
    assert_eq!(found, [vec!["a.rs", "b/deep.rs", "c.rs"]]);
    assert_eq!(
        describe(&g, &found[0]),
        "cycle: a.rs <-> b/deep.rs <-> c.rs | edges: a.rs->b/deep.rs, b/deep.rs->c.rs, c.rs->a.rs"
    );
    let failed = std::panic::catch_unwind(|| assert_acyclic("filegraph", "files", &g, "files"));
    assert!(failed.is_err(), "a cycle fails the check");
}
