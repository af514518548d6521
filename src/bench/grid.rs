//! Value grids of the robustness criteria: explicit lists, `linspace`, and grids relative to the
//! nominal value like the reference's `get_par_list`.

use crate::toml_reader::{KeyError, TableReader};

/// The most values one grid may have (the reference's grids have 21).
pub(super) const MAX_GRID_VALUES: usize = 100_000;

/// A grid as written in a scenario; `Relative` is resolved against a nominal value per robot.
#[derive(Debug, Clone, PartialEq)]
pub enum Grid {
    /// The values as listed (an array in the file), in the criterion's unit.
    Explicit(Vec<f64>),
    /// `{ linspace = [start, stop, n] }`: NumPy's [`linspace`].
    Linspace {
        /// First value.
        start: f64,
        /// Last value (exactly).
        stop: f64,
        /// Number of values, 1 ≤ n ≤ 100 000.
        n: usize,
    },
    /// `linspace(min_rel, max_rel, n) · nominal`, `n` bumped to `n + 1` when even (`get_par_list`).
    Relative {
        /// First factor of the nominal value.
        min_rel: f64,
        /// Last factor of the nominal value.
        max_rel: f64,
        /// Number of values before the bump to odd, 1 ≤ n ≤ 100 000.
        n: usize,
    },
}

/// NumPy's `linspace(start, stop, n)`: `i·step + start` with `step = (stop − start)/(n − 1)`, the
/// last value exactly `stop`.
pub fn linspace(start: f64, stop: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![start];
    }
    let step = (stop - start) / (n - 1) as f64;
    let mut v: Vec<f64> = (0..n).map(|i| i as f64 * step + start).collect();
    if let Some(last) = v.last_mut() {
        *last = stop;
    }
    v
}

impl Grid {
    /// Read the grid at `key` of `r`: an array of numbers or a table `{ linspace = [a, b, n] }` /
    /// `{ relative = [a, b, n] }`.
    pub fn read(r: &mut TableReader<'_>, key: &str) -> Result<Grid, KeyError> {
        let is_table = matches!(r.table().get(key), Some(toml::Value::Table(_)));
        let table = if is_table { r.opt_table(key)? } else { None };
        let grid = if let Some(mut t) = table {
            let (form, spec) = if t.has("linspace") {
                ("linspace", t.opt_f64_array("linspace", Some(3))?)
            } else {
                ("relative", t.opt_f64_array("relative", Some(3))?)
            };
            let Some(spec) = spec else {
                return Err(r.error(
                    key,
                    "expected an array of numbers, { linspace = [start, stop, n] } or { relative = [min, max, n] }",
                ));
            };
            t.finish()?;
            let n = spec[2];
            if n < 1.0 || n.fract() != 0.0 {
                return Err(r.error(key, format!("{form}: the number of values must be an integer >= 1, found {n}")));
            }
            if n > MAX_GRID_VALUES as f64 {
                return Err(
                    r.error(key, format!("{form}: {n} values is more than the {MAX_GRID_VALUES} a grid may hold"))
                );
            }
            let n = n as usize;
            match form {
                "linspace" => Grid::Linspace { start: spec[0], stop: spec[1], n },
                _ => Grid::Relative { min_rel: spec[0], max_rel: spec[1], n },
            }
        } else {
            let Some(v) = r.opt_f64_array(key, None)? else {
                return Err(r.error(key, "missing (expected an array of numbers or a linspace/relative table)"));
            };
            if v.is_empty() {
                return Err(r.error(key, "empty grid"));
            }
            Grid::Explicit(v)
        };
        Ok(grid)
    }

    /// The values, with `nominal` for relative grids (`None` if the grid is relative and no nominal
    /// applies, or the nominal is 0: the reference would silently give all zeros).
    pub fn values(&self, nominal: Option<f64>) -> Result<Vec<f64>, String> {
        match self {
            Grid::Explicit(v) => Ok(v.clone()),
            Grid::Linspace { start, stop, n } => Ok(linspace(*start, *stop, *n)),
            Grid::Relative { min_rel, max_rel, n } => {
                let x0 = nominal.ok_or("a relative grid needs a model parameter's nominal value")?;
                if x0 == 0.0 {
                    return Err("a relative grid around a nominal value of 0 has only zeros; use linspace".into());
                }
                let n = if n % 2 == 0 { n + 1 } else { *n };
                Ok(linspace(*min_rel, *max_rel, n).into_iter().map(|v| v * x0).collect())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_like_numpy() {
        let v = linspace(0.0, 0.04, 21);
        assert_eq!(v.len(), 21);
        assert_eq!(v[20], 0.04);
        assert_eq!(v[1], 0.002);
        // every delay of the robustness benchmark is a whole number of 2-ms steps
        for (i, d) in v.iter().enumerate() {
            assert_eq!((d / 0.002).trunc() as usize, i);
        }
        assert_eq!(linspace(-0.1, 0.1, 21)[10], 0.0);
    }

    #[test]
    fn relative_grid_matches_spec_ranges() {
        // pendubot v1 m1·r1 (the reference's grid): 0.12586063840706352 … 0.20976773067843923
        let g = Grid::Relative { min_rel: 0.75, max_rel: 1.25, n: 21 };
        let v = g.values(Some(0.5593806151425046 * 0.3)).unwrap();
        assert_eq!(v.len(), 21);
        assert!((v[0] - 0.12586063840706352).abs() < 1e-16 && (v[20] - 0.20976773067843923).abs() < 1e-16);
        assert_eq!(Grid::Relative { min_rel: 0.75, max_rel: 1.25, n: 20 }.values(Some(1.0)).unwrap().len(), 21);
        assert!(g.values(Some(0.0)).is_err());
    }
}
