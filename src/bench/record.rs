//! The journal record of one finished run — plan index, row, wall time, trace — and its binary codec:
//! every number as its exact bits (little endian), so a resumed sweep writes the same bytes as an
//! uninterrupted one. The structs are destructured without `..`: a field added to `RunRow`, `Metrics`
//! or `Trace` fails to compile here until the codec carries it.

use crate::schema::PassiveRule;
use crate::score::{Metrics, RunRow, Uptime};
use crate::sim::Trace;
use crate::{State, Torque};

/// One finished run as journaled.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// Index into the whole (filtered) plan.
    pub index: usize,
    /// The run's row of `runs.parquet` (without the hardware columns, which a simulated run has not).
    pub row: RunRow,
    /// The run's wall time (s), for `timings.parquet`.
    pub wall_time_s: f64,
    /// The run's trace, if it keeps one ([`crate::bench::RunSpec::keeps_trace`]).
    pub trace: Option<Trace>,
}

/// A record payload that does not decode (a journal of another dpbench build).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("journal record {0}: does not decode")]
pub struct RecordError(pub usize);

#[derive(Default)]
struct Enc(Vec<u8>);

impl Enc {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn bool(&mut self, v: bool) {
        self.0.push(v as u8);
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn f64s<const N: usize>(&mut self, rows: impl ExactSizeIterator<Item = [f64; N]>) {
        self.u64(rows.len() as u64);
        for r in rows {
            r.into_iter().for_each(|v| self.f64(v));
        }
    }
}

struct Dec<'a>(&'a [u8]);

impl Dec<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        (self.0.len() >= n).then(|| {
            let (a, b) = self.0.split_at(n);
            self.0 = b;
            a
        })
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn f64(&mut self) -> Option<f64> {
        self.u64().map(f64::from_bits)
    }
    fn bool(&mut self) -> Option<bool> {
        match self.take(1)?[0] {
            0 => Some(false),
            1 => Some(true),
            _ => None,
        }
    }
    fn len(&mut self) -> Option<usize> {
        let n = self.u64()? as usize;
        (n <= self.0.len()).then_some(n)
    }
    fn str(&mut self) -> Option<String> {
        let n = self.len()?;
        String::from_utf8(self.take(n)?.to_vec()).ok()
    }
    fn f64s<const N: usize>(&mut self) -> Option<Vec<[f64; N]>> {
        let n = self.u64()? as usize;
        if n.checked_mul(8 * N)? > self.0.len() {
            return None;
        }
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            let mut a = [0.0; N];
            for v in &mut a {
                *v = self.f64()?;
            }
            out.push(a);
        }
        Some(out)
    }
}

fn state(x: &State) -> [f64; 4] {
    [x[0], x[1], x[2], x[3]]
}

fn torque(u: &Torque) -> [f64; 2] {
    [u[0], u[1]]
}

/// The payload of one finished run (borrowed parts, so the trace is not copied).
pub fn encode_record(index: usize, row: &RunRow, wall_time_s: f64, trace: Option<&Trace>) -> Vec<u8> {
    let mut e = Enc::default();
    e.u64(index as u64);
    e.f64(wall_time_s);
    let RunRow {
        scenario,
        version,
        robot,
        controller,
        criterion,
        parameter,
        value,
        value_index,
        repetition,
        seed,
        success,
        metrics,
        failure_reason,
        uptime,
        realai_v3,
        passive_impulse_nms,
        passive_joint,
        hardware: _,
    } = row;
    for s in [scenario, version, robot, controller, criterion, parameter] {
        e.str(s);
    }
    e.str(passive_joint.name());
    e.f64(*value);
    e.u64(*value_index as u64);
    e.u64(*repetition as u64);
    e.u64(*seed);
    e.bool(*success);
    let Metrics {
        swingup_success,
        swingup_time_s,
        energy_j,
        max_torque_nm,
        integrated_torque_nms,
        torque_cost,
        torque_smoothness_nm,
        velocity_cost,
        cost,
    } = metrics;
    e.bool(*swingup_success);
    for v in [
        swingup_time_s,
        energy_j,
        max_torque_nm,
        integrated_torque_nms,
        torque_cost,
        torque_smoothness_nm,
        velocity_cost,
        cost,
    ] {
        e.f64(*v);
    }
    e.bool(failure_reason.is_some());
    if let Some(r) = failure_reason {
        e.str(r);
    }
    e.bool(uptime.is_some());
    if let Some(Uptime { uptime_s, swingups }) = uptime {
        e.f64(*uptime_s);
        e.u64(*swingups as u64);
    }
    e.bool(realai_v3.is_some());
    if let Some(r) = realai_v3 {
        e.f64(*r);
    }
    e.f64(*passive_impulse_nms);
    e.bool(trace.is_some());
    if let Some(Trace { t, x_meas, x, u_cmd, u, reset, .. }) = trace {
        e.f64s(t.iter().map(|v| [*v]));
        e.f64s(x_meas.iter().map(state));
        e.f64s(x.iter().map(state));
        e.f64s(u_cmd.iter().map(torque));
        e.f64s(u.iter().map(torque));
        e.u64(reset.len() as u64);
        reset.iter().for_each(|b| e.bool(*b));
    }
    e.0
}

impl RunRecord {
    /// The record's payload ([`encode_record`]).
    pub fn encode(&self) -> Vec<u8> {
        encode_record(self.index, &self.row, self.wall_time_s, self.trace.as_ref())
    }

