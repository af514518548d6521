//! What the two import-graph tests (`module_graph`, `file_graph`) share: the graph, the `.rs` files of a
//! tree, the cycles (strongly connected groups) and how they are printed.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Node name (a module or a file) → the nodes it imports.
pub(crate) type Graph = BTreeMap<String, BTreeSet<String>>;

/// Every `.rs` file under `dir`, recursively, sorted.
pub(crate) fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap_or_else(|e| panic!("{}: {e}", dir.display())).path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The nodes reachable from `from` by one or more edges.
fn reachable(g: &Graph, from: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut stack: Vec<&str> = g.get(from).into_iter().flatten().map(String::as_str).collect();
    while let Some(m) = stack.pop() {
        if seen.insert(m.to_string()) {
            stack.extend(g.get(m).into_iter().flatten().map(String::as_str));
        }
    }
    seen
}

/// The groups of two or more nodes that all reach each other, each sorted, in order of their first node.
pub(crate) fn cycles(g: &Graph) -> Vec<Vec<String>> {
    let reach: BTreeMap<&str, BTreeSet<String>> = g.keys().map(|m| (m.as_str(), reachable(g, m))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for m in g.keys() {
        if done.contains(m) || !reach[m.as_str()].contains(m) {
            continue;
        }
        let group: Vec<String> =
            g.keys().filter(|n| reach[m.as_str()].contains(*n) && reach[n.as_str()].contains(m)).cloned().collect();
        done.extend(group.iter().cloned());
        out.push(group);
    }
    out
}

/// `cycle: a <-> b | edges: a->b, b->a` (the group's edges, in order).
pub(crate) fn describe(g: &Graph, group: &[String]) -> String {
    let edges: Vec<String> = group
        .iter()
        .flat_map(|a| g[a].iter().filter(|b| group.contains(b)).map(move |b| format!("{a}->{b}")))
        .collect();
    format!("cycle: {} | edges: {}", group.join(" <-> "), edges.join(", "))
}

/// `NAME: N UNIT, E edges, C cyclic groups (M UNIT in cycles)`, e.g. `modgraph: 18 modules, …`.
pub(crate) fn summary(name: &str, unit: &str, g: &Graph, cycles: &[Vec<String>]) -> String {
    let edges: usize = g.values().map(BTreeSet::len).sum();
    let in_cycles: usize = cycles.iter().map(Vec::len).sum();
    format!("{name}: {} {unit}, {edges} edges, {} cyclic groups ({in_cycles} {unit} in cycles)", g.len(), cycles.len())
}

/// A graph from `a->b` edges and lone nodes (every name mentioned becomes a node).
pub(crate) fn graph(edges: &[(&str, &str)], lone: &[&str]) -> Graph {
    let mut g = Graph::new();
    for m in lone {
        g.entry(m.to_string()).or_default();
    }
    for (a, b) in edges {
        g.entry(b.to_string()).or_default();
        g.entry(a.to_string()).or_default().insert(b.to_string());
    }
    g
}

/// Prints the cycles of `g` and its summary line on stderr, and fails when there is a cycle.
pub(crate) fn assert_acyclic(name: &str, unit: &str, g: &Graph, what: &str) {
    let found = cycles(g);
    let lines: Vec<String> = found.iter().map(|c| describe(g, c)).collect();
    for l in &lines {
        eprintln!("{l}");
    }
    eprintln!("{}", summary(name, unit, g, &found));
    assert!(found.is_empty(), "import cycles between {what}:\n{}", lines.join("\n"));
}
