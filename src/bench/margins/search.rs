//! The margin search on a lattice of levels (docs/scores.md, "Safety margins"): level `j` of
//! `0 … LATTICE` is the fraction `j / LATTICE` of the way from nominal to the end of the range.
//! Walk out from nominal on the coarse grid (every [`COARSE`]-th level, 1 % of the range) until
//! the first failure, then bisect between the last coarse success and that failure down to one
//! lattice step (0.1 %). Success need not be monotone in the level: the margin is the first
//! failure walking out, so a failure pocket narrower than a coarse step can be stepped over.

/// Lattice levels from nominal to the range end (0.1 % steps).
pub const LATTICE: u32 = 1000;
/// Lattice levels per coarse step (1 % of the range).
pub const COARSE: u32 = 10;

/// What a finished search found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Found {
    /// The last level that succeeds with every coarse level before it (0 when nominal fails).
    pub margin: u32,
    /// The failing level that bounds it, `None` when nothing failed out to the range end
    /// (then `margin == LATTICE`, an "at least").
    pub first_failure: Option<u32>,
    /// Levels evaluated (nominal not counted: it is shared).
    pub evaluated: u32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// The coarse levels `next … next + chunk − 1` (in coarse steps) are next.
    Walk {
        next: u32,
    },
    /// `lo` succeeds, `hi` fails; bisect while they are more than one level apart.
    Bisect {
        lo: u32,
        hi: u32,
    },
    Done(Found),
}

/// One search, driven by [`run_searches`].
#[derive(Debug, Clone)]
pub struct Search {
    state: State,
    evaluated: u32,
}

impl Search {
    /// A search whose nominal level succeeded (or, with `nominal_ok == false`, is done at 0).
    pub fn new(nominal_ok: bool) -> Search {
        let state = if nominal_ok {
            State::Walk { next: 1 }
        } else {
            State::Done(Found { margin: 0, first_failure: Some(0), evaluated: 0 })
        };
        Search { state, evaluated: 0 }
    }

    /// The levels to evaluate next (coarse levels `chunk` at a time while walking), empty when done.
    pub fn pending(&self, chunk: u32) -> Vec<u32> {
        match self.state {
            State::Walk { next } => {
                let last = (next + chunk - 1).min(LATTICE / COARSE);
                (next..=last).map(|k| k * COARSE).collect()
            }
            State::Bisect { lo, hi } => vec![(lo + hi) / 2],
            State::Done(_) => vec![],
        }
    }

    /// Take the results of the levels [`Search::pending`] gave, in its order.
    pub fn feed(&mut self, levels: &[u32], success: &[bool]) {
        self.evaluated += levels.len() as u32;
        self.state = match self.state {
            State::Walk { .. } => match levels.iter().zip(success).find(|(_, ok)| !**ok) {
                Some((&hi, _)) => Self::bisect(hi - COARSE, hi, self.evaluated),
                None if *levels.last().unwrap_or(&LATTICE) >= LATTICE => {
                    State::Done(Found { margin: LATTICE, first_failure: None, evaluated: self.evaluated })
                }
                None => State::Walk { next: levels.last().map_or(1, |l| l / COARSE + 1) },
            },
            State::Bisect { lo, hi } => {
                let mid = levels[0];
                if success[0] {
                    Self::bisect(mid, hi, self.evaluated)
                } else {
                    Self::bisect(lo, mid, self.evaluated)
                }
            }
            done @ State::Done(_) => done,
        };
    }

    fn bisect(lo: u32, hi: u32, evaluated: u32) -> State {
        if hi - lo <= 1 {
            State::Done(Found { margin: lo, first_failure: Some(hi), evaluated })
        } else {
            State::Bisect { lo, hi }
        }
    }

    /// The result, once done.
    pub fn found(&self) -> Option<Found> {
        match self.state {
            State::Done(f) => Some(f),
            _ => None,
        }
    }
}

/// Run searches to the end in rounds: each round asks every unfinished search for its pending
/// levels and evaluates them all with one call of `evaluate` (a list of (search, level), answered
/// in order with success), so that a round's runs go in parallel. Returns the results in order.
pub fn run_searches<E>(mut searches: Vec<Search>, chunk: u32, mut evaluate: E) -> Result<Vec<Found>, E::Error>
where
    E: Evaluate,
{
    loop {
        let asks: Vec<(usize, Vec<u32>)> =
            searches.iter().enumerate().map(|(i, s)| (i, s.pending(chunk))).filter(|(_, l)| !l.is_empty()).collect();
        if asks.is_empty() {
            break;
        }
        let flat: Vec<(usize, u32)> = asks.iter().flat_map(|(i, l)| l.iter().map(move |&j| (*i, j))).collect();
        let ok = evaluate.evaluate(&flat)?;
        let mut at = 0;
        for (i, levels) in &asks {
            searches[*i].feed(levels, &ok[at..at + levels.len()]);
            at += levels.len();
        }
    }
    Ok(searches.iter().map(|s| s.found().expect("the loop ends when every search is done")).collect())
}