    /// Decode a payload; `n` is the record's number, for the error.
    pub fn decode(bytes: &[u8], n: usize) -> Result<RunRecord, RecordError> {
        Self::try_decode(bytes).ok_or(RecordError(n))
    }

    fn try_decode(bytes: &[u8]) -> Option<RunRecord> {
        let mut d = Dec(bytes);
        let index = d.u64()? as usize;
        let wall_time_s = d.f64()?;
        let (scenario, version, robot, controller, criterion, parameter) =
            (d.str()?, d.str()?, d.str()?, d.str()?, d.str()?, d.str()?);
        let passive_joint: PassiveRule = d.str()?.parse().ok()?;
        let value = d.f64()?;
        let value_index = u32::try_from(d.u64()?).ok()?;
        let repetition = u32::try_from(d.u64()?).ok()?;
        let seed = d.u64()?;
        let success = d.bool()?;
        let metrics = Metrics {
            swingup_success: d.bool()?,
            swingup_time_s: d.f64()?,
            energy_j: d.f64()?,
            max_torque_nm: d.f64()?,
            integrated_torque_nms: d.f64()?,
            torque_cost: d.f64()?,
            torque_smoothness_nm: d.f64()?,
            velocity_cost: d.f64()?,
            cost: d.f64()?,
        };
        let failure_reason = if d.bool()? { Some(d.str()?) } else { None };
        let uptime =
            if d.bool()? { Some(Uptime { uptime_s: d.f64()?, swingups: u32::try_from(d.u64()?).ok()? }) } else { None };
        let realai_v3 = if d.bool()? { Some(d.f64()?) } else { None };
        let passive_impulse_nms = d.f64()?;
        let trace = if d.bool()? {
            let t = d.f64s::<1>()?.into_iter().map(|[v]| v).collect();
            let x_meas = d.f64s::<4>()?.iter().map(|a| State::from_column_slice(a)).collect();
            let x = d.f64s::<4>()?.iter().map(|a| State::from_column_slice(a)).collect();
            let u_cmd = d.f64s::<2>()?.iter().map(|a| Torque::from_column_slice(a)).collect();
            let u = d.f64s::<2>()?.iter().map(|a| Torque::from_column_slice(a)).collect();
            let n = d.len()?;
            let reset = (0..n).map(|_| d.bool()).collect::<Option<Vec<bool>>>()?;
            // a run had resets exactly when its row has an uptime (`one_run::run_row`)
            Some(Trace { t, x_meas, x, u_cmd, u, reset, with_resets: uptime.is_some() })
        } else {
            None
        };
        if !d.0.is_empty() {
            return None;
        }
        let row = RunRow {
            scenario,
            version,
            robot,
            controller,
            criterion,
            parameter,
            value,
            value_index,
            repetition,
            seed,
            success,
            metrics,
            failure_reason,
            uptime,
            realai_v3,
            passive_impulse_nms,
            passive_joint,
            hardware: None,
        };
        Some(RunRecord { index, row, wall_time_s, trace })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_round_trip_bit_for_bit_and_garbage_is_refused() {
        let metrics = Metrics {
            swingup_success: true,
            swingup_time_s: f64::INFINITY,
            energy_j: 1.5,
            max_torque_nm: -0.0,
            integrated_torque_nms: 2.0,
            torque_cost: 3.0,
            torque_smoothness_nm: 4.0,
            velocity_cost: 5.0,
            cost: 6.0,
        };
        let row = RunRow {
            scenario: "s".into(),
            version: "v1".into(),
            robot: "acrobot".into(),
            controller: "lqr".into(),
            criterion: "nominal".into(),
            parameter: "nominal".into(),
            value: f64::NAN,
            value_index: 3,
            repetition: 1,
            seed: u64::MAX,
            success: false,
            metrics,
            failure_reason: Some("diverged at t = 1: ∞".into()),
            uptime: Some(Uptime { uptime_s: 12.5, swingups: 7 }),
            realai_v3: Some(12.5 / 60.0),
            passive_impulse_nms: 0.125,
            passive_joint: PassiveRule::ReferenceV3,
            hardware: None,
        };
        let mut trace = Trace::with_capacity(2, true);
        trace.t = vec![0.0, 0.1];
        trace.x = vec![State::new(1.0, 2.0, 3.0, 4.0), State::zeros()];
        trace.x_meas = vec![State::new(0.5, 0.0, f64::NAN, 1.0)];
        trace.u_cmd = vec![Torque::new(1.0, -1.0)];
        trace.u = vec![Torque::new(0.5, 0.0)];
        trace.reset = vec![true];
        let r = RunRecord { index: 12, row, wall_time_s: 0.25, trace: Some(trace) };
        let bytes = r.encode();
        let back = RunRecord::decode(&bytes, 1).unwrap();
        assert_eq!(back.encode(), bytes);
        assert!(back.row.value.is_nan() && back.row.failure_reason == r.row.failure_reason);
        assert_eq!(back.trace.as_ref().map(|t| t.x.clone()), r.trace.as_ref().map(|t| t.x.clone()));
        assert_eq!(RunRecord::decode(&bytes[..bytes.len() - 1], 4), Err(RecordError(4)));
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(RunRecord::decode(&longer, 1).is_err());
    }
}
