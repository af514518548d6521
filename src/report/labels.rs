//! Display names of criteria and robots, as the published leaderboards and the reference's plots
//! name them (the criteria's are [`crate::schema::CriterionDef`]'s; an unknown key shows as itself).

use crate::schema::{CriterionDef, CriterionKind};

/// A criterion's entry, if the key is one.
fn def(criterion: &str) -> Option<&'static CriterionDef> {
    CriterionKind::from_key(criterion).map(CriterionKind::def)
}

/// Short legend / axis name of a criterion (the reference's bar-chart names).
pub(super) fn criterion_short(criterion: &str) -> &str {
    def(criterion).map_or(criterion, |d| d.short)
}

/// Plot title of a criterion (the reference's per-criterion figure titles).
pub(super) fn criterion_title(criterion: &str) -> &str {
    def(criterion).map_or(criterion, |d| d.title)
}

/// x-axis label of a criterion's grid.
pub(super) fn criterion_axis(criterion: &str) -> &str {
    def(criterion).map_or(criterion, |d| d.axis)
}

/// `acrobot` → `Acrobot`.
pub fn robot_title(robot: &str) -> String {
    let mut c = robot.chars();
    c.next().map(|f| f.to_uppercase().chain(c).collect()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels() {
        assert_eq!(criterion_short("measurement_noise"), "velocity noise");
        assert_eq!(criterion_axis("delay"), "time delay [s]");
        assert_eq!(criterion_title("model"), "Model Robustness");
        assert_eq!(criterion_title("other"), "other");
        assert_eq!(robot_title("pendubot"), "Pendubot");
        assert_eq!(robot_title(""), "");
    }
}
