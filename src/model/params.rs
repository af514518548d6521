//! Model parameters: the 17 values of a model file, read strictly from TOML and validated.

use std::path::Path;

/// The model parameter keys, exactly as the reference's `model_parameters.yml` names them.
pub const PARAM_KEYS: [&str; 17] =
    ["m1", "m2", "l1", "l2", "r1", "r2", "I1", "I2", "b1", "b2", "cf1", "cf2", "Ir", "gr", "g", "tl1", "tl2"];

/// Error loading or validating a model parameter file. Displays as one line naming the file and key.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read: missing, not a regular file, unreadable, or not UTF-8.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file, as given.
        file: String,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The text does not parse as TOML.
    #[error("{file}: not valid TOML: {message}")]
    Syntax {
        /// The file (or the name the text was given under).
        file: String,
        /// The TOML parser's message.
        message: String,
    },
    /// A key is unknown, missing, not a number, not finite, or outside its range (`m`, `l`, `r`,
    /// `I`, `g`, `gr` must be > 0; `Ir`, `tl1`, `tl2` ≥ 0; `b`, `cf` may be negative).
    #[error("{file}: key `{key}`: {problem}")]
    Key {
        /// The file (or the name the table was given under).
        file: String,
        /// The offending key.
        key: String,
        /// What is wrong and what was expected.
        problem: String,
    },
}

/// Physical parameters of the double pendulum (SI units), with the reference's names.
///
/// `I1`, `I2` are link inertias about the link's own pivot; `r1`, `r2` the pivot-to-COM
/// distances; `Ir` the motor rotor inertia and `gr` the gear ratio; `tl` the symmetric torque
/// limits as written in the file (the robot later forces the passive joint's limit to 0).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[allow(non_snake_case)]
pub struct ModelParams {
    /// Mass of link 1 (kg).
    pub m1: f64,
    /// Mass of link 2 (kg).
    pub m2: f64,
    /// Length of link 1, shoulder to elbow (m).
    pub l1: f64,
    /// Length of link 2, elbow to tip (m).
    pub l2: f64,
    /// Distance from the shoulder to link 1's centre of mass (m).
    pub r1: f64,
    /// Distance from the elbow to link 2's centre of mass (m).
    pub r2: f64,
    /// Inertia of link 1 about the shoulder axis, not about its centre of mass (kg·m²).
    pub I1: f64,
    /// Inertia of link 2 about the elbow axis, not about its centre of mass (kg·m²).
    pub I2: f64,
    /// Viscous damping of joint 1 (N·m·s/rad); may be negative in a robustness sweep.
    pub b1: f64,
    /// Viscous damping of joint 2 (N·m·s/rad); may be negative in a robustness sweep.
    pub b2: f64,
    /// Coulomb friction of joint 1 (N·m), smoothed as `cf1·atan(100 q̇1)`; may be negative.
    pub cf1: f64,
    /// Coulomb friction of joint 2 (N·m), smoothed as `cf2·atan(100 q̇2)`; may be negative.
    pub cf2: f64,
    /// Motor rotor inertia, one value for both motors (kg·m²).
    pub Ir: f64,
    /// Gear ratio of the motors (dimensionless; 6 in all reference data).
    pub gr: f64,
    /// Gravitational acceleration (m/s²).
    pub g: f64,
    /// Torque limit of joint 1, `|u1| ≤ tl1` (N·m), as written in the file.
    pub tl1: f64,
    /// Torque limit of joint 2, `|u2| ≤ tl2` (N·m), as written in the file.
    pub tl2: f64,
}

/// What a key must satisfy.
#[derive(Clone, Copy)]
enum Bound {
    Positive,
    NonNegative,
    Any,
}

fn bound_of(key: &str) -> Bound {
    match key {
        "m1" | "m2" | "l1" | "l2" | "r1" | "r2" | "I1" | "I2" | "g" | "gr" => Bound::Positive,
        "Ir" | "tl1" | "tl2" => Bound::NonNegative,
        _ => Bound::Any,
    }
}

