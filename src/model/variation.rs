//! Model-parameter variations of the `model` criterion, applied as the reference does.

use crate::model::{ModelParams, PARAM_KEYS};

/// Names that can be varied: every model key, plus the products `m1r1`, `m2r2`.
pub fn is_variable(name: &str) -> bool {
    PARAM_KEYS.contains(&name) || name == "m1r1" || name == "m2r2"
}

/// Nominal value of a variable (`m1·r1`, `m2·r2` for the products).
pub fn nominal(p: &ModelParams, name: &str) -> Option<f64> {
    match name {
        "m1r1" => Some(p.m1 * p.r1),
        "m2r2" => Some(p.m2 * p.r2),
        _ => PARAM_KEYS.iter().position(|k| *k == name).map(|i| p.values()[i]),
    }
}

/// `p` with `name` set to `value`. The products are applied through `r`: `r1 = value/m1`,
/// `r2 = value/m2` (`m` and `I` unchanged); `m2` changes only `m2`.
pub fn vary(p: &ModelParams, name: &str, value: f64) -> Option<ModelParams> {
    let mut q = *p;
    let field: &mut f64 = match name {
        "m1r1" => {
            q.r1 = value / p.m1;
            return Some(q);
        }
        "m2r2" => {
            q.r2 = value / p.m2;
            return Some(q);
        }
        "m1" => &mut q.m1,
        "m2" => &mut q.m2,
        "l1" => &mut q.l1,
        "l2" => &mut q.l2,
        "r1" => &mut q.r1,
        "r2" => &mut q.r2,
        "I1" => &mut q.I1,
        "I2" => &mut q.I2,
        "b1" => &mut q.b1,
        "b2" => &mut q.b2,
        "cf1" => &mut q.cf1,
        "cf2" => &mut q.cf2,
        "Ir" => &mut q.Ir,
        "gr" => &mut q.gr,
        "g" => &mut q.g,
        "tl1" => &mut q.tl1,
        "tl2" => &mut q.tl2,
        _ => return None,
    };
    *field = value;
    Some(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_go_through_r() {
        let p = ModelParams {
            m1: 0.5,
            m2: 0.6,
            l1: 0.2,
            l2: 0.3,
            r1: 0.2,
            r2: 0.25,
            I1: 0.03,
            I2: 0.05,
            b1: 0.0,
            b2: 0.0,
            cf1: 0.0,
            cf2: 0.0,
            Ir: 0.0,
            gr: 6.0,
            g: 9.81,
            tl1: 6.0,
            tl2: 6.0,
        };
        let q = vary(&p, "m2r2", 0.3).unwrap();
        assert_eq!((q.m2, q.r2, q.I2), (0.6, 0.3 / 0.6, 0.05));
        assert_eq!(vary(&p, "m2", 0.7).unwrap().r2, 0.25);
        assert_eq!(vary(&p, "cf1", -0.2).unwrap().cf1, -0.2);
        assert_eq!(nominal(&p, "m1r1"), Some(0.5 * 0.2));
        assert!(vary(&p, "mass", 1.0).is_none() && !is_variable("mass") && is_variable("Ir"));
    }
}
