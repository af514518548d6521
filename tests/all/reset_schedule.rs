//! Reset schedules: the reference's NumPy draws against a committed NumPy fixture (bit for bit), and the
//! CSV schedule reader's errors.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use dpbench::sim::{DrawParams, Reset, ResetCsvError, ResetSchedule, ResetScheduleError, ResetSource};

/// Written by tests/fixtures/resets/make_numpy_draws.py (NumPy 2.4.6); NumPy is not needed here.
const FIXTURE: &str = "tests/fixtures/resets/numpy_draws.csv";

type Key = (String, u32, usize, u64);

/// The fixture's schedules, keyed by (variant, seed, count, t_final bits), rows in index order.
fn fixture() -> BTreeMap<Key, Vec<Reset>> {
    let mut reader = csv::Reader::from_path(FIXTURE).expect("fixture");
    let mut out: BTreeMap<Key, Vec<Reset>> = BTreeMap::new();
    for record in reader.records() {
        let r = record.expect("fixture row");
        let f = |i: usize| r[i].parse::<f64>().expect("number");
        let key = (r[0].to_owned(), r[1].parse().unwrap(), r[2].parse().unwrap(), f(3).to_bits());
        let rows = out.entry(key).or_default();
        assert_eq!(rows.len(), r[4].parse::<usize>().unwrap(), "fixture rows in order");
        rows.push(Reset { t_start: f(5), target: [f(6), f(7)] });
    }
    out
}

fn bits(r: &Reset) -> [u64; 3] {
    [r.t_start.to_bits(), r.target[0].to_bits(), r.target[1].to_bits()]
}

#[test]
fn numpy_draws_match_numpy_bit_for_bit() {
    let fx = fixture();
    assert_eq!(fx.len(), 2 * 4 * 2, "variants × seeds × (count, t_final)");
    for ((variant, seed, count, t_bits), expected) in &fx {
        let t_final = f64::from_bits(*t_bits);
        let source: ResetSource = format!("{variant}:{seed}").parse().unwrap();
        let params = DrawParams { count: *count, t_final, ..DrawParams::default() };
        let got = source.resolve(&params).unwrap();
        assert_eq!((got.len(), expected.len()), (*count, *count));
        for (i, (g, e)) in got.resets().iter().zip(expected).enumerate() {
            assert_eq!(bits(g), bits(e), "{variant}:{seed} ({count} over {t_final} s) reset {i}: {g:?} vs {e:?}");
        }
    }
}

#[test]
fn published_board_seeds_first_reset() {
    // The schedules behind the published ICRA 2025 results: seed 333 (acrobot) and 777 (pendubot)
    // with the earlier wrapper. First target row and first start time, from NumPy.
    let first = |s: &str| ResetSource::resolve(&s.parse().unwrap(), &DrawParams::default()).unwrap().resets()[0];
    let a = first("numpy-seed-icra2025:333");
    assert_eq!(bits(&a), bits(&Reset { t_start: 3.40354176932254, target: [0.2720059219287867, 1.438539849603111] }));
    let p = first("numpy-seed-icra2025:777");
    assert_eq!(
        bits(&p),
        bits(&Reset { t_start: 3.8060444882607243, target: [-2.182378117518647, -1.2418300459468632] })
    );
    // The current wrapper draws a different schedule from the same seed.
    assert_ne!(bits(&first("numpy-seed:333")), bits(&a));
}

#[test]
fn variants_share_targets_and_base_times_but_not_jitters() {
    // Both wrappers fill their targets table from the first draws after seeding, so rows 0..15 agree;
    // linspace(3.75, 56.25, 15) and arange(3.75, 60, 3.75) are the same exact multiples of 3.75; the
    // times differ only because the jitters follow 604 doubles in one and 60 in the other.
    let fx = fixture();
    for seed in [0u32, 333, 777, 4294967295] {
        let key = |v: &str| (v.to_owned(), seed, 15usize, 60f64.to_bits());
        let cur = &fx[&key("numpy-seed")];
        let old = &fx[&key("numpy-seed-icra2025")];
        for (i, (c, o)) in cur.iter().zip(old).enumerate() {
            assert_eq!(c.target.map(f64::to_bits), o.target.map(f64::to_bits), "seed {seed} reset {i}");
            assert_ne!(c.t_start, o.t_start, "seed {seed} reset {i}");
            let base = 3.75 * (i + 1) as f64;
            assert!((c.t_start - base).abs() <= 1.0 && (o.t_start - base).abs() <= 1.0);
        }
    }
}

