//! pbrt-v3's `EFloat` (core/efloat.h): an `f32` with a conservative interval `[low, high]`
//! containing the exact value of the computation that produced it. The sphere's ray
//! quadratic is solved with it so that `t` is rejected when it might be <= 0.

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::geometry::{next_float_down, next_float_up, MACHINE_EPSILON};

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct EFloat {
    pub v: f32,
    low: f32,
    high: f32,
}

impl EFloat {
    /// A value with absolute error `err` (exact when `err` is 0).
    #[inline]
    pub fn new(v: f32, err: f32) -> EFloat {
        if err == 0.0 {
            EFloat { v, low: v, high: v }
        } else {
            EFloat {
                v,
                low: next_float_down(v - err),
                high: next_float_up(v + err),
            }
        }
    }

    #[inline]
    pub fn exact(v: f32) -> EFloat {
        EFloat::new(v, 0.0)
    }

    #[inline]
    pub fn lower_bound(self) -> f32 {
        self.low
    }

    #[inline]
    pub fn upper_bound(self) -> f32 {
        self.high
    }

    #[inline]
    fn from_interval(v: f32, lo: f32, hi: f32) -> EFloat {
        EFloat {
            v,
            low: next_float_down(lo),
            high: next_float_up(hi),
        }
    }
}

impl Add for EFloat {
    type Output = EFloat;
    #[inline]
    fn add(self, o: EFloat) -> EFloat {
        EFloat::from_interval(self.v + o.v, self.low + o.low, self.high + o.high)
    }
}

impl Sub for EFloat {
    type Output = EFloat;
    #[inline]
    fn sub(self, o: EFloat) -> EFloat {
        EFloat::from_interval(self.v - o.v, self.low - o.high, self.high - o.low)
    }
}

impl Mul for EFloat {
    type Output = EFloat;
    #[inline]
    fn mul(self, o: EFloat) -> EFloat {
        let p = [
            self.low * o.low,
            self.high * o.low,
            self.low * o.high,
            self.high * o.high,
        ];
        let lo = p[0].min(p[1]).min(p[2].min(p[3]));
        let hi = p[0].max(p[1]).max(p[2].max(p[3]));
        EFloat::from_interval(self.v * o.v, lo, hi)
    }
}

impl Mul<EFloat> for f32 {
    type Output = EFloat;
    #[inline]
    fn mul(self, o: EFloat) -> EFloat {
        EFloat::exact(self) * o
    }
}

impl Div for EFloat {
    type Output = EFloat;
    #[inline]
    fn div(self, o: EFloat) -> EFloat {
        let v = self.v / o.v;
        // The interval is unbounded when the divisor's interval straddles zero
        if o.low < 0.0 && o.high > 0.0 {
            return EFloat {
                v,
                low: f32::NEG_INFINITY,
                high: f32::INFINITY,
            };
        }
        let q = [
            self.low / o.low,
            self.high / o.low,
            self.low / o.high,
            self.high / o.high,
        ];
        let lo = q[0].min(q[1]).min(q[2].min(q[3]));
        let hi = q[0].max(q[1]).max(q[2].max(q[3]));
        EFloat::from_interval(v, lo, hi)
    }
}

impl Neg for EFloat {
    type Output = EFloat;
    #[inline]
    fn neg(self) -> EFloat {
        EFloat {
            v: -self.v,
            low: -self.high,
            high: -self.low,
        }
    }
}

/// Roots `(t0, t1)` of `a t^2 + b t + c` with their error intervals, `t0` the one with the
/// smaller lower bound; `None` when the discriminant is negative (pbrt-v3 `Quadratic`).
#[inline]
pub(crate) fn quadratic(a: EFloat, b: EFloat, c: EFloat) -> Option<(EFloat, EFloat)> {
    // The discriminant in double precision
    let discrim = b.v as f64 * b.v as f64 - 4.0 * a.v as f64 * c.v as f64;
    if discrim < 0.0 {
        return None;
    }
    let root_discrim = discrim.sqrt();
    let float_root_discrim = EFloat::new(
        root_discrim as f32,
        (MACHINE_EPSILON as f64 * root_discrim) as f32,
    );
    // Numerically stable form of the roots
    let q = if b.v < 0.0 {
        -0.5 * (b - float_root_discrim)
    } else {
        -0.5 * (b + float_root_discrim)
    };
    let t0 = q / a;
    let t1 = c / q;
    if t0.lower_bound() > t1.lower_bound() {
        Some((t1, t0))
    } else {
        Some((t0, t1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_contain_exact_results() {
        let a = EFloat::new(0.1, 1e-7);
        let b = EFloat::new(3.0, 0.0);
        let p = a * b;
        assert!(p.lower_bound() <= 0.3 && p.upper_bound() >= 0.3);
        let s = a - b;
        assert!(s.lower_bound() <= -2.9 && s.upper_bound() >= -2.9);
        let d = b / a;
        assert!(d.lower_bound() <= 30.0 && d.upper_bound() >= 30.0);
        let straddle = EFloat::new(0.0, 1.0);
        assert_eq!((b / straddle).upper_bound(), f32::INFINITY);
    }

    #[test]
    fn quadratic_roots() {
        // (t - 1)(t - 3) = t^2 - 4t + 3
        let (t0, t1) =
            quadratic(EFloat::exact(1.0), EFloat::exact(-4.0), EFloat::exact(3.0)).unwrap();
        assert!(t0.lower_bound() <= 1.0 && t0.upper_bound() >= 1.0);
        assert!(t1.lower_bound() <= 3.0 && t1.upper_bound() >= 3.0);
        assert!(quadratic(EFloat::exact(1.0), EFloat::exact(0.0), EFloat::exact(1.0)).is_none());
    }
}
