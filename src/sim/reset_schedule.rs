//! Reset schedules of simulation v3 (start times and target positions of the random resets) and every
//! way to obtain one: the reference's NumPy draws (current and ICRA 2025 variants), dpbench's own
//! seeded draw, and a CSV file (docs/simulator.md, "Resets (v3)").

mod csv_file;
mod numpy_random;

use std::f64::consts::{PI, TAU};
use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

pub use csv_file::{ResetCsvError, RESET_COLUMNS};
use numpy_random::LegacyRandomState;

/// One reset: from the first step with `t ≥ t_start` the reset controller drives the joints
/// towards `target` (q1, q2; the target velocities are zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reset {
    /// Start time (s).
    pub t_start: f64,
    /// Target positions `[q1, q2]` (rad), not wrapped: the reset PID's error is `target − q` as it is.
    pub target: [f64; 2],
}

/// The resets of one run, sorted by strictly increasing start time (all finite, ≥ 0). Drawn or read
/// once per run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ResetSchedule {
    resets: Vec<Reset>,
}

/// Parameters of a drawn schedule: `count` resets over a run of `t_final` seconds, base times
/// `linspace(t_final/(count+1), t_final − t_final/(count+1), count)`, each moved by up to ±`jitter`
/// seconds. The defaults are simulation v3's (15, 60 s, 1 s). The reference's draws take `count`
/// and `t_final` (its `n_disturbances` and `t_max`); their jitter is fixed at 1 s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawParams {
    /// Number of resets (1 ..= 100 000).
    pub count: usize,
    /// Run duration (s) the base times are spread over; finite and positive.
    pub t_final: f64,
    /// Half-width (s) of the uniform shift of each base time: exactly 1 for the NumPy draws, below half
    /// the gap for dpbench's own.
    pub jitter: f64,
}

impl Default for DrawParams {
    fn default() -> Self {
        Self { count: 15, t_final: 60.0, jitter: 1.0 }
    }
}

impl DrawParams {
    /// The gap between base times, `t_final/(count + 1)`, also the first base time.
    fn gap(&self) -> f64 {
        self.t_final / (self.count + 1) as f64
    }

    fn check_count_and_duration(&self) -> Result<(), ResetScheduleError> {
        if self.count == 0 {
            return Err(ResetScheduleError::ZeroCount);
        }
        if self.count > MAX_RESETS {
            return Err(ResetScheduleError::TooMany { count: self.count });
        }
        if !(self.t_final.is_finite() && self.t_final > 0.0) {
            return Err(ResetScheduleError::Duration { t_final: self.t_final });
        }
        Ok(())
    }
}

/// The most resets a drawn schedule may hold (the draw allocates per reset; v3 draws 15).
pub(super) const MAX_RESETS: usize = 100_000;

/// Where a run's reset schedule comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum ResetSource {
    /// `numpy-seed:S`: the reference's current `GlobalPolicyTestingControllerV2` after
    /// `np.random.seed(S)`.
    NumpySeed(u32),
    /// `numpy-seed-icra2025:S`: the wrapper as it was when the published ICRA 2025 board was computed
    /// (reference commit cd6cb26).
    NumpySeedIcra2025(u32),
    /// dpbench's own draw from the ChaCha8 stream `seed::stream(seed, "resets")`. Not written as a
    /// string: scenarios give the seed.
    Seeded(u64),
    /// A CSV file with the columns `t,q1,q2` (path as given, not resolved against anything).
    Csv(PathBuf),
}

