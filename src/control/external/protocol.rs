//! The messages of the external-controller protocol, version 1 (`docs/controller-protocol.md`):
//! what dpbench writes (`reset`, `step`) and how it reads the replies (`ready`, torques, `error`).

use std::fmt::Write;

use crate::model::{ModelParams, Robot, PARAM_KEYS};
use crate::sim::SimConfig;
use crate::{State, Torque};

/// The protocol version dpbench speaks.
pub(super) const PROTOCOL: u64 = 1;

/// The run-independent part of a `reset` message: everything but the seed, as JSON members
/// (`"robot":…,"dt":…,…`), so a reset costs one `format!`.
pub(super) fn reset_members(robot: Robot, model: &ModelParams, sim: &SimConfig, torque_limit: &Torque) -> String {
    let mut s = String::new();
    let x0 = &sim.x0;
    write!(
        s,
        "\"robot\":\"{}\",\"dt\":{:?},\"t0\":{:?},\"t_final\":{:?},\"x0\":[{:?},{:?},{:?},{:?}],\"torque_limit\":[{:?},{:?}],\"model\":{{",
        robot.name(),
        sim.dt,
        sim.t0,
        sim.t_final,
        x0[0],
        x0[1],
        x0[2],
        x0[3],
        torque_limit[0],
        torque_limit[1]
    )
    .expect("writing to a String");
    for (i, (key, value)) in PARAM_KEYS.iter().zip(model.values()).enumerate() {
        let sep = if i == 0 { "" } else { "," };
        write!(s, "{sep}\"{key}\":{value:?}").expect("writing to a String");
    }
    s.push('}');
    s
}

/// The `reset` line for a run seeded with `seed`.
pub(super) fn reset_line(members: &str, seed: u64) -> String {
    format!("{{\"type\":\"reset\",\"protocol\":{PROTOCOL},\"seed\":{seed},{members}}}\n")
}

/// Write the `step` line for `(t, x)` into `line` (cleared first; no allocation once `line` has
/// grown). Floats use Rust's shortest round-trip form, which is valid JSON for finite values. On the
/// first step after a reset of simulation v3 (`after_reset`) the line ends with `"after_reset":true`;
/// otherwise the key is absent and the line is the one protocol 1 always had.
pub(super) fn write_step(line: &mut String, t: f64, x: &State, after_reset: bool) {
    line.clear();
    write!(line, "{{\"type\":\"step\",\"t\":{t:?},\"x\":[{:?},{:?},{:?},{:?}]", x[0], x[1], x[2], x[3])
        .expect("writing to a String");
    if after_reset {
        line.push_str(",\"after_reset\":true");
    }
    line.push_str("}\n");
}

/// A reply to `step`: torques, or the controller giving up. Unknown keys are ignored.
#[derive(serde::Deserialize)]
struct StepReply<'a> {
    u: Option<[f64; 2]>,
    #[serde(borrow)]
    error: Option<std::borrow::Cow<'a, str>>,
}

/// A reply to `reset`.
#[derive(serde::Deserialize)]
struct ReadyReply<'a> {
    #[serde(rename = "type", borrow)]
    kind: Option<std::borrow::Cow<'a, str>>,
    protocol: Option<u64>,
    #[serde(borrow)]
    error: Option<std::borrow::Cow<'a, str>>,
}

/// The first `n` bytes of a reply, for an error message.
pub(super) fn excerpt(line: &[u8]) -> String {
    const N: usize = 80;
    let text = String::from_utf8_lossy(&line[..line.len().min(N)]);
    if line.len() > N {
        format!("`{text}…`")
    } else {
        format!("`{text}`")
    }
}

/// JSON has no NaN or infinity; a reply spelling them (as Python's `json.dumps` does) is a
/// non-finite torque rather than garbage.
pub(super) fn spells_non_finite(line: &[u8]) -> bool {
    let text = String::from_utf8_lossy(line);
    text.contains("NaN") || text.contains("Infinity")
}

/// A reply that fails the run; the text is the run's failure reason. Excerpts are quoted in
/// backticks (the first 80 bytes of the reply).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(super) enum ReplyError {
    /// The reply carried `error`.
    #[error("controller reported: {0}")]
    Reported(String),
    #[error("non-finite torque [{0}, {1}]")]
    NonFinite(f64, f64),
    /// The reply spells NaN or infinity, which JSON cannot hold.
    #[error("non-finite torque in the reply {0}")]
    NonFiniteSpelled(String),
    #[error("reply to step without `u`: {0}")]
    NoTorque(String),
    #[error("unparseable reply to step: {0}")]
    Unparseable(String),
    #[error("speaks protocol {0}, dpbench speaks {PROTOCOL}")]
    Protocol(u64),
    #[error("expected {{\"type\":\"ready\",\"protocol\":{PROTOCOL}}} after reset, got {0}")]
    NotReady(String),
}

/// Parse a reply to `step`: the torques, or the reason the run fails.
pub(super) fn parse_step_reply(line: &[u8]) -> Result<Torque, ReplyError> {
    match serde_json::from_slice::<StepReply>(line) {
        Ok(StepReply { error: Some(why), .. }) => Err(ReplyError::Reported(why.into_owned())),
        Ok(StepReply { u: Some(u), .. }) if u.iter().all(|v| v.is_finite()) => Ok(Torque::from(u)),
        Ok(StepReply { u: Some(u), .. }) => Err(ReplyError::NonFinite(u[0], u[1])),
        Ok(StepReply { u: None, .. }) => Err(ReplyError::NoTorque(excerpt(line))),
        Err(_) if spells_non_finite(line) => Err(ReplyError::NonFiniteSpelled(excerpt(line))),
        Err(_) => Err(ReplyError::Unparseable(excerpt(line))),
    }
}

