//! Display names of criteria and robots, as the published leaderboards and the reference's plots
//! name them.

/// Column header of a criterion in the published robustness leaderboards.
pub fn criterion_column(criterion: &str) -> &str {
    match criterion {
        "model" => "Model [%]",
        "measurement_noise" => "Velocity Noise [%]",
        "u_noise" => "Torque Noise [%]",
        "u_responsiveness" => "Torque Step Response [%]",
        "delay" => "Time delay [%]",
        "perturbation" => "Perturbations [%]",
        other => other,
    }
}

/// Short legend / axis name of a criterion (the reference's bar-chart names).
pub fn criterion_short(criterion: &str) -> &str {
    match criterion {
        "model" => "model",
        "measurement_noise" => "velocity noise",
        "u_noise" => "torque noise",
        "u_responsiveness" => "torque response",
        "delay" => "time delay",
        "perturbation" => "perturbations",
        other => other,
    }
}

/// Plot title of a criterion (the reference's per-criterion figure titles).
pub fn criterion_title(criterion: &str) -> &str {
    match criterion {
        "model" => "Model Robustness",
        "measurement_noise" => "Velocity Noise Robustness",
        "u_noise" => "Torque Noise Robustness",
        "u_responsiveness" => "Motor Responsiveness Robustness",
        "delay" => "Time Delay Robustness",
        "perturbation" => "Perturbation Robustness",
        other => other,
    }
}

/// x-axis label of a criterion's grid (σ is a standard deviation; the reference's "Noise
/// Variance" label is wrong).
pub fn criterion_axis(criterion: &str) -> &str {
    match criterion {
        "measurement_noise" => "velocity noise σ [rad/s]",
        "u_noise" => "torque noise σ [Nm]",
        "u_responsiveness" => "responsiveness factor k",
        "delay" => "time delay [s]",
        "perturbation" => "perturbation draw",
        other => other,
    }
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
        assert_eq!(criterion_column("u_responsiveness"), "Torque Step Response [%]");
        assert_eq!(criterion_short("measurement_noise"), "velocity noise");
        assert_eq!(criterion_axis("delay"), "time delay [s]");
        assert_eq!(criterion_title("model"), "Model Robustness");
        assert_eq!(robot_title("pendubot"), "Pendubot");
        assert_eq!(robot_title(""), "");
    }
}