/// Why a reset source string cannot be parsed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ResetSourceError {
    /// The source string is empty.
    #[error("empty reset source (expected `numpy-seed:S`, `numpy-seed-icra2025:S` or a CSV file `t,q1,q2`)")]
    Empty,
    #[error("reset source `{text}`: the seed `{seed}` is not an integer")]
    /// The text after `numpy-seed:` or `numpy-seed-icra2025:` is not a decimal integer (an optional sign,
    /// then digits only).
    SeedNotInteger {
        /// The whole source string.
        text: String,
        /// The text after the prefix.
        seed: String,
    },
    /// The seed is an integer outside `0 ..= 2³² − 1`, which NumPy's legacy seeding refuses.
    #[error(
        "reset source `{text}`: the seed {seed} is outside 0 ..= 4294967295 (NumPy's `np.random.seed` refuses it)"
    )]
    SeedOutOfRange {
        /// The whole source string.
        text: String,
        /// The text after the prefix.
        seed: String,
    },
}

/// Why a reset schedule cannot be obtained.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ResetScheduleError {
    /// The source's CSV file cannot be used.
    #[error(transparent)]
    Csv(#[from] ResetCsvError),
    /// A draw was asked for 0 resets.
    #[error("reset draw: the number of resets must be at least 1")]
    ZeroCount,
    /// A draw was asked for more than 100 000 resets.
    #[error("reset draw: {count} resets is more than the {MAX_RESETS} a schedule may hold")]
    TooMany {
        /// The number asked for.
        count: usize,
    },
    /// A draw's run duration is not finite or not positive.
    #[error("reset draw: t_final {t_final} s must be finite and positive")]
    Duration {
        /// The duration asked for (s).
        t_final: f64,
    },
    /// dpbench's seeded draw was given a jitter that is negative, not finite, or not below half the gap
    /// between base times, so that two resets could change order.
    #[error(
        "reset draw: jitter {jitter} s must be finite, ≥ 0 and below half the gap between resets ({half_gap} s) \
         so that the resets stay in order"
    )]
    Jitter {
        /// The jitter asked for (s).
        jitter: f64,
        /// Half the gap `t_final/(count + 1)` (s), the exclusive upper bound.
        half_gap: f64,
    },
    /// A NumPy source was asked for a jitter other than the reference's fixed 1 s.
    #[error("reset source `{source_text}`: the reference's draw moves each reset by up to ±1 s; jitter {jitter} s is not available")]
    NumpyJitter {
        /// The source as written (`numpy-seed:S` or `numpy-seed-icra2025:S`).
        source_text: String,
        /// The jitter asked for (s).
        jitter: f64,
    },
    /// The ICRA 2025 draw's `arange(g, t_final, g)` does not give `count` base times (e.g. 10 resets over
    /// 60 s give 11), where the reference's draw fails too.
    #[error(
        "reset source `{source_text}`: the reference's `arange` gives {got} start times for {count} resets over {t_final} s \
         (its draw fails there too)"
    )]
    ArangeLength {
        /// The source as written (`numpy-seed-icra2025:S`).
        source_text: String,
        /// Number of base times `arange` gives.
        got: usize,
        /// Number of resets asked for.
        count: usize,
        /// Run duration (s).
        t_final: f64,
    },
    /// A reset given to [`ResetSchedule::new`] has a non-finite start time or target.
    #[error("reset {index}: start time {t} or target ({q1}, {q2}) is not finite")]
    NotFinite {
        /// Position of the reset in the list, from 0.
        index: usize,
        /// Its start time (s).
        t: f64,
        /// Its target q1 (rad).
        q1: f64,
        /// Its target q2 (rad).
        q2: f64,
    },
    /// A reset given to [`ResetSchedule::new`] starts before `t = 0`.
    #[error("reset {index}: start time {t} is negative")]
    NegativeTime {
        /// Position of the reset in the list, from 0.
        index: usize,
        /// Its start time (s).
        t: f64,
    },
    /// A reset given to [`ResetSchedule::new`] does not start strictly after the one before it.
    #[error("reset {index}: start time {t} does not increase (previous {prev})")]
    Unsorted {
        /// Position of the reset in the list, from 0.
        index: usize,
        /// Its start time (s).
        t: f64,
        /// The previous reset's start time (s).
        prev: f64,
    },
}