/// Check a reply to `reset`: `{"type":"ready","protocol":1}`.
pub(super) fn parse_ready(line: &[u8]) -> Result<(), ReplyError> {
    match serde_json::from_slice::<ReadyReply>(line) {
        Ok(ReadyReply { error: Some(why), .. }) => Err(ReplyError::Reported(why.into_owned())),
        Ok(ReadyReply { kind: Some(k), protocol: Some(p), .. }) if k == "ready" => {
            if p == PROTOCOL {
                Ok(())
            } else {
                Err(ReplyError::Protocol(p))
            }
        }
        _ => Err(ReplyError::NotReady(excerpt(line))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_line_round_trips_every_bit() {
        let mut line = String::new();
        let x = State::new(std::f64::consts::PI + 1e-17, -1.234e-300, 7.0, -0.1);
        write_step(&mut line, 0.002 * 3.0, &x, false);
        assert!(line.ends_with("]}\n"));
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["type"], "step");
        assert_eq!(v["t"].as_f64().unwrap().to_bits(), (0.002f64 * 3.0).to_bits());
        for i in 0..4 {
            assert_eq!(v["x"][i].as_f64().unwrap().to_bits(), x[i].to_bits(), "x[{i}]");
        }
    }

    #[test]
    fn only_the_first_step_after_a_reset_carries_after_reset() {
        let mut line = String::new();
        let x = State::new(0.5, -1.0, 0.0, 2.5);
        write_step(&mut line, 1.25, &x, false);
        assert_eq!(line, "{\"type\":\"step\",\"t\":1.25,\"x\":[0.5,-1.0,0.0,2.5]}\n", "protocol 1's line, unchanged");
        write_step(&mut line, 1.25, &x, true);
        assert_eq!(line, "{\"type\":\"step\",\"t\":1.25,\"x\":[0.5,-1.0,0.0,2.5],\"after_reset\":true}\n");
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["after_reset"], true);
    }

    #[test]
    fn reset_line_carries_the_model_and_seed() {
        let file = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/models/design_A.0_model_2.0_leaderboard.toml");
        let model = ModelParams::load(std::path::Path::new(file)).unwrap();
        let members = reset_members(Robot::Pendubot, &model, &SimConfig::leaderboard(), &Torque::new(6.0, 0.0));
        let line = reset_line(&members, u64::MAX);
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["protocol"], PROTOCOL);
        assert_eq!(v["seed"].as_u64(), Some(u64::MAX));
        assert_eq!(v["robot"], "pendubot");
        assert_eq!(v["dt"], 0.002);
        assert_eq!(v["torque_limit"][1], 0.0);
        assert_eq!(v["model"].as_object().unwrap().len(), PARAM_KEYS.len());
        assert_eq!(v["model"]["r2"].as_f64(), Some(model.r2));
    }

    #[test]
    fn step_replies() {
        assert_eq!(parse_step_reply(br#"{"u":[1.5,-2]}"#), Ok(Torque::new(1.5, -2.0)));
        assert_eq!(parse_step_reply(br#"{"u":[1,0],"debug":{"k":3}}"#), Ok(Torque::new(1.0, 0.0)));
        let err = |line: &[u8]| parse_step_reply(line).unwrap_err().to_string();
        assert_eq!(err(br#"{"error":"lost it"}"#), "controller reported: lost it");
        assert!(err(br#"{"u":[NaN,0]}"#).starts_with("non-finite torque"), "{}", err(br#"{"u":[NaN,0]}"#));
        assert!(err(br#"{"u":[1e999,0]}"#).starts_with("unparseable"));
        assert!(err(b"hello world").starts_with("unparseable reply to step: `hello world`"));
        assert!(err(br#"{"u":[1]}"#).starts_with("unparseable"));
        assert!(err(br#"{"u":null}"#).starts_with("reply to step without `u`"));
        assert!(err(&[b'x'; 500]).ends_with("…`"));
    }

    /// Torques arrive with the bits the controller wrote: serde_json's default float parser can
    /// be 1 ulp off (these two were), so dpbench enables its correctly rounded one.
    #[test]
    fn reply_floats_parse_correctly_rounded() {
        for text in ["-0.20188386916954926", "-0.22307554221154646", "5e-324", "1.7976931348623157e308", "0.1"] {
            let u = parse_step_reply(format!("{{\"u\":[{text},0]}}").as_bytes()).unwrap();
            assert_eq!(u[0].to_bits(), text.parse::<f64>().unwrap().to_bits(), "{text}");
        }
    }

    #[test]
    fn ready_replies() {
        assert_eq!(parse_ready(br#"{"type":"ready","protocol":1}"#), Ok(()));
        assert_eq!(
            parse_ready(br#"{"type":"ready","protocol":2}"#).unwrap_err().to_string(),
            "speaks protocol 2, dpbench speaks 1"
        );
        assert_eq!(
            parse_ready(br#"{"u":[0,0]}"#).unwrap_err().to_string(),
            "expected {\"type\":\"ready\",\"protocol\":1} after reset, got `{\"u\":[0,0]}`"
        );
        assert_eq!(parse_ready(br#"{"error":"no GPU"}"#).unwrap_err().to_string(), "controller reported: no GPU");
    }
}
