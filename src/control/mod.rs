//! Controllers: the `Controller` interface, controller-side filters, and the controller types.
//!
//! A controller is two things: a [`ControllerSpec`] (immutable, `Sync`, loaded once from TOML
//! with its artifacts) and a [`Controller`] built fresh for every run (per-run state and RNG).
//!
//! Classical controllers: [`lqr`] (on the CARE solver of `riccati`), [`tvlqr`] along
//! [`Trajectory`] files (fits in `pcw_polynomial`), the switching [`Combined`] controller, and
//! the simulation estimate of an LQR's region of attraction in [`roa`].
//!
//! Submitted controllers in any language run as [`external`] processes.
//!
//! Learned: SB3 SAC actors from safetensors files in [`policy`], and the seed paper's SAC+LQR in
//! [`sac_lqr`].

mod combined;
mod context;
pub mod energy;
mod error;
pub mod external;
mod filter;
mod load;
mod load_classical;
mod lockstep;
pub mod lqr;
mod pcw_polynomial;
pub mod policy;
mod replay;
mod riccati;
pub mod roa;
pub mod sac_lqr;
mod trajectory;
pub mod tvlqr;
mod zero;

pub use combined::{Combined, CombinedSpec, Condition, ErrorWrap, Region, UnknownWrap};
pub use context::DesignContext;
pub use energy::{EnergyGains, EnergyLqrSpec, EnergySwingUp};
pub use error::ControllerError;
use filter::Filter;
pub use load::{load_controller, load_lqr, LoadedController};
pub use lockstep::{Ask, Lockstep, LockstepBatch};
pub use lqr::{LqrSpec, LqrWeights};
pub use replay::{ReplaySpec, TorqueTable, TorqueTableError};
pub use trajectory::{Trajectory, TrajectoryError};
pub use tvlqr::{RiccatiError, TvlqrSpec, TvlqrWeights};
pub use zero::ZeroSpec;

pub use crate::sim::Controller;

use crate::{State, Torque};

/// An immutable controller description that builds a fresh [`Controller`] per run.
pub trait ControllerSpec: Send + Sync + std::fmt::Debug {
    /// A new instance, reset, whose random draws (if any) come from `seed`.
    fn build(&self, seed: u64) -> Box<dyn Controller>;

    /// Whether instances draw from their seed (sampled actions, a submission given the seed). The
    /// default is `true`, the safe answer for a controller that does not say: `dpbench run --seeds`
    /// then reruns all its runs per seed, not only those of the random criteria.
    fn draws_from_seed(&self) -> bool {
        true
    }

    /// The lockstep form of the controller, if it serves batches of runs at once (a protocol-2
    /// external controller); the runner then simulates its runs in batches.
    fn lockstep(&self) -> Option<&dyn Lockstep> {
        None
    }
}

/// A control law behind its filter stage, as the reference's `AbstractController` does: the
/// filter sees the raw measurement and the controller's previous output.
pub(crate) struct Filtered {
    pub filter: Filter,
    pub inner: Box<dyn Controller>,
    u_prev: Torque,
}

impl Filtered {
    pub(crate) fn new(filter: Filter, inner: Box<dyn Controller>) -> Self {
        Filtered { filter, inner, u_prev: Torque::zeros() }
    }
}

impl Controller for Filtered {
    fn control(&mut self, t: f64, x: &State) -> Torque {
        let y = self.filter.apply(x, &self.u_prev);
        let u = self.inner.control(t, &y);
        self.u_prev = u;
        u
    }

    fn failure(&self) -> Option<String> {
        self.inner.failure()
    }
}
