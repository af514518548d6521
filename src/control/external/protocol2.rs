//! The messages of the external-controller protocol, version 2 (`docs/controller-protocol.md`, "Version 2"):
//! a batch's `reset` line, `step` messages in JSON or binary framing, and how the replies (`ready`,
//! torques with ids, per-run `errors`, `error`) are read. Which run a reply's torques belong to is
//! decided in `batch`; here a reply is only parsed.

use std::borrow::Cow;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::Write as _;

use super::protocol::{excerpt, spells_non_finite, ReplyError};
use crate::control::Ask;
use crate::model::{ModelParams, Robot, PARAM_KEYS};
use crate::sim::SimConfig;
use crate::{State, Torque};

/// The protocol version of this module.
pub(super) const PROTOCOL2: u64 = 2;
/// The first 4 bytes of every binary frame.
pub(super) const MAGIC: &[u8; 4] = b"DPB2";
/// Binary frame kinds.
pub(super) const KIND_STEP: u32 = 1;
pub(super) const KIND_TORQUES: u32 = 2;
/// Bytes of a binary reply's header.
pub(super) const HEADER: usize = 16;

/// How a batch's steps are written, as the controller chose in `ready`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Framing {
    Json,
    Binary,
}

/// The batch-independent members of a `reset` (`"robot":…,"model":{…}`), as JSON.
pub(super) fn shared_members(robot: Robot, model: &ModelParams, sim: &SimConfig, torque_limit: &Torque) -> String {
    let mut s = String::new();
    write!(
        s,
        "\"robot\":\"{}\",\"dt\":{:?},\"t0\":{:?},\"t_final\":{:?},\"torque_limit\":[{:?},{:?}],\"model\":{{",
        robot.name(),
        sim.dt,
        sim.t0,
        sim.t_final,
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

/// The `reset` line of a batch of `runs` (controller seed, start state); their ids are their positions.
pub(super) fn reset_line(members: &str, runs: &[(u64, State)]) -> String {
    let mut s = format!(
        "{{\"type\":\"reset\",\"protocol\":{PROTOCOL2},\"framings\":[\"json\",\"binary\"],{members},\"runs\":["
    );
    for (id, (seed, x0)) in runs.iter().enumerate() {
        let sep = if id == 0 { "" } else { "," };
        write!(s, "{sep}{{\"id\":{id},\"seed\":{seed},\"x0\":[{:?},{:?},{:?},{:?}]}}", x0[0], x0[1], x0[2], x0[3])
            .expect("writing to a String");
    }
    s.push_str("]}\n");
    s
}

/// Write a JSON `step` line into `buf` (cleared first).
pub(super) fn write_step_json(buf: &mut Vec<u8>, t: f64, asked: &[Ask]) {
    buf.clear();
    let _ = write!(buf, "{{\"type\":\"step\",\"t\":{t:?},\"ids\":[");
    for (j, a) in asked.iter().enumerate() {
        let _ = write!(buf, "{}{}", if j == 0 { "" } else { "," }, a.run);
    }
    buf.extend_from_slice(b"],\"x\":[");
    for (j, a) in asked.iter().enumerate() {
        let x = &a.x;
        let sep = if j == 0 { "" } else { "," };
        let _ = write!(buf, "{sep}[{:?},{:?},{:?},{:?}]", x[0], x[1], x[2], x[3]);
    }
    buf.push(b']');
    if asked.iter().any(|a| a.after_reset) {
        buf.extend_from_slice(b",\"after_reset\":[");
        for (j, a) in asked.iter().filter(|a| a.after_reset).enumerate() {
            let _ = write!(buf, "{}{}", if j == 0 { "" } else { "," }, a.run);
        }
        buf.push(b']');
    }
    buf.extend_from_slice(b"}\n");
}

/// `n` rounded up to a multiple of 8.
fn pad8(n: usize) -> usize {
    n.div_ceil(8) * 8
}

/// Bytes of a binary step frame for `n` runs.
pub(super) fn step_frame_len(n: usize) -> usize {
    24 + pad8(4 * n) + pad8(n) + 32 * n
}

/// Bytes after the header of a binary torque frame with `n` pairs.
pub(super) fn torque_body_len(n: usize) -> usize {
    pad8(4 * n) + 16 * n
}

/// Write a binary step frame into `buf` (cleared first).
pub(super) fn write_step_binary(buf: &mut Vec<u8>, t: f64, asked: &[Ask]) {
    buf.clear();
    let n = asked.len();
    buf.extend_from_slice(MAGIC);
    buf.extend_from_slice(&KIND_STEP.to_le_bytes());
    buf.extend_from_slice(&(n as u32).to_le_bytes());
    buf.extend_from_slice(&0u32.to_le_bytes());
    buf.extend_from_slice(&t.to_le_bytes());
    for a in asked {
        buf.extend_from_slice(&(a.run as u32).to_le_bytes());
    }
    buf.resize(24 + pad8(4 * n), 0);
    buf.extend(asked.iter().map(|a| u8::from(a.after_reset)));
    buf.resize(24 + pad8(4 * n) + pad8(n), 0);
    for a in asked {
        for v in a.x.iter() {
            buf.extend_from_slice(&v.to_le_bytes());
        }
    }
    debug_assert_eq!(buf.len(), step_frame_len(n));
}

/// A parsed reply to a step, before attribution: (id, torque) pairs and (id, reason) failures.
#[derive(Debug, Default)]
pub(super) struct Reply {
    pub torques: Vec<(u64, [f64; 2])>,
    pub errors: Vec<(u64, String)>,
}

/// A reply that fails the whole batch; the text is every remaining run's failure reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(super) enum BatchError {
    #[error(transparent)]
    Reply(#[from] ReplyError),
    #[error("reply to step has {torques} torques for {runs} runs")]
    Count { torques: usize, runs: usize },
    #[error("reply to step names unknown run {0}")]
    Unknown(u64),
    #[error("reply to step answers run {0}, which was not asked")]
    NotAsked(u64),
    #[error("speaks protocol {0}, its controller file says {PROTOCOL2}")]
    Protocol(u64),
    #[error("expected {{\"type\":\"ready\",\"protocol\":{PROTOCOL2}}} after reset, got {0}")]
    NotReady(String),
    #[error("`ready` names the framing `{0}`, not json or binary")]
    Framing(String),
}

#[derive(serde::Deserialize)]
struct ReadyReply<'a> {
    #[serde(rename = "type", borrow)]
    kind: Option<Cow<'a, str>>,
    protocol: Option<u64>,
    #[serde(borrow)]
    framing: Option<Cow<'a, str>>,
    #[serde(borrow)]
    error: Option<Cow<'a, str>>,
}

/// Check a reply to a batch's `reset`: `{"type":"ready","protocol":2}` and its framing.
pub(super) fn parse_ready(line: &[u8]) -> Result<Framing, BatchError> {
    match serde_json::from_slice::<ReadyReply>(line) {
        Ok(ReadyReply { error: Some(why), .. }) => Err(ReplyError::Reported(why.into_owned()).into()),
        Ok(ReadyReply { kind: Some(k), protocol: Some(p), framing, .. }) if k == "ready" => {
            if p != PROTOCOL2 {
                return Err(BatchError::Protocol(p));
            }
            match framing.as_deref() {
                None | Some("json") => Ok(Framing::Json),
                Some("binary") => Ok(Framing::Binary),
                Some(other) => Err(BatchError::Framing(other.chars().take(40).collect())),
            }
        }
        _ => Err(BatchError::NotReady(excerpt(line))),
    }
}

#[derive(serde::Deserialize)]
struct StepReply<'a> {
    u: Option<Vec<[Option<f64>; 2]>>,
    ids: Option<Vec<u64>>,
    #[serde(borrow)]
    errors: Option<HashMap<Cow<'a, str>, Cow<'a, str>>>,
    #[serde(borrow)]
    error: Option<Cow<'a, str>>,
}

