//! Seed spread (`dpbench run --seeds N`): the scenario's random runs rerun with other scenario
//! seeds, the runs no seed changes run once and shared (docs/scores.md, "Seed spread").
//!
//! A run depends on the scenario seed when its criterion draws (measurement noise and torque noise
//! with σ ≠ 0, perturbation, v3 resets), when the scenario has `[resets]` (every run's reset schedule is drawn
//! from its seed), or when its controller draws from its seed
//! ([`crate::control::ControllerSpec::draws_from_seed`]: sampled SAC actions, every external
//! submission). Otherwise — the grid criteria `model`, `u_responsiveness`, `delay` and the nominal run
//! of a deterministic controller — the seed reaches the run (the noise streams, the controller
//! instance) but changes nothing, so it runs once.

use super::{run_plan, run_seed, CriterionKind, RunSpec, Scenario, SweepResult};
use crate::score::RunRow;
use crate::seed::{derive, hash_str};

/// The seed list of `--seeds n`: the scenario seed, then `derive(seed, [hash_str("seeds"), i])`
/// for i = 1 … n − 1 (SplitMix64 chained, [`crate::seed::derive`]).
pub fn seed_list(scenario_seed: u64, n: usize) -> Vec<u64> {
    let mut seeds = Vec::with_capacity(n);
    if n > 0 {
        seeds.push(scenario_seed);
    }
    seeds.extend((1..n).map(|i| derive(scenario_seed, &[hash_str("seeds"), i as u64])));
    seeds
}

/// Whether a run's outcome can change with the scenario seed (see the module doc).
pub fn seed_dependent(s: &Scenario, r: &RunSpec) -> bool {
    let random = match r.criterion {
        // σ = 0 draws nothing (the episode skips the noise stream)
        CriterionKind::MeasurementNoise | CriterionKind::UNoise => r.value != 0.0,
        CriterionKind::Perturbation | CriterionKind::Resets => true,
        _ => false,
    };
    random || s.resets.is_some() || s.robots[r.robot].controllers[r.controller].spec.draws_from_seed()
}

/// `r` as the scenario with seed `scenario_seed` would have planned it (only its run seed changes).
pub fn reseed(s: &Scenario, r: &RunSpec, scenario_seed: u64) -> RunSpec {
    let robot = s.robots[r.robot].robot.name();
    RunSpec {
        seed: run_seed(scenario_seed, robot, r.criterion.key(), &r.parameter, r.value_index, r.repetition),
        ..r.clone()
    }
}

/// A seed-spread sweep: the plan under the scenario seed, and the rows of the plan under each seed.
#[derive(Debug, Clone)]
pub struct SeedSweep {
    /// The seeds, as given.
    pub seeds: Vec<u64>,
    /// The plan as planned (the scenario seed): rows, wall times and traces of an ordinary run.
    pub base: SweepResult,
    /// Per seed (in `seeds` order), the plan's rows under that seed, in plan order.
    pub rows: Vec<Vec<RunRow>>,
    /// Runs simulated in all: the plan once plus the seed-dependent runs of each other seed.
    pub runs: usize,
    /// Seed-dependent runs of the plan (rerun per seed).
    pub dependent: usize,
}

/// What [`run_seeds`] simulates: `plan`, then for each seed of `seeds` other than the scenario's
/// (ascending, once each) the seed-dependent runs of `plan` reseeded with it. Also the plan indices of
/// the seed-dependent runs and the other seeds.
pub fn seed_plan(s: &Scenario, plan: &[RunSpec], seeds: &[u64]) -> (Vec<RunSpec>, Vec<usize>, Vec<u64>) {
    let dependent: Vec<usize> = (0..plan.len()).filter(|&i| seed_dependent(s, &plan[i])).collect();
    let mut others: Vec<u64> = seeds.iter().copied().filter(|&k| k != s.seed).collect();
    others.sort_unstable();
    others.dedup();
    let mut all: Vec<RunSpec> = plan.to_vec();
    for &k in &others {
        all.extend(dependent.iter().map(|&i| reseed(s, &plan[i], k)));
    }
    (all, dependent, others)
}

/// Run `plan` under the scenario seed and its seed-dependent runs under every seed of `seeds` that
/// differs from it ([`seed_plan`]), all in one parallel sweep on `threads` threads (0: all cores). A seed's rows
/// depend only on the seed, not on its place in `seeds` or the thread count.
pub fn run_seeds(
    s: &Scenario,
    plan: &[RunSpec],
    seeds: &[u64],
    threads: usize,
) -> Result<SeedSweep, rayon::ThreadPoolBuildError> {
    let (all, dependent, others) = seed_plan(s, plan, seeds);
    let mut sweep = run_plan(s, &all, threads)?;
    let runs = all.len();
    let rows = rows_per_seed(s, plan.len(), &dependent, &others, seeds, &sweep.rows);
    sweep.rows.truncate(plan.len());
    sweep.wall_times_s.truncate(plan.len());
    // traces come in plan order; keep those of the plan (a rerun nominal of a seed-drawing controller adds one)
    let mut kept = 0;
    let n_traces = plan.iter().filter(|r| r.keeps_trace()).count();
    sweep.traces.retain(|_| {
        kept += 1;
        kept <= n_traces
    });
    Ok(SeedSweep { seeds: seeds.to_vec(), base: sweep, rows, runs, dependent: dependent.len() })
}

/// Per seed of `seeds` (in its order), the plan's rows, from `rows`: the rows of [`seed_plan`]'s runs in its
/// order (the `plan_len` rows of the plan, then for each of `others` the block of the `dependent` runs).
pub fn rows_per_seed(
    s: &Scenario,
    plan_len: usize,
    dependent: &[usize],
    others: &[u64],
    seeds: &[u64],
    rows: &[RunRow],
) -> Vec<Vec<RunRow>> {
    let (base, extra) = rows.split_at(plan_len);
    let per_seed = |k: u64| -> Vec<RunRow> {
        let mut rows = base.to_vec();
        if k != s.seed {
            let at = others.binary_search(&k).expect("every other seed was run");
            let block = &extra[at * dependent.len()..(at + 1) * dependent.len()];
            for (&i, row) in dependent.iter().zip(block) {
                rows[i] = row.clone();
            }
        }
        rows
    };
    seeds.iter().map(|&k| per_seed(k)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_list_starts_with_the_scenario_seed_and_is_distinct() {
        let s = seed_list(2023, 20);
        assert_eq!(s.len(), 20);
        assert_eq!(s[0], 2023);
        let mut d = s.clone();
        d.sort_unstable();
        d.dedup();
        assert_eq!(d.len(), 20);
        // a prefix of a longer list is the shorter list
        assert_eq!(seed_list(2023, 5), s[..5]);
        assert!(seed_list(1, 0).is_empty());
    }
}