impl ModelParams {
    /// Load and validate a parameter file (flat TOML with all keys of [`PARAM_KEYS`]).
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let file = path.display().to_string();
        let text =
            crate::io::read_input_to_string(path).map_err(|source| ModelError::Io { file: file.clone(), source })?;
        Self::from_toml_str(&text, &file)
    }

    /// Parse and validate TOML text; `file` names the source in error messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ModelError> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| ModelError::Syntax {
            file: file.to_string(),
            message: e.message().to_string(),
        })?;
        Self::from_table(&table, file)
    }

    /// Validate a TOML table (also used for model tables embedded in other files).
    pub fn from_table(table: &toml::Table, file: &str) -> Result<Self, ModelError> {
        let err =
            |key: &str, problem: String| ModelError::Key { file: file.to_string(), key: key.to_string(), problem };
        if let Some(unknown) = table.keys().find(|k| !PARAM_KEYS.contains(&k.as_str())) {
            return Err(err(unknown, format!("unknown key; expected one of {}", PARAM_KEYS.join(" "))));
        }
        let mut values = [0.0; 17];
        for (slot, key) in values.iter_mut().zip(PARAM_KEYS) {
            let value = match table.get(key) {
                None => return Err(err(key, "missing".into())),
                Some(toml::Value::Float(v)) => *v,
                Some(toml::Value::Integer(v)) => *v as f64,
                Some(other) => return Err(err(key, format!("expected a number, found {}", other.type_str()))),
            };
            check_value(key, value).map_err(|p| err(key, p.to_string()))?;
            *slot = value;
        }
        let [m1, m2, l1, l2, r1, r2, i1, i2, b1, b2, cf1, cf2, ir, gr, g, tl1, tl2] = values;
        Ok(ModelParams { m1, m2, l1, l2, r1, r2, I1: i1, I2: i2, b1, b2, cf1, cf2, Ir: ir, gr, g, tl1, tl2 })
    }

    /// Re-validate after programmatic changes (e.g. a robustness-sweep variation).
    pub fn validate(&self, file: &str) -> Result<(), ModelError> {
        for (key, value) in PARAM_KEYS.iter().zip(self.values()) {
            check_value(key, value).map_err(|problem| ModelError::Key {
                file: file.to_string(),
                key: key.to_string(),
                problem: problem.to_string(),
            })?;
        }
        Ok(())
    }

    /// Values in the order of [`PARAM_KEYS`].
    pub fn values(&self) -> [f64; 17] {
        [
            self.m1, self.m2, self.l1, self.l2, self.r1, self.r2, self.I1, self.I2, self.b1, self.b2, self.cf1,
            self.cf2, self.Ir, self.gr, self.g, self.tl1, self.tl2,
        ]
    }

    /// The same inertial parameters with the leaderboard overrides: `b = cf = Ir = 0`.
    pub fn frictionless(&self) -> Self {
        ModelParams { b1: 0.0, b2: 0.0, cf1: 0.0, cf2: 0.0, Ir: 0.0, ..*self }
    }

    /// TOML text of these parameters (round-trips exactly).
    pub fn to_toml(&self) -> String {
        PARAM_KEYS.iter().zip(self.values()).map(|(k, v)| format!("{k} = {v:?}\n")).collect()
    }
}

/// A parameter value outside its range (the problem part of a [`ModelError::Key`]).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
enum BadValue {
    #[error("expected a finite number, found {0}")]
    NotFinite(f64),
    #[error("expected a number > 0, found {0}")]
    NotPositive(f64),
    #[error("expected a number >= 0, found {0}")]
    Negative(f64),
}

fn check_value(key: &str, value: f64) -> Result<(), BadValue> {
    if !value.is_finite() {
        return Err(BadValue::NotFinite(value));
    }
    match bound_of(key) {
        Bound::Positive if value <= 0.0 => Err(BadValue::NotPositive(value)),
        Bound::NonNegative if value < 0.0 => Err(BadValue::Negative(value)),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "m1 = 0.5\nm2 = 0.6\nl1 = 0.2\nl2 = 0.3\nr1 = 0.2\nr2 = 0.25\nI1 = 0.03\nI2 = 0.05\n\
        b1 = -0.1\nb2 = 0\ncf1 = -0.2\ncf2 = 0.1\nIr = 0\ngr = 6\ng = 9.81\ntl1 = 6\ntl2 = 0\n";

    #[test]
    fn accepts_negative_friction_and_integer_values() {
        let p = ModelParams::from_toml_str(GOOD, "good.toml").unwrap();
        assert_eq!(p.b1, -0.1);
        assert_eq!(p.gr, 6.0);
        assert_eq!(ModelParams::from_toml_str(&p.to_toml(), "x").unwrap(), p);
    }

    fn error_of(text: &str) -> String {
        ModelParams::from_toml_str(text, "bad.toml").unwrap_err().to_string()
    }

    #[test]
    fn errors_name_file_and_key() {
        assert_eq!(
            error_of(&GOOD.replace("m1 = 0.5", "m1 = -0.5")),
            "bad.toml: key `m1`: expected a number > 0, found -0.5"
        );
        assert!(error_of(&GOOD.replace("Ir = 0", "Ir = -1")).starts_with("bad.toml: key `Ir`: expected a number >= 0"));
        assert!(error_of(&GOOD.replace("tl2 = 0", "tl2 = -6")).contains("key `tl2`"));
        assert!(error_of(&GOOD.replace("g = 9.81", "g = nan")).contains("key `g`: expected a finite number"));
        assert!(error_of(&GOOD.replace("l2 = 0.3\n", "")).contains("key `l2`: missing"));
        assert!(
            error_of(&GOOD.replace("I2 = 0.05", "I2 = \"x\"")).contains("key `I2`: expected a number, found string")
        );
        assert!(error_of(&format!("{GOOD}mass = 1\n")).contains("key `mass`: unknown key"));
        assert!(error_of("m1 = ").starts_with("bad.toml: not valid TOML"));
        assert_eq!(error_of(&GOOD.replace("r2 = 0.25", "r2 = 0")).lines().count(), 1);
    }
}
