//! The notes under the leaderboard's tables, written once for both renderers: each note's sentence
//! in Markdown's terms (names and commands in `` `code` `` spans). `leaderboard.md` shows it with its free
//! text escaped for a Markdown line; the HTML page escapes all of it and turns the code spans into
//! `<code>`.

use super::model::Note;

/// The sentence of note `n`; `text` escapes the free text inside it (a failure reason) for the renderer.
pub(crate) fn note_source(n: &Note, text: impl Fn(&str) -> String) -> String {
    match n {
        Note::CriteriaNotRun(keys) => format!(
            "\"—\": criterion not run in this scenario ({}); the overall score is the weighted mean of the criteria that ran.",
            keys.join(", ")
        ),
        Note::Failed { controller, reason } => {
            format!("`{controller}` failed ({}); its RealAI score is 0.", text(reason))
        }
        Note::NoSwingUp { controller } => format!(
            "`{controller}` did not swing up (end effector not above 0.9 (l1 + l2) through the end of the run); its RealAI score is 0."
        ),
        Note::StartsUp { controller, swingup_time_s } => format!(
            "`{controller}` is up from the start (swing-up time {swingup_time_s:.3} s): the run starts in the upright region, so its swing-up metrics and RealAI score measure holding the pendulum up, not swinging it up."
        ),
        Note::CombinedRule => {
            "Combined = ½ (RealAI + overall robustness), the rule inferred from the seed paper's numbers.".into()
        }
        Note::ScheduleMeans { resamples } => format!(
            "Means over the reset schedules (one run each), with 95 % percentile-bootstrap intervals over the schedules ({resamples} resamples) in brackets; RealAI = uptime / 60 s. Ranked by RealAI."
        ),
        Note::Intervals { resamples } => intervals_note(*resamples),
        Note::NotSignificant { resamples } => not_significant_note(*resamples),
        Note::SeedSpread { seeds } => seed_spread_note(*seeds),
        Note::PassiveJoint(u) => super::passive::passive_note(u),
        Note::HardwareRule => hardware_rule_note(),
        Note::InfoMissing { controller, files } => format!(
            "`{}`: no {} in its folder; the folder name is used for what is missing.",
            text(controller),
            files.join(", ")
        ),
    }
}

/// The text of [`Note::Intervals`].
fn intervals_note(resamples: usize) -> String {
    format!(
        "Brackets: 95 % percentile-bootstrap intervals ({resamples} resamples) that resample what is random — the repetitions within each noise level, the perturbation draws. A score without brackets has a zero-width interval: the grid criteria (model, torque step response, time delay) have one run per grid value and nothing sampled, and a noise criterion whose levels all pass or all fail unanimously has nothing to resample."
    )
}

/// The text of [`Note::NotSignificant`].
fn not_significant_note(resamples: usize) -> String {
    format!(
        "≈ after a rank: the lead of that controller's overall robustness over the next-ranked one is not significant at the 5 % level — the 95 % paired-bootstrap interval of the difference ({resamples} resamples over the runs the two share a seed with; `dpbench compare`) contains 0."
    )
}

/// What the seed-spread table's note says.
fn seed_spread_note(seeds: u32) -> String {
    format!(
        "Across {seeds} scenario seeds (the scenario's seed and {} derived from it, `dpbench run --seeds {seeds}`). The runs a seed can change — the noise and perturbation criteria, and every run of a controller that draws from its seed or of a scenario with resets — are rerun per seed; the model, torque-response and delay grids and the nominal run of a deterministic controller, which no seed changes, run once, so their spread is 0. SD: sample standard deviation across seeds.",
        seeds.saturating_sub(1)
    )
}

/// What the hardware table's rule note says.
fn hardware_rule_note() -> String {
    "Each experiment is one logged run on the real robot, scored with the stage's RealAI weights (0 without a swing-up); Swingup Success counts the experiments that swung up, the metrics are those of the best experiment (the first with the highest score), Best = its score, Average = the mean over all experiments (brackets: its 95 % percentile-bootstrap interval over the experiments). Ranked by Average RealAI Score, as the reference's board.".to_string()
}
