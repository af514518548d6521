//! Which way from nominal a varied quantity goes (the safety margins, `docs/scores.md`).

/// Which way from nominal a quantity is varied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Direction {
    /// Below nominal (smaller values).
    Down,
    /// Above nominal (larger values).
    Up,
}

impl Direction {
    /// The name in tables: `down` or `up`.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Down => "down",
            Direction::Up => "up",
        }
    }

    /// −1 down, +1 up.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Down => -1.0,
            Direction::Up => 1.0,
        }
    }
}