impl ResetSchedule {
    /// A schedule from resets already sorted by strictly increasing, finite, non-negative start time
    /// with finite targets (checked; an empty list is a run without resets).
    pub fn new(resets: Vec<Reset>) -> Result<Self, ResetScheduleError> {
        for (index, r) in resets.iter().enumerate() {
            let [q1, q2] = r.target;
            let t = r.t_start;
            if !(t.is_finite() && q1.is_finite() && q2.is_finite()) {
                return Err(ResetScheduleError::NotFinite { index, t, q1, q2 });
            }
            if t < 0.0 {
                return Err(ResetScheduleError::NegativeTime { index, t });
            }
            if index > 0 && t <= resets[index - 1].t_start {
                return Err(ResetScheduleError::Unsorted { index, t, prev: resets[index - 1].t_start });
            }
        }
        Ok(Self { resets })
    }

    /// The resets in order of start time.
    pub fn resets(&self) -> &[Reset] {
        &self.resets
    }

    /// Number of resets.
    pub fn len(&self) -> usize {
        self.resets.len()
    }

    /// True for a schedule without resets.
    pub fn is_empty(&self) -> bool {
        self.resets.is_empty()
    }

    /// What the reference's current wrapper draws after `np.random.seed(seed)`, for `count` resets
    /// over `t_final` seconds: targets `uniform(0, 2π, (10·count + 1, 4)) − π` (row i for reset i),
    /// then times `linspace(g, t_final − g, count) + 2·(rand(count) − 0.5)`, g = t_final/(count + 1).
    pub fn numpy_current(seed: u32, count: usize, t_final: f64) -> Result<Self, ResetScheduleError> {
        let p = DrawParams { count, t_final, jitter: 1.0 };
        p.check_count_and_duration()?;
        let gap = p.gap();
        let base = numpy_random::linspace(gap, t_final - gap, count);
        Self::numpy_draw(seed, 10 * count + 1, &base)
    }

    /// What the wrapper behind the published ICRA 2025 board (reference commit cd6cb26) draws after
    /// `np.random.seed(seed)`: targets `uniform(0, 2π, (count, 4)) − π`, then times
    /// `arange(g, t_final, g) + 2·(rand(count) − 0.5)`, g = t_final/(count + 1). For counts where that
    /// `arange` does not have `count` elements (e.g. 10 over 60 s) the reference fails, and so does this.
    pub fn numpy_icra2025(seed: u32, count: usize, t_final: f64) -> Result<Self, ResetScheduleError> {
        let p = DrawParams { count, t_final, jitter: 1.0 };
        p.check_count_and_duration()?;
        let gap = p.gap();
        let base = numpy_random::arange(gap, t_final, gap);
        if base.len() != count {
            return Err(ResetScheduleError::ArangeLength {
                source_text: ResetSource::NumpySeedIcra2025(seed).to_string(),
                got: base.len(),
                count,
                t_final,
            });
        }
        Self::numpy_draw(seed, count, &base)
    }

    /// The draw both NumPy variants share: a `rows × 4` targets table (row-major, uniform in
    /// [0, 2π), minus π; columns 3–4 are velocities, drawn and discarded), then one `rand()` per base
    /// time, `t_i = base_i + 2·(u_i − 0.5)`.
    fn numpy_draw(seed: u32, rows: usize, base: &[f64]) -> Result<Self, ResetScheduleError> {
        let mut mt = LegacyRandomState::seed(seed);
        let mut table = Vec::with_capacity(rows);
        for _ in 0..rows {
            let row: [f64; 4] = std::array::from_fn(|_| mt.uniform(0.0, 2.0 * PI) - PI);
            table.push([row[0], row[1]]);
        }
        let resets = base
            .iter()
            .zip(&table)
            .map(|(&b, &target)| Reset { t_start: b + 2.0 * (mt.random_sample() - 0.5), target })
            .collect();
        Self::new(resets)
    }

