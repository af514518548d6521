//! Scores: performance metrics of a run, RealAI scores, robustness scores, combined score
//! (`benchmark-and-scores.md` §3–4).

mod metrics;

pub use metrics::{Metrics, MetricsTracker};
