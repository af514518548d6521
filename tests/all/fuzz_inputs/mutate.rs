//! The fuzzer's seeded mutator (`docs/robustness-of-inputs.md`): one seed gives one mutated copy of
//! a shipped file, so a failing case is reproduced by its seed alone. Byte-level operations apply to
//! every file (Parquet and safetensors included, whose JSON header and footer strings the text
//! operations also reach); line and key operations assume the TOML/CSV/JSON text of most inputs.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Numbers a mutation puts in place of a number: non-finite, huge, negative, zero and the integer
/// edges.
pub(super) const NUMBERS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "NaN",
    "1e308",
    "-1e308",
    "1e400",
    "1e12",
    "1e-320",
    "-1",
    "0",
    "-0.0",
    "2.5",
    "4294967296",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "99999999999999999999999",
];

/// The most bytes one operation adds by repetition, and the most a mutated file may have: the
/// harness holds every case's file in memory, several cases at once.
const MAX_GROWTH: usize = 8 << 20;
const MAX_SIZE: usize = 32 << 20;

/// Values a type swap writes: strings, booleans, arrays, tables, numbers.
const VALUES: &[&str] =
    &["\"text\"", "\"\"", "true", "[]", "[1, 2, 3]", "[[1]]", "{ a = 1 }", "{}", "1", "0.5", "-3", "\"1.0\"", "null"];

/// What a case does to the file besides (or instead of) editing its bytes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum FileFate {
    /// Edited bytes.
    Edited,
    /// The file is deleted.
    Missing,
    /// The file is replaced by an empty directory.
    Directory,
    /// The file is a symbolic link to `/dev/zero`.
    DevZero,
}

/// One mutated file: its bytes (for `Edited`), its fate and a description of the operations.
#[derive(Debug, Clone)]
pub(super) struct Mutation {
    pub bytes: Vec<u8>,
    pub fate: FileFate,
    pub ops: Vec<String>,
}

/// Mutate `base` with the operations the seed picks (one, sometimes two or three).
pub(super) fn mutate(base: &[u8], seed: u64) -> Mutation {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let fate = match rng.random_range(0..100) {
        0..=1 => FileFate::Missing,
        2..=3 => FileFate::Directory,
        4..=5 => FileFate::DevZero,
        _ => FileFate::Edited,
    };
    if fate != FileFate::Edited {
        return Mutation { bytes: Vec::new(), fate, ops: vec![format!("{fate:?}")] };
    }
    let mut bytes = base.to_vec();
    let n = match rng.random_range(0..10) {
        0..=6 => 1,
        7..=8 => 2,
        _ => 3,
    };
    let mut ops: Vec<String> = (0..n).map(|_| apply_one(&mut bytes, &mut rng)).collect();
    if bytes.len() > MAX_SIZE {
        bytes.truncate(MAX_SIZE);
        ops.push(format!("cut at {MAX_SIZE} bytes"));
    }
    Mutation { bytes, fate, ops }
}

fn apply_one(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    match rng.random_range(0..16) {
        0 => flip_bytes(b, rng),
        1 => truncate_anywhere(b, rng),
        2 => truncate_at_boundary(b, rng),
        3 => delete_line(b, rng),
        4 => duplicate_line(b, rng),
        5 => rename_key(b, rng),
        6 | 7 => swap_value(b, rng),
        8..=10 => replace_number(b, rng),
        11 => empty_array(b, rng),
        12 => huge_array(b, rng),
        13 => deep_nesting(b, rng),
        14 => invalid_utf8(b, rng),
        _ => edit_csv_field(b, rng),
    }
}

fn pick(rng: &mut ChaCha8Rng, n: usize) -> usize {
    if n == 0 {
        0
    } else {
        rng.random_range(0..n)
    }
}

fn flip_bytes(b: &mut [u8], rng: &mut ChaCha8Rng) -> String {
    let k = rng.random_range(1..=4);
    let mut at = Vec::new();
    for _ in 0..k {
        if b.is_empty() {
            break;
        }
        let i = pick(rng, b.len());
        b[i] ^= 1 << rng.random_range(0..8);
        at.push(i);
    }
    format!("flip bytes {at:?}")
}

fn truncate_anywhere(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let at = pick(rng, b.len() + 1);
    b.truncate(at);
    format!("truncate at {at}")
}

