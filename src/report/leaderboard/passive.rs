//! The board's notes on torque asked of the passive joint (`docs/scores.md`): per robot, every controller
//! with a non-zero `passive_impulse_nms` in some run, how much, in how many runs, and whether the
//! passive-joint rule applied or clipped it.

use std::collections::BTreeMap;

use polars::prelude::DataFrame;

use super::model::{Leaderboard, Note, PassiveUse, Section};
use crate::schema::run;
use crate::score::ScoreError;

/// Robot → the controllers that asked torque of the passive joint, by name. Empty when the run table has
/// no `passive_impulse_nms` column (files written before it existed); a missing `passive_joint` column
/// means `clip`, the only rule before it existed.
pub fn passive_uses(runs: &DataFrame) -> Result<BTreeMap<String, Vec<PassiveUse>>, ScoreError> {
    let Ok(impulse) = runs.column(run::PASSIVE_IMPULSE_NMS) else { return Ok(BTreeMap::new()) };
    let impulse = impulse.f64()?;
    let robot = runs.column(run::ROBOT)?.str()?;
    let controller = runs.column(run::CONTROLLER)?.str()?;
    let rule = runs.column(run::PASSIVE_JOINT).ok().map(|c| c.str().cloned()).transpose()?;
    let mut acc: BTreeMap<(String, String), PassiveUse> = BTreeMap::new();
    for i in 0..runs.height() {
        let (Some(r), Some(c)) = (robot.get(i), controller.get(i)) else { continue };
        let u = acc.entry((r.to_string(), c.to_string())).or_insert_with(|| PassiveUse {
            controller: c.to_string(),
            total_nms: 0.0,
            max_nms: 0.0,
            nonzero: 0,
            runs: 0,
            rules: Vec::new(),
        });
        u.runs += 1;
        let v = impulse.get(i).unwrap_or(0.0);
        if v != 0.0 {
            u.nonzero += 1;
            u.total_nms += v;
            u.max_nms = u.max_nms.max(v);
            let name = rule.as_ref().and_then(|r| r.get(i)).unwrap_or("clip").to_string();
            if !u.rules.contains(&name) {
                u.rules.push(name);
                u.rules.sort();
            }
        }
    }
    let mut out: BTreeMap<String, Vec<PassiveUse>> = BTreeMap::new();
    for ((robot, _), u) in acc {
        if u.nonzero > 0 {
            out.entry(robot).or_default().push(u);
        }
    }
    Ok(out)
}

/// The text of [`Note::PassiveJoint`] (both renderers; code spans in backticks).
pub(crate) fn passive_note(u: &PassiveUse) -> String {
    let what = match u.rules.as_slice() {
        [one] if one == "reference-v3" => "it was applied (`passive_joint = \"reference-v3\"`)".to_string(),
        [one] if one == "clip" => "it was clipped to 0 (`passive_joint = \"clip\"`)".to_string(),
        [one] if one == "hardware" => "the robot's log records it as commanded (`tau_con`)".to_string(),
        rules => format!("under the rules {}", rules.iter().map(|r| format!("`{r}`")).collect::<Vec<_>>().join(", ")),
    };
    format!(
        "`{}` asked torque of the passive joint in {} of {} runs: {:.3} N·m·s in all, at most {:.3} N·m·s in one run (Σ |u| · dt outside resets; a log: over its time stamps); {what}.",
        u.controller, u.nonzero, u.runs, u.total_nms, u.max_nms
    )
}

impl Leaderboard {
    /// The board with a [`Note::PassiveJoint`] per controller of `uses` under each robot's first table.
    pub fn with_passive_notes(mut self, uses: &BTreeMap<String, Vec<PassiveUse>>) -> Leaderboard {
        for board in &mut self.robots {
            let Some(list) = uses.get(&board.robot) else { continue };
            let table = board.sections.iter_mut().find_map(|s| match s {
                Section::Table(t) => Some(t),
                Section::Gallery(_) => None,
            });
            if let Some(t) = table {
                t.notes.extend(list.iter().cloned().map(Note::PassiveJoint));
            }
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::testing::{run, runs, v3_run};
    use crate::score::RunRow;

    #[test]
    fn controllers_that_asked_are_noted_with_how_much_in_how_many_runs_and_the_rule() {
        let asked = |rep: u32, v: f64, rule: &str| RunRow {
            passive_impulse_nms: v,
            passive_joint: rule.parse().unwrap(),
            ..v3_run("pendubot", "mcpilco", rep, 20.0, 3)
        };
        let df = runs(vec![
            asked(0, 1.5, "reference-v3"),
            asked(1, 0.0, "reference-v3"),
            asked(2, 0.25, "reference-v3"),
            v3_run("pendubot", "lqr", 0, 1.0, 1),
            RunRow { passive_impulse_nms: 2.0, ..run("zero", "nominal", "nominal", 0, 0, false) },
        ]);
        let uses = passive_uses(&df).unwrap();
        assert_eq!(uses.keys().collect::<Vec<_>>(), ["acrobot", "pendubot"]);
        let m = &uses["pendubot"];
        assert_eq!(m.len(), 1, "lqr never asked");
        assert_eq!((m[0].nonzero, m[0].runs, m[0].total_nms, m[0].max_nms), (2, 3, 1.75, 1.5));
        let text = passive_note(&m[0]);
        assert!(text.starts_with("`mcpilco` asked torque of the passive joint in 2 of 3 runs: 1.750 N·m·s"), "{text}");
        assert!(text.contains("at most 1.500") && text.contains("it was applied"), "{text}");
        assert!(passive_note(&uses["acrobot"][0]).contains("it was clipped to 0"));
        // a run table from before the column: no notes
        let old = df.drop(run::PASSIVE_IMPULSE_NMS).unwrap();
        assert!(passive_uses(&old).unwrap().is_empty());
    }
}