    /// dpbench's own draw, independent of NumPy and of the controller: from
    /// `ChaCha8Rng::seed_from_u64(seed::stream(seed, "resets"))`, with u = (next_u64 >> 11)·2⁻⁵³ in
    /// [0, 1): first the targets, q1 then q2 of each reset in turn, `q = −π + 2π·u` in [−π, π); then
    /// the times, `t_i = linspace(g, t_final − g, count)_i + jitter·(2u − 1)`, g = t_final/(count + 1)
    /// (NumPy's linspace arithmetic). Needs `count ≥ 1`, `t_final > 0` and `0 ≤ jitter < g/2`.
    pub fn seeded(seed: u64, params: &DrawParams) -> Result<Self, ResetScheduleError> {
        params.check_count_and_duration()?;
        let gap = params.gap();
        let half_gap = 0.5 * gap;
        if !(params.jitter.is_finite() && params.jitter >= 0.0 && params.jitter < half_gap) {
            return Err(ResetScheduleError::Jitter { jitter: params.jitter, half_gap });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::stream(seed, "resets"));
        let mut unit = move || (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        let targets: Vec<[f64; 2]> = (0..params.count).map(|_| [-PI + TAU * unit(), -PI + TAU * unit()]).collect();
        let base = numpy_random::linspace(gap, params.t_final - gap, params.count);
        let resets = base
            .iter()
            .zip(targets)
            .map(|(&b, target)| Reset { t_start: b + params.jitter * (2.0 * unit() - 1.0), target })
            .collect();
        Self::new(resets)
    }
}

impl ResetSource {
    /// The schedule this source gives for a run with `params` (the NumPy variants use its count and
    /// t_final and need the reference's jitter of 1 s; a CSV file ignores `params`).
    pub fn resolve(&self, params: &DrawParams) -> Result<ResetSchedule, ResetScheduleError> {
        let numpy_jitter = || {
            if params.jitter == 1.0 {
                Ok(())
            } else {
                Err(ResetScheduleError::NumpyJitter { source_text: self.to_string(), jitter: params.jitter })
            }
        };
        match self {
            ResetSource::NumpySeed(s) => {
                numpy_jitter()?;
                ResetSchedule::numpy_current(*s, params.count, params.t_final)
            }
            ResetSource::NumpySeedIcra2025(s) => {
                numpy_jitter()?;
                ResetSchedule::numpy_icra2025(*s, params.count, params.t_final)
            }
            ResetSource::Seeded(s) => ResetSchedule::seeded(*s, params),
            ResetSource::Csv(path) => Ok(ResetSchedule::from_csv(path)?),
        }
    }
}

const NUMPY_PREFIX: &str = "numpy-seed:";
const ICRA2025_PREFIX: &str = "numpy-seed-icra2025:";

impl FromStr for ResetSource {
    type Err = ResetSourceError;

    /// `numpy-seed:S`, `numpy-seed-icra2025:S` (S an integer in 0 ..= 2³² − 1, as NumPy's legacy
    /// seeding accepts), anything else a CSV path (write `./numpy-seed:1` for a file of that name).
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        if text.is_empty() {
            return Err(ResetSourceError::Empty);
        }
        let seed_of = |seed: &str| -> Result<u32, ResetSourceError> {
            let digits = seed.strip_prefix(['+', '-']).unwrap_or(seed);
            if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
                return Err(ResetSourceError::SeedNotInteger { text: text.to_owned(), seed: seed.to_owned() });
            }
            match (seed.starts_with('-'), digits.parse::<u32>()) {
                (false, Ok(s)) => Ok(s),
                // "-0" is 0 to Python.
                (true, Ok(0)) => Ok(0),
                _ => Err(ResetSourceError::SeedOutOfRange { text: text.to_owned(), seed: seed.to_owned() }),
            }
        };
        if let Some(seed) = text.strip_prefix(ICRA2025_PREFIX) {
            Ok(ResetSource::NumpySeedIcra2025(seed_of(seed)?))
        } else if let Some(seed) = text.strip_prefix(NUMPY_PREFIX) {
            Ok(ResetSource::NumpySeed(seed_of(seed)?))
        } else {
            Ok(ResetSource::Csv(PathBuf::from(text)))
        }
    }
}

