//! `type = "zero"`: the controller that always returns zero torque.

use super::{Controller, ControllerSpec};
use crate::{State, Torque};

/// `type = "zero"`: always `[0, 0]` (the reference simulator's behaviour without a controller).
#[derive(Debug, Clone, Copy, Default)]
pub struct ZeroSpec;

struct Zero;

impl Controller for Zero {
    fn control(&mut self, _: f64, _: &State) -> Torque {
        Torque::zeros()
    }
}

impl ControllerSpec for ZeroSpec {
    fn build(&self, _: u64) -> Box<dyn Controller> {
        Box::new(Zero)
    }

    fn draws_from_seed(&self) -> bool {
        false
    }
}