/// Evaluates a round of (search, level) pairs to successes, in order.
pub trait Evaluate {
    /// What an evaluation can fail with (it stops the searches).
    type Error;
    /// Whether each `(search index, lattice level)` of `asks` succeeds, in the order asked.
    fn evaluate(&mut self, asks: &[(usize, u32)]) -> Result<Vec<bool>, Self::Error>;
}

impl<F: FnMut(&[(usize, u32)]) -> Vec<bool>> Evaluate for F {
    type Error = std::convert::Infallible;
    fn evaluate(&mut self, asks: &[(usize, u32)]) -> Result<Vec<bool>, Self::Error> {
        Ok(self(asks))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Search each success function of the level (fraction of the range) to the end.
    fn search(fs: &[&dyn Fn(f64) -> bool], chunk: u32) -> Vec<Found> {
        let searches = fs.iter().map(|f| Search::new(f(0.0))).collect();
        let calls = std::cell::Cell::new(0);
        let out = run_searches(searches, chunk, |asks: &[(usize, u32)]| {
            calls.set(calls.get() + 1);
            asks.iter().map(|&(i, j)| fs[i](j as f64 / LATTICE as f64)).collect()
        })
        .unwrap();
        assert!(calls.get() <= 100 / chunk as usize + 2 + 4, "{} rounds", calls.get());
        out
    }

    #[test]
    fn monotone_thresholds_to_one_lattice_step() {
        for t in [0.0004, 0.0123, 0.31, 0.5, 0.7775, 0.999] {
            for chunk in [1, 7, 25, 100] {
                let f = move |x: f64| x <= t;
                let found = search(&[&f], chunk)[0];
                // the margin is the last lattice level at or below t, the first failure the next
                let want = (t * LATTICE as f64 + 1e-9).floor() as u32;
                assert_eq!(found.margin, want, "t = {t}, chunk {chunk}");
                assert_eq!(found.first_failure, Some(want + 1));
                // ≤ one chunk past the failure and ≤ 4 bisection steps (10 → 5 → 3 → 2 → 1)
                let coarse = want / COARSE + 1;
                assert!(found.evaluated <= coarse.div_ceil(chunk) * chunk + 4, "{found:?}");
            }
        }
    }

    #[test]
    fn nothing_fails_is_at_least_the_range_end_and_nominal_failure_is_zero() {
        let always = |_: f64| true;
        let never = |_: f64| false;
        let found = search(&[&always, &never], 30);
        assert_eq!(found[0], Found { margin: LATTICE, first_failure: None, evaluated: 100 });
        assert_eq!(found[1], Found { margin: 0, first_failure: Some(0), evaluated: 0 });
        // failing only at the very end of the range
        let end = |x: f64| x < 0.9995;
        assert_eq!(search(&[&end], 30)[0].margin, 999);
        // failing from the first lattice level on
        let first = |x: f64| x == 0.0;
        assert_eq!(search(&[&first], 30)[0], Found { margin: 0, first_failure: Some(1), evaluated: 30 + 3 });
    }

    #[test]
    fn non_monotone_success_stops_at_the_first_failure_walking_out() {
        // fails on [0.2, 0.35), succeeds again beyond: the margin is below 0.2, not the range end
        let pocket = |x: f64| !(0.2..0.35).contains(&x);
        let found = search(&[&pocket], 10)[0];
        assert_eq!((found.margin, found.first_failure), (199, Some(200)));
        // two failure pockets, the outer one wider: the inner one decides
        let two = |x: f64| !((0.4132..0.43).contains(&x) || (0.6..0.9).contains(&x));
        assert_eq!(search(&[&two], 10)[0].margin, 413);
        // a pocket between coarse levels is not seen (documented: resolution 1 % walking out)
        let narrow = |x: f64| !(0.503..0.507).contains(&x);
        assert_eq!(search(&[&narrow], 10)[0].margin, LATTICE);
        // several searches in the same rounds keep their own answers
        let t = |x: f64| x <= 0.25;
        let all = search(&[&pocket, &t, &narrow], 10);
        assert_eq!(all.iter().map(|f| f.margin).collect::<Vec<_>>(), vec![199, 250, LATTICE]);
    }
}