impl fmt::Display for ResetSource {
    /// The string form [`ResetSource::from_str`] reads back (the seeded draw, which has none, as
    /// `dpbench draw, seed S`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ResetSource::NumpySeed(s) => write!(f, "{NUMPY_PREFIX}{s}"),
            ResetSource::NumpySeedIcra2025(s) => write!(f, "{ICRA2025_PREFIX}{s}"),
            ResetSource::Seeded(s) => write!(f, "dpbench draw, seed {s}"),
            ResetSource::Csv(path) => write!(f, "{}", path.display()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_source_forms() {
        assert_eq!("numpy-seed:333".parse(), Ok(ResetSource::NumpySeed(333)));
        assert_eq!("numpy-seed-icra2025:777".parse(), Ok(ResetSource::NumpySeedIcra2025(777)));
        assert_eq!("numpy-seed:4294967295".parse(), Ok(ResetSource::NumpySeed(u32::MAX)));
        assert_eq!("numpy-seed:+5".parse(), Ok(ResetSource::NumpySeed(5)));
        assert_eq!("numpy-seed:-0".parse(), Ok(ResetSource::NumpySeed(0)));
        assert_eq!("resets.csv".parse(), Ok(ResetSource::Csv("resets.csv".into())));
        assert_eq!("./numpy-seed:1".parse(), Ok(ResetSource::Csv("./numpy-seed:1".into())));
        assert_eq!("numpy-seed".parse(), Ok(ResetSource::Csv("numpy-seed".into())));
        assert_eq!("".parse::<ResetSource>(), Err(ResetSourceError::Empty));
        for (text, seed) in [("numpy-seed:", ""), ("numpy-seed:3.0", "3.0"), ("numpy-seed-icra2025: 7", " 7")] {
            assert_eq!(
                text.parse::<ResetSource>(),
                Err(ResetSourceError::SeedNotInteger { text: text.into(), seed: seed.into() })
            );
        }
        for (text, seed) in [("numpy-seed:4294967296", "4294967296"), ("numpy-seed-icra2025:-1", "-1")] {
            assert_eq!(
                text.parse::<ResetSource>(),
                Err(ResetSourceError::SeedOutOfRange { text: text.into(), seed: seed.into() })
            );
        }
        let e = "numpy-seed:99999999999999999999999".parse::<ResetSource>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "reset source `numpy-seed:99999999999999999999999`: the seed 99999999999999999999999 is outside \
             0 ..= 4294967295 (NumPy's `np.random.seed` refuses it)"
        );
    }

    #[test]
    fn display_round_trips() {
        for s in [ResetSource::NumpySeed(1), ResetSource::NumpySeedIcra2025(2), ResetSource::Csv("a/b.csv".into())] {
            assert_eq!(s.to_string().parse::<ResetSource>(), Ok(s));
        }
    }

    #[test]
    fn seeded_draw_is_reproducible_in_range_and_sorted() {
        let p = DrawParams::default();
        for seed in 0..200 {
            let a = ResetSchedule::seeded(seed, &p).unwrap();
            assert_eq!(a, ResetSchedule::seeded(seed, &p).unwrap());
            assert_eq!(a.len(), 15);
            for (i, r) in a.resets().iter().enumerate() {
                let base = 3.75 * (i + 1) as f64;
                assert!(r.t_start >= base - 1.0 && r.t_start < base + 1.0, "seed {seed} reset {i}: {}", r.t_start);
                assert!(r.target.iter().all(|q| (-PI..PI).contains(q)));
            }
        }
        assert_ne!(ResetSchedule::seeded(1, &p).unwrap(), ResetSchedule::seeded(2, &p).unwrap());
        // Zero jitter: exactly the base times.
        let still = ResetSchedule::seeded(3, &DrawParams { jitter: 0.0, ..p }).unwrap();
        let times: Vec<f64> = still.resets().iter().map(|r| r.t_start).collect();
        assert_eq!(times, numpy_random::linspace(3.75, 56.25, 15));
        // Same targets whatever the jitter (targets are drawn first).
        let a = ResetSchedule::seeded(3, &p).unwrap();
        assert!(a.resets().iter().zip(still.resets()).all(|(x, y)| x.target == y.target));
    }