fn truncate_at_boundary(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let bounds: Vec<usize> = b.iter().enumerate().filter(|(_, c)| b"\n,=[]{}\":".contains(c)).map(|(i, _)| i).collect();
    if bounds.is_empty() {
        return truncate_anywhere(b, rng);
    }
    let at = bounds[pick(rng, bounds.len())] + rng.random_range(0..2);
    b.truncate(at);
    format!("truncate at boundary {at}")
}

fn lines(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, c) in b.iter().enumerate() {
        if *c == b'\n' {
            out.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < b.len() {
        out.push((start, b.len()));
    }
    out
}

fn delete_line(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let ls = lines(b);
    if ls.is_empty() {
        return truncate_anywhere(b, rng);
    }
    let i = pick(rng, ls.len());
    b.drain(ls[i].0..ls[i].1);
    format!("delete line {}", i + 1)
}

fn duplicate_line(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let ls = lines(b);
    if ls.is_empty() {
        return flip_bytes(b, rng);
    }
    let i = pick(rng, ls.len());
    let mut line = b[ls[i].0..ls[i].1].to_vec();
    if line.last() != Some(&b'\n') {
        line.insert(0, b'\n');
    }
    let at = ls[pick(rng, ls.len())].1;
    b.splice(at..at, line);
    format!("duplicate line {} after byte {at}", i + 1)
}

/// The `key` span and the value span of `key = value` / `"key": value` occurrences.
fn assignments(b: &[u8]) -> Vec<((usize, usize), (usize, usize))> {
    let mut out = Vec::new();
    for (s, e) in lines(b) {
        let line = &b[s..e];
        let Some(eq) = line.iter().position(|c| *c == b'=' || *c == b':') else { continue };
        let key_start = line.iter().position(|c| !c.is_ascii_whitespace() && *c != b'{' && *c != b',').unwrap_or(0);
        if key_start >= eq {
            continue;
        }
        let mut value_end = line.len();
        while value_end > eq + 1 && line[value_end - 1].is_ascii_whitespace() {
            value_end -= 1;
        }
        if let Some(hash) = line[eq..].iter().position(|c| *c == b'#') {
            value_end = value_end.min(eq + hash);
        }
        if eq + 1 < value_end {
            out.push(((s + key_start, s + eq), (s + eq + 1, s + value_end)));
        }
    }
    out
}

fn rename_key(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let a = assignments(b);
    if a.is_empty() {
        return flip_bytes(b, rng);
    }
    let ((ks, ke), _) = a[pick(rng, a.len())];
    let key = b[ks..ke].to_vec();
    let new: Vec<u8> = match rng.random_range(0..3) {
        0 => [key.trim_ascii(), b"_x "].concat(),
        1 => {
            let ((os, oe), _) = a[pick(rng, a.len())];
            [b[os..oe].trim_ascii(), b" "].concat()
        }
        _ => b"k\xc3\xa9y ".to_vec(),
    };
    let desc =
        format!("rename key `{}` to `{}`", String::from_utf8_lossy(&key).trim(), String::from_utf8_lossy(&new).trim());
    b.splice(ks..ke, new);
    desc
}

fn swap_value(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let a = assignments(b);
    if a.is_empty() {
        return replace_number(b, rng);
    }
    let (_, (vs, ve)) = a[pick(rng, a.len())];
    let v = VALUES[pick(rng, VALUES.len())];
    b.splice(vs..ve, format!(" {v}").into_bytes());
    format!("value at {vs} becomes {v}")
}

/// Spans of numbers (`-1.5e-3`, `42`) in the bytes.
fn numbers(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'_') {
            let start = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut j = i;
            while j < b.len() && (b[j].is_ascii_digit() || b".eE+-".contains(&b[j])) {
                j += 1;
            }
            if j == b.len() || !b[j].is_ascii_alphabetic() && b[j] != b'_' {
                out.push((start, j));
            }
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn replace_number(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let ns = numbers(b);
    if ns.is_empty() {
        return flip_bytes(b, rng);
    }
    let (s, e) = ns[pick(rng, ns.len())];
    let v = NUMBERS[pick(rng, NUMBERS.len())];
    let old = String::from_utf8_lossy(&b[s..e]).to_string();
    b.splice(s..e, v.bytes());
    format!("number {old} at {s} becomes {v}")
}

fn arrays(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (s, e) in lines(b) {
        let line = &b[s..e];
        if let (Some(o), Some(c)) = (line.iter().position(|c| *c == b'['), line.iter().rposition(|c| *c == b']')) {
            if o + 1 < c && (line[..o].contains(&b'=') || line[..o].contains(&b':')) {
                out.push((s + o + 1, s + c));
            }
        }
    }
    out
}

fn empty_array(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let a = arrays(b);
    if a.is_empty() {
        return delete_line(b, rng);
    }
    let (s, e) = a[pick(rng, a.len())];
    b.drain(s..e);
    format!("empty the array at {s}")
}

fn huge_array(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let a = arrays(b);
    let n = [1_000, 100_000, 1_000_000][pick(rng, 3)];
    if a.is_empty() {
        // a table of rows: repeat the last line
        let ls = lines(b);
        let Some(&(s, e)) = ls.last() else { return flip_bytes(b, rng) };
        let mut line = b[s..e].to_vec();
        if line.last() != Some(&b'\n') {
            line.insert(0, b'\n');
        }
        // at most 10⁵ copies and MAX_GROWTH bytes (the line may itself be huge from an earlier operation)
        let copies = n.min(100_000).min(MAX_GROWTH / line.len().max(1)).max(1);
        b.extend_from_slice(&line.repeat(copies));
        return format!("repeat the last line {copies} times");
    }
    let (s, e) = a[pick(rng, a.len())];
    let elem = if b[s..e].contains(&b'"') { "\"x\", " } else { "0.5, " };
    let body = elem.repeat(n);
    b.splice(s..e, body.trim_end_matches([',', ' ']).bytes());
    format!("array at {s} gets {n} elements")
}

fn deep_nesting(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let depth = [100, 1_000, 100_000][pick(rng, 3)];
    let inner = if rng.random_bool(0.5) {
        "[".repeat(depth) + &"]".repeat(depth)
    } else {
        "{ a = ".repeat(depth) + "1" + &" }".repeat(depth)
    };
    let a = assignments(b);
    if a.is_empty() {
        let at = pick(rng, b.len() + 1);
        b.splice(at..at, inner.into_bytes());
        return format!("{depth}-deep nesting at {at}");
    }
    let (_, (vs, ve)) = a[pick(rng, a.len())];
    b.splice(vs..ve, format!(" {inner}").into_bytes());
    format!("value at {vs} becomes {depth}-deep nesting")
}

fn invalid_utf8(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let at = pick(rng, b.len() + 1);
    let junk: &[u8] = [&b"\xff\xfe"[..], b"\xc3", b"\xed\xa0\x80", b"\0"][pick(rng, 4)];
    b.splice(at..at, junk.iter().copied());
    format!("insert {junk:?} at {at}")
}

fn edit_csv_field(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let ls: Vec<(usize, usize)> = lines(b).into_iter().filter(|(s, e)| b[*s..*e].contains(&b',')).collect();
    if ls.is_empty() {
        return swap_value(b, rng);
    }
    let (s, e) = ls[pick(rng, ls.len())];
    let commas: Vec<usize> = (s..e).filter(|&i| b[i] == b',').collect();
    let c = commas[pick(rng, commas.len())];
    match rng.random_range(0..4) {
        0 => {
            b.remove(c);
            format!("join two fields at {c}")
        }
        1 => {
            b.insert(c, b',');
            format!("empty field at {c}")
        }
        2 => {
            b.splice(c..c, b",extra".iter().copied());
            format!("extra field at {c}")
        }
        _ => {
            b.splice(c + 1..c + 1, b"abc".iter().copied());
            format!("text in the field at {c}")
        }
    }
}

#[cfg(test)]
#[test]
fn mutations_are_reproducible_by_seed() {
    let base = b"a = 1\nb = [1.5, 2]\n[t]\nc = \"x\"\n";
    for seed in 0..50 {
        let (m1, m2) = (mutate(base, seed), mutate(base, seed));
        assert_eq!((m1.bytes, m1.ops), (m2.bytes, m2.ops), "seed {seed}");
    }
    let distinct: std::collections::BTreeSet<Vec<u8>> = (0..50).map(|s| mutate(base, s).bytes).collect();
    assert!(distinct.len() > 30, "{} distinct of 50", distinct.len());
    // compounding operations stay bounded (a CSV made huge line by line, then repeated)
    let csv = b"t,u1,u2\n0.0,1.5,0\n0.002,1.25,0\n".repeat(100);
    let largest = (0..3000).map(|s| mutate(&csv, s).bytes.len()).max().unwrap();
    assert!(largest <= MAX_SIZE, "{largest} bytes");
}