/// Parse a JSON reply to a step that asked `asked` into `out` (cleared first). `null`, and `NaN` or
/// `Infinity` as Python writes them, are non-finite torques of their run.
pub(super) fn parse_json_reply(line: &[u8], asked: &[Ask], out: &mut Reply) -> Result<(), BatchError> {
    out.torques.clear();
    out.errors.clear();
    let spelled;
    let parsed = match serde_json::from_slice::<StepReply>(line) {
        Ok(r) => r,
        Err(_) if spells_non_finite(line) => {
            let text = String::from_utf8_lossy(line);
            spelled = text.replace("-Infinity", "null").replace("Infinity", "null").replace("NaN", "null");
            serde_json::from_str::<StepReply>(&spelled).map_err(|_| ReplyError::NonFiniteSpelled(excerpt(line)))?
        }
        Err(_) => return Err(ReplyError::Unparseable(excerpt(line)).into()),
    };
    if let Some(why) = parsed.error {
        return Err(ReplyError::Reported(why.into_owned()).into());
    }
    if parsed.u.is_none() && parsed.errors.is_none() {
        return Err(ReplyError::NoTorque(excerpt(line)).into());
    }
    let u = parsed.u.unwrap_or_default();
    let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    match parsed.ids {
        Some(ids) => {
            if ids.len() != u.len() {
                return Err(BatchError::Count { torques: u.len(), runs: ids.len() });
            }
            out.torques.extend(ids.into_iter().zip(u).map(|(id, [a, b])| (id, [nan(a), nan(b)])));
        }
        None if u.is_empty() && parsed.errors.is_some() => {}
        None => {
            if asked.len() != u.len() {
                return Err(BatchError::Count { torques: u.len(), runs: asked.len() });
            }
            out.torques.extend(asked.iter().zip(u).map(|(a, [x, y])| (a.run as u64, [nan(x), nan(y)])));
        }
    }
    for (id, why) in parsed.errors.unwrap_or_default() {
        let id = id.parse::<u64>().map_err(|_| ReplyError::Unparseable(excerpt(line)))?;
        out.errors.push((id, why.into_owned()));
    }
    out.errors.sort_by_key(|e| e.0);
    Ok(())
}