    #[test]
    fn seeded_draw_is_pinned() {
        // A regression pin: changing the stream, the order or the arithmetic changes these bits.
        let a = ResetSchedule::seeded(0, &DrawParams::default()).unwrap();
        let r = a.resets()[0];
        assert_eq!([r.t_start.to_bits(), r.target[0].to_bits(), r.target[1].to_bits()], PIN_SEED0_RESET0);
    }
    const PIN_SEED0_RESET0: [u64; 3] = [4613955388313873194, 13837342297158377476, 13830977863723295018];

    #[test]
    fn draw_parameters_are_checked() {
        let p = DrawParams::default();
        let err = |q: DrawParams| ResetSchedule::seeded(0, &q).unwrap_err();
        assert_eq!(err(DrawParams { count: 0, ..p }), ResetScheduleError::ZeroCount);
        assert_eq!(err(DrawParams { t_final: 0.0, ..p }), ResetScheduleError::Duration { t_final: 0.0 });
        assert_eq!(
            err(DrawParams { jitter: 1.875, ..p }),
            ResetScheduleError::Jitter { jitter: 1.875, half_gap: 1.875 }
        );
        assert!(matches!(err(DrawParams { jitter: -0.1, ..p }), ResetScheduleError::Jitter { .. }));
        assert!(matches!(err(DrawParams { jitter: f64::NAN, ..p }), ResetScheduleError::Jitter { .. }));
        let one = ResetSchedule::seeded(0, &DrawParams { count: 1, ..p }).unwrap();
        assert!((one.resets()[0].t_start - 30.0).abs() < 1.0);

        let e = ResetSource::NumpySeed(1).resolve(&DrawParams { jitter: 0.5, ..p }).unwrap_err();
        assert_eq!(e, ResetScheduleError::NumpyJitter { source_text: "numpy-seed:1".into(), jitter: 0.5 });
        let e = ResetSource::NumpySeedIcra2025(1).resolve(&DrawParams { count: 10, ..p }).unwrap_err();
        assert_eq!(
            e.to_string(),
            "reset source `numpy-seed-icra2025:1`: the reference's `arange` gives 11 start times for 10 resets \
             over 60 s (its draw fails there too)"
        );
        assert_eq!(ResetSource::NumpySeed(1).resolve(&DrawParams { count: 10, ..p }).unwrap().len(), 10);
    }

    #[test]
    fn new_checks_the_invariant() {
        let r = |t, q1| Reset { t_start: t, target: [q1, 0.0] };
        assert_eq!(ResetSchedule::new(vec![]).unwrap().len(), 0);
        assert!(ResetSchedule::new(vec![r(0.0, 4.0), r(1.0, -7.0)]).is_ok());
        assert_eq!(
            ResetSchedule::new(vec![r(1.0, 0.0), r(1.0, 0.0)]),
            Err(ResetScheduleError::Unsorted { index: 1, t: 1.0, prev: 1.0 })
        );
        assert_eq!(ResetSchedule::new(vec![r(-1.0, 0.0)]), Err(ResetScheduleError::NegativeTime { index: 0, t: -1.0 }));
        assert!(matches!(
            ResetSchedule::new(vec![r(1.0, f64::NAN)]),
            Err(ResetScheduleError::NotFinite { index: 0, .. })
        ));
        assert!(matches!(
            ResetSchedule::new(vec![r(f64::INFINITY, 0.0)]),
            Err(ResetScheduleError::NotFinite { index: 0, .. })
        ));
    }
}