// ---- CSV files ----

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn csv_err(text: &str) -> (String, ResetCsvError) {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "r.csv", text);
    let e = ResetSchedule::from_csv(&path).unwrap_err();
    (e.to_string().replace(&path.display().to_string(), "FILE"), e)
}

#[test]
fn csv_schedule_reads_and_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "r.csv", "q2, t ,q1,note\n0.5,3.0,-1.25,a\n-0.1,10,3.5,b\n");
    let s = ResetSchedule::from_csv(&path).unwrap();
    assert_eq!(
        s.resets(),
        &[Reset { t_start: 3.0, target: [-1.25, 0.5] }, Reset { t_start: 10.0, target: [3.5, -0.1] }]
    );
    // A drawn schedule written and read back keeps every bit, whichever source it came from.
    let drawn = ResetSource::NumpySeed(333).resolve(&DrawParams::default()).unwrap();
    let back = write(dir.path(), "drawn.csv", &drawn.to_csv());
    assert_eq!(ResetSchedule::from_csv(&back).unwrap(), drawn);
    let via_source: ResetSource = back.to_str().unwrap().parse().unwrap();
    assert_eq!(via_source.resolve(&DrawParams::default()).unwrap(), drawn);
    let seeded = ResetSchedule::seeded(9, &DrawParams::default()).unwrap();
    let back = write(dir.path(), "seeded.csv", &seeded.to_csv());
    assert_eq!(ResetSchedule::from_csv(&back).unwrap(), seeded);
}

#[test]
fn csv_schedule_errors_name_file_row_and_column() {
    let cases = [
        ("t,q1\n1,2\n", "FILE: no `q2` column (expected the header `t,q1,q2`)"),
        ("", "FILE: no `t` column (expected the header `t,q1,q2`)"),
        ("t,q1,q2\n", "FILE: no resets (expected one row `t,q1,q2` per reset after the header)"),
        ("t,q1,q2\n1,2,3\n2,x,3\n", "FILE: row 3, column `q1`: expected a finite number, found `x`"),
        ("t,q1,q2\n1,2,nan\n", "FILE: row 2, column `q2`: expected a finite number, found `nan`"),
        ("t,q1,q2\ninf,2,3\n", "FILE: row 2, column `t`: expected a finite number, found `inf`"),
        ("t,q1,q2\n1,2,\n", "FILE: row 2, column `q2`: expected a finite number, found ``"),
        ("t,q1,q2\n-0.5,2,3\n", "FILE: row 2: start time -0.5 is negative"),
        (
            "t,q1,q2\n5,0,0\n4,0,0\n",
            "FILE: row 3: start time 4 does not increase (previous 5); rows must be sorted by time",
        ),
        (
            "t,q1,q2\n5,0,0\n5,0,0\n",
            "FILE: row 3: start time 5 does not increase (previous 5); rows must be sorted by time",
        ),
    ];
    for (text, expected) in cases {
        assert_eq!(csv_err(text).0, expected, "{text:?}");
    }
    let (msg, e) = csv_err("t,q1,q2\n1,2,3\n4,5\n");
    assert!(matches!(e, ResetCsvError::Record { row: 3, .. }), "{e:?}");
    assert!(msg.starts_with("FILE: row 3: "), "{msg}");

    let missing = Path::new("/nonexistent/resets.csv");
    let e = ResetSource::Csv(missing.into()).resolve(&DrawParams::default()).unwrap_err();
    assert!(matches!(e, ResetScheduleError::Csv(ResetCsvError::Open(_))));
    assert!(e.to_string().starts_with("/nonexistent/resets.csv: cannot read: "), "{e}");
}