/// Check a binary reply's header: the number of torque pairs that follow.
pub(super) fn parse_binary_header(header: &[u8], asked: usize) -> Result<usize, BatchError> {
    let word = |i: usize| u32::from_le_bytes(header[i..i + 4].try_into().expect("4 bytes"));
    if header.len() != HEADER || &header[..4] != MAGIC || word(4) != KIND_TORQUES {
        return Err(ReplyError::Unparseable(excerpt(header)).into());
    }
    let n = word(8) as usize;
    if n > asked {
        return Err(BatchError::Count { torques: n, runs: asked });
    }
    Ok(n)
}

/// Read the body of a binary reply with `n` pairs into `out` (cleared first).
pub(super) fn parse_binary_body(body: &[u8], n: usize, out: &mut Reply) {
    out.torques.clear();
    out.errors.clear();
    let at = pad8(4 * n);
    let f = |i: usize| f64::from_le_bytes(body[i..i + 8].try_into().expect("8 bytes"));
    for j in 0..n {
        let id = u32::from_le_bytes(body[4 * j..4 * j + 4].try_into().expect("4 bytes"));
        out.torques.push((u64::from(id), [f(at + 16 * j), f(at + 16 * j + 8)]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn asks(n: usize) -> Vec<Ask> {
        (0..n).map(|i| Ask { run: 2 * i, x: State::new(i as f64, 0.1, -1e-300, 3.0), after_reset: i == 1 }).collect()
    }

    #[test]
    fn json_step_lines() {
        let mut buf = Vec::new();
        write_step_json(&mut buf, 0.004, &asks(2));
        let v: serde_json::Value = serde_json::from_slice(&buf).unwrap();
        assert_eq!(v["ids"], serde_json::json!([0, 2]));
        assert_eq!(v["x"][1][2].as_f64(), Some(-1e-300));
        assert_eq!(v["after_reset"], serde_json::json!([2]));
        write_step_json(&mut buf, 0.004, &asks(1));
        assert!(!String::from_utf8_lossy(&buf).contains("after_reset"));
    }

    #[test]
    fn binary_step_frames_have_the_documented_layout() {
        let mut buf = Vec::new();
        for n in [0, 1, 2, 3, 9] {
            write_step_binary(&mut buf, 0.25, &asks(n));
            assert_eq!(buf.len(), step_frame_len(n));
            assert_eq!(&buf[..4], MAGIC);
            assert_eq!(u32::from_le_bytes(buf[8..12].try_into().unwrap()), n as u32);
            assert_eq!(f64::from_le_bytes(buf[16..24].try_into().unwrap()), 0.25);
            if n >= 2 {
                assert_eq!(u32::from_le_bytes(buf[28..32].try_into().unwrap()), 2);
                let marks = 24 + pad8(4 * n);
                assert_eq!(&buf[marks..marks + 2], &[0, 1]);
                let x = marks + pad8(n);
                assert_eq!(f64::from_le_bytes(buf[x + 32..x + 40].try_into().unwrap()), 1.0);
            }
        }
    }

    #[test]
    fn json_replies() {
        let mut r = Reply::default();
        let a = asks(2);
        parse_json_reply(br#"{"u":[[1,0],[2.5,0]]}"#, &a, &mut r).unwrap();
        assert_eq!(r.torques, vec![(0, [1.0, 0.0]), (2, [2.5, 0.0])]);
        parse_json_reply(br#"{"ids":[2],"u":[[1,0]],"errors":{"0":"lost"}}"#, &a, &mut r).unwrap();
        assert_eq!((r.torques.len(), r.errors.clone()), (1, vec![(0, "lost".to_string())]));
        parse_json_reply(br#"{"u":[[NaN,0],[1,-Infinity]]}"#, &a, &mut r).unwrap();
        assert!(r.torques[0].1[0].is_nan() && r.torques[1].1[1].is_nan());
        let err = |line: &[u8]| parse_json_reply(line, &a, &mut Reply::default()).unwrap_err().to_string();
        assert_eq!(err(br#"{"u":[[1,0]]}"#), "reply to step has 1 torques for 2 runs");
        assert_eq!(err(br#"{"error":"no"}"#), "controller reported: no");
        assert!(err(b"hello").starts_with("unparseable reply to step: `hello`"));
        assert_eq!(parse_ready(br#"{"type":"ready","protocol":2,"framing":"binary"}"#), Ok(Framing::Binary));
        assert_eq!(parse_ready(br#"{"type":"ready","protocol":2}"#), Ok(Framing::Json));
        assert_eq!(
            parse_ready(br#"{"type":"ready","protocol":1}"#).unwrap_err().to_string(),
            "speaks protocol 1, its controller file says 2"
        );
    }
}
