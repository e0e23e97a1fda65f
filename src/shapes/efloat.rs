//! pbrt-v3's `EFloat` (core/efloat.h): an `f32` with a conservative interval `[low, high]`
//! containing the exact value of the computation that produced it. The sphere's ray
//! quadratic is solved with it so that `t` is rejected when it might be <= 0.
//!
//! The interval is held as `(-low, high)`. Rounding is symmetric, so the ends of a sum,
//! product or quotient are the same `f32` operations on those lanes with signs flipped, and
//! widening both ends outward (`next_float_down` of `low`, `next_float_up` of `high`) is one
//! `next_float_up` of each lane: on x86-64 the two ends are computed together in SSE lanes,
//! every bound bit for bit what pbrt-v3's scalar code gives.
//!
//! [`Enclosed`] is a cheaper first attempt at the same computation: the same central value
//! and a radius around it that the `EFloat` interval is known to lie within. Tests of the
//! ends that the radius settles need no ends; the sphere takes the others again with
//! `EFloat`.

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::geometry::MACHINE_EPSILON;

#[cfg(target_arch = "x86_64")]
use sse::Ends;

#[cfg(not(target_arch = "x86_64"))]
use portable::Ends;

#[derive(Clone, Copy, Debug)]
pub(crate) struct EFloat {
    pub v: f32,
    ends: Ends,
}

impl EFloat {
    /// A value with absolute error `err` (exact when `err` is 0).
    #[inline]
    pub fn new(v: f32, err: f32) -> EFloat {
        let exact = Ends::new(-v, v);
        EFloat {
            v,
            ends: if err == 0.0 {
                exact
            } else {
                (exact + Ends::new(err, err)).widened()
            },
        }
    }

    #[inline]
    pub fn exact(v: f32) -> EFloat {
        EFloat::new(v, 0.0)
    }

    #[inline]
    pub fn lower_bound(self) -> f32 {
        -self.ends.neg_low()
    }

    #[inline]
    pub fn upper_bound(self) -> f32 {
        self.ends.high()
    }
}

/// Equal values with equal intervals.
impl PartialEq for EFloat {
    fn eq(&self, o: &EFloat) -> bool {
        self.v == o.v
            && self.lower_bound() == o.lower_bound()
            && self.upper_bound() == o.upper_bound()
    }
}

impl Add for EFloat {
    type Output = EFloat;
    #[inline]
    fn add(self, o: EFloat) -> EFloat {
        EFloat {
            v: self.v + o.v,
            ends: (self.ends + o.ends).widened(),
        }
    }
}

impl Sub for EFloat {
    type Output = EFloat;
    #[inline]
    fn sub(self, o: EFloat) -> EFloat {
        // [low - o.high, high - o.low]
        EFloat {
            v: self.v - o.v,
            ends: (self.ends + o.ends.swapped()).widened(),
        }
    }
}

impl Mul for EFloat {
    type Output = EFloat;
    #[inline]
    fn mul(self, o: EFloat) -> EFloat {
        EFloat {
            v: self.v * o.v,
            ends: self.ends.products(o.ends).widened(),
        }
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
        if o.lower_bound() < 0.0 && o.upper_bound() > 0.0 {
            return EFloat {
                v,
                ends: Ends::new(f32::INFINITY, f32::INFINITY),
            };
        }
        EFloat {
            v,
            ends: self.ends.quotients(o.ends).widened(),
        }
    }
}

impl Neg for EFloat {
    type Output = EFloat;
    #[inline]
    fn neg(self) -> EFloat {
        EFloat {
            v: -self.v,
            ends: self.ends.swapped(),
        }
    }
}

/// The arithmetic the sphere's quadratic is written in: [`EFloat`], or plain `f32` for the
/// central values alone, which are the same in both.
pub(crate) trait Interval:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// A value with absolute error `err` (exact when `err` is 0).
    fn new(v: f32, err: f32) -> Self;
    /// The central value.
    fn value(self) -> f32;
}

impl Interval for EFloat {
    #[inline]
    fn new(v: f32, err: f32) -> EFloat {
        EFloat::new(v, err)
    }

    #[inline]
    fn value(self) -> f32 {
        self.v
    }
}

impl Interval for f32 {
    #[inline]
    fn new(v: f32, _err: f32) -> f32 {
        v
    }

    #[inline]
    fn value(self) -> f32 {
        self
    }
}

/// The tests pbrt-v3 makes of `EFloat` interval ends, answered `None` where a cheaper stand-in
/// for the interval cannot tell.
pub(crate) trait Decides: Copy {
    /// The central value.
    fn central(self) -> f32;
    /// Whether the interval's lower end is above `x`.
    fn lower_above(self, x: f32) -> Option<bool>;
    /// Whether the interval's upper end is above `x`.
    fn upper_above(self, x: f32) -> Option<bool>;
    /// Whether this interval's lower end is above `o`'s.
    fn lower_above_lower(self, o: Self) -> Option<bool>;
}

impl Decides for EFloat {
    #[inline]
    fn central(self) -> f32 {
        self.v
    }

    #[inline]
    fn lower_above(self, x: f32) -> Option<bool> {
        Some(self.lower_bound() > x)
    }

    #[inline]
    fn upper_above(self, x: f32) -> Option<bool> {
        Some(self.upper_bound() > x)
    }

    #[inline]
    fn lower_above_lower(self, o: EFloat) -> Option<bool> {
        Some(self.lower_bound() > o.lower_bound())
    }
}

/// The central value of an [`EFloat`] computation, and a radius `r` such that the interval
/// the computation gives lies in `[v - r, v + r]`. While `r` is finite, the interval also
/// contains `v`: its ends are then finite, and the same monotone operations as `v`'s on ends
/// that enclose the operands' central values, rounded outward. An infinite or NaN `r` (a
/// divisor not clear of zero, or an overflow on the way, where `EFloat`'s ends may be NaN)
/// decides nothing.
///
/// The radius of a result comes from its operands' radii. An `EFloat` end is an operation
/// on the operands' ends, rounded to nearest and then moved one ulp outward; the central
/// value is the same operation on the central values, rounded. Together these move a result
/// at most `3.0001 u |x| + 2^-146` from the exact operation's `x` (`u` = 2^-24; the
/// absolute term for subnormals). So if the operands' ends lie within `reach` of the exact
/// operation on their central values, the result's lie within
/// `reach (1 + 4.0001 u) + 4.0001 u m + 2^-146` of its `v`, `m` bounding the operands' and
/// the result's magnitudes as the operation needs. [`Enclosed::widened`] gives that with
/// `SLACK` (64 `u`) for `4.0001 u`, which also covers the rounding of the radius's own
/// arithmetic and lets a few operations be folded into one (each adding `4.0001 u` of
/// relative slack), and `TINY` for `2^-146` and its multiples.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Enclosed {
    pub v: f32,
    r: f32,
}

impl Enclosed {
    /// The relative slack of a radius.
    pub const SLACK: f32 = 1.0 / (1u32 << 18) as f32;
    /// The absolute slack of a radius: a normal `f32`, far above the subnormal range.
    pub const TINY: f32 = 1e-30;

    /// `v` with a radius for ends within `reach` of the exact result, `magnitude` bounding
    /// the magnitudes involved.
    #[inline(always)]
    pub fn widened(v: f32, reach: f32, magnitude: f32) -> Enclosed {
        Enclosed {
            v,
            r: reach * (1.0 + Enclosed::SLACK) + magnitude * Enclosed::SLACK + Enclosed::TINY,
        }
    }

    /// `EFloat::new(v, err)`.
    #[inline(always)]
    pub fn new(v: f32, err: f32) -> Enclosed {
        Enclosed::widened(v, err, v.abs() + err)
    }

    /// The radius: the interval's ends are within it of `v`.
    #[inline(always)]
    pub fn radius(self) -> f32 {
        self.r
    }

    /// `EFloat`'s `a / b`. With `|b| > r_b` the divisor's interval keeps clear of zero, and
    /// a corner `x / y` of the intervals is within `(r_a + |a / b| r_b) / (|b| - r_b)` of
    /// `a / b`. Otherwise the radius is infinite, as `EFloat`'s interval may be.
    #[inline(always)]
    pub fn quotient(a: Enclosed, b: Enclosed) -> Enclosed {
        let v = a.v / b.v;
        let abs_b = b.v.abs();
        if abs_b > b.r {
            // (`v` is the exact quotient rounded, so `2 |v| + TINY` bounds that)
            let quotient_bound = 2.0 * v.abs() + Enclosed::TINY;
            let reach = (a.r + quotient_bound * b.r) / (abs_b - b.r);
            Enclosed::widened(v, reach, quotient_bound)
        } else {
            Enclosed {
                v,
                r: f32::INFINITY,
            }
        }
    }
}

impl Decides for Enclosed {
    #[inline(always)]
    fn central(self) -> f32 {
        self.v
    }

    /// The lower end is at least `v - r` and at most `v`. (`v - x > r` as computed implies
    /// it exactly: a rounded difference exceeds the `f32` `r` only if the exact one does.)
    #[inline(always)]
    fn lower_above(self, x: f32) -> Option<bool> {
        if !self.r.is_finite() {
            None
        } else if self.v - x > self.r {
            Some(true)
        } else if self.v <= x {
            Some(false)
        } else {
            None
        }
    }

    /// The upper end is at most `v + r` and at least `v`.
    #[inline(always)]
    fn upper_above(self, x: f32) -> Option<bool> {
        if !self.r.is_finite() {
            None
        } else if self.v > x {
            Some(true)
        } else if x - self.v > self.r {
            Some(false)
        } else {
            None
        }
    }

    /// `self`'s lower end is at least `v - r`, `o`'s at most `o.v`, and the other way round.
    #[inline(always)]
    fn lower_above_lower(self, o: Enclosed) -> Option<bool> {
        if !(self.r.is_finite() && o.r.is_finite()) {
            None
        } else if self.v - o.v > self.r {
            Some(true)
        } else if o.v - self.v > o.r {
            Some(false)
        } else {
            None
        }
    }
}

/// pbrt-v3's `Quadratic` up to the order of the roots: `(q / a, c / q)`, `None` when the
/// discriminant (of the central values, in `f64`) is negative.
#[inline(always)]
pub(crate) fn unordered_roots<T: Interval>(a: T, b: T, c: T) -> Option<(T, T)> {
    let (av, bv, cv) = (a.value(), b.value(), c.value());
    let discrim = f64::from(bv) * f64::from(bv) - 4.0 * f64::from(av) * f64::from(cv);
    if discrim < 0.0 {
        return None;
    }
    let root_discrim = discrim.sqrt();
    let float_root_discrim = T::new(
        root_discrim as f32,
        (f64::from(MACHINE_EPSILON) * root_discrim) as f32,
    );
    // Numerically stable form of the roots
    let minus_half = T::new(-0.5, 0.0);
    let q = if bv < 0.0 {
        minus_half * (b - float_root_discrim)
    } else {
        minus_half * (b + float_root_discrim)
    };
    Some((q / a, c / q))
}

/// Roots `(t0, t1)` of `a t^2 + b t + c` with their error intervals, `t0` the one with the
/// smaller lower bound; `None` when the discriminant is negative (pbrt-v3 `Quadratic`).
#[inline]
pub(crate) fn quadratic(a: EFloat, b: EFloat, c: EFloat) -> Option<(EFloat, EFloat)> {
    let (t0, t1) = unordered_roots(a, b, c)?;
    if t0.lower_bound() > t1.lower_bound() {
        Some((t1, t0))
    } else {
        Some((t0, t1))
    }
}

#[cfg(target_arch = "x86_64")]
mod sse {
    //! The interval's two ends in the low lanes of an SSE register.
    //!
    //! SAFETY (every `unsafe` block here): SSE2 is part of x86-64, so every CPU running this
    //! has it.

    use std::arch::x86_64::{
        __m128, _mm_add_ps, _mm_cvtss_f32, _mm_div_ps, _mm_max_ps, _mm_movehl_ps, _mm_movelh_ps,
        _mm_mul_ps, _mm_set1_ps, _mm_setr_ps, _mm_shuffle_ps, _mm_xor_ps,
    };
    use std::ops::Add;

    use crate::geometry::next_float_up_lanes;

    /// `(-low, high)` in lanes 0 and 1; lanes 2 and 3 are not read.
    #[derive(Clone, Copy, Debug)]
    pub(super) struct Ends(__m128);

    impl Ends {
        #[inline(always)]
        pub fn new(neg_low: f32, high: f32) -> Ends {
            Ends(unsafe { _mm_setr_ps(neg_low, high, 0.0, 0.0) })
        }

        #[inline(always)]
        pub fn neg_low(self) -> f32 {
            unsafe { _mm_cvtss_f32(self.0) }
        }

        #[inline(always)]
        pub fn high(self) -> f32 {
            unsafe { _mm_cvtss_f32(_mm_shuffle_ps::<0b01>(self.0, self.0)) }
        }

        /// `(high, -low)`: the ends of the negated interval.
        #[inline(always)]
        pub fn swapped(self) -> Ends {
            Ends(unsafe { _mm_shuffle_ps::<0b00_01>(self.0, self.0) })
        }

        /// Each lane moved to the next `f32` above it.
        #[inline(always)]
        pub fn widened(self) -> Ends {
            Ends(next_float_up_lanes(self.0.into()).into())
        }

        /// The ends of the product of the intervals, before widening.
        #[inline(always)]
        pub fn products(self, o: Ends) -> Ends {
            Ends(unsafe { extremes(_mm_mul_ps(self.corners(), o.ends_twice())) })
        }

        /// The ends of the quotient of the intervals (`o` not straddling zero), before
        /// widening.
        #[inline(always)]
        pub fn quotients(self, o: Ends) -> Ends {
            Ends(unsafe { extremes(_mm_div_ps(self.corners(), o.ends_twice())) })
        }

        /// `(-low, -low, high, high)`.
        #[inline(always)]
        fn corners(self) -> __m128 {
            unsafe { _mm_shuffle_ps::<0b01_01_00_00>(self.0, self.0) }
        }

        /// `(-low, high, -low, high)`.
        #[inline(always)]
        fn ends_twice(self) -> __m128 {
            unsafe { _mm_shuffle_ps::<0b01_00_01_00>(self.0, self.0) }
        }
    }

    /// Given the four corner products (or quotients) of two intervals' signed ends,
    /// `(low low, -(low high), -(high low), high high)`, the `(-min, max)` of the true ones.
    #[inline(always)]
    unsafe fn extremes(p: __m128) -> __m128 {
        let sign = _mm_set1_ps(-0.0);
        let t = _mm_xor_ps(p, _mm_setr_ps(0.0, -0.0, -0.0, 0.0));
        let neg_t = _mm_xor_ps(t, sign);
        // (max(-t0, -t2), max(-t1, -t3), max(t0, t2), max(t1, t3))
        let m = _mm_max_ps(_mm_movelh_ps(neg_t, t), _mm_movehl_ps(t, neg_t));
        // lanes 0 and 2: the maxima of -t and of t
        let m = _mm_max_ps(m, _mm_shuffle_ps::<0b10_11_00_01>(m, m));
        _mm_shuffle_ps::<0b10_00_10_00>(m, m)
    }

    impl Add for Ends {
        type Output = Ends;
        #[inline(always)]
        fn add(self, o: Ends) -> Ends {
            Ends(unsafe { _mm_add_ps(self.0, o.0) })
        }
    }
}

#[cfg(any(test, not(target_arch = "x86_64")))]
mod portable {
    //! The interval's two ends as plain `f32`s.

    use std::ops::Add;

    use crate::geometry::next_float_up;

    #[derive(Clone, Copy, Debug)]
    pub(super) struct Ends {
        neg_low: f32,
        high: f32,
    }

    impl Ends {
        #[inline]
        pub fn new(neg_low: f32, high: f32) -> Ends {
            Ends { neg_low, high }
        }

        #[inline]
        pub fn neg_low(self) -> f32 {
            self.neg_low
        }

        #[inline]
        pub fn high(self) -> f32 {
            self.high
        }

        #[inline]
        pub fn swapped(self) -> Ends {
            Ends::new(self.high, self.neg_low)
        }

        #[inline]
        pub fn widened(self) -> Ends {
            Ends::new(next_float_up(self.neg_low), next_float_up(self.high))
        }

        #[inline]
        pub fn products(self, o: Ends) -> Ends {
            let (lo, hi, o_lo, o_hi) = (-self.neg_low, self.high, -o.neg_low, o.high);
            extremes([lo * o_lo, hi * o_lo, lo * o_hi, hi * o_hi])
        }

        #[inline]
        pub fn quotients(self, o: Ends) -> Ends {
            let (lo, hi, o_lo, o_hi) = (-self.neg_low, self.high, -o.neg_low, o.high);
            extremes([lo / o_lo, hi / o_lo, lo / o_hi, hi / o_hi])
        }
    }

    #[inline]
    fn extremes(p: [f32; 4]) -> Ends {
        let lo = p[0].min(p[1]).min(p[2].min(p[3]));
        let hi = p[0].max(p[1]).max(p[2].max(p[3]));
        Ends::new(-lo, hi)
    }

    impl Add for Ends {
        type Output = Ends;
        #[inline]
        fn add(self, o: Ends) -> Ends {
            Ends::new(self.neg_low + o.neg_low, self.high + o.high)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{next_float_down, next_float_up, FLOAT_EDGES};
    use crate::rng::Rng;

    /// pbrt-v3's scalar `EFloat` interval arithmetic, which the lanes must reproduce.
    #[derive(Clone, Copy, Debug)]
    struct Reference {
        low: f32,
        high: f32,
    }

    impl Reference {
        fn new(v: f32, err: f32) -> Reference {
            if err == 0.0 {
                Reference { low: v, high: v }
            } else {
                Reference {
                    low: next_float_down(v - err),
                    high: next_float_up(v + err),
                }
            }
        }

        fn widened(lo: f32, hi: f32) -> Reference {
            Reference {
                low: next_float_down(lo),
                high: next_float_up(hi),
            }
        }

        fn add(self, o: Reference) -> Reference {
            Reference::widened(self.low + o.low, self.high + o.high)
        }

        fn sub(self, o: Reference) -> Reference {
            Reference::widened(self.low - o.high, self.high - o.low)
        }

        fn mul(self, o: Reference) -> Reference {
            let p = [
                self.low * o.low,
                self.high * o.low,
                self.low * o.high,
                self.high * o.high,
            ];
            Reference::widened(
                p[0].min(p[1]).min(p[2].min(p[3])),
                p[0].max(p[1]).max(p[2].max(p[3])),
            )
        }

        fn div(self, o: Reference) -> Reference {
            if o.low < 0.0 && o.high > 0.0 {
                return Reference {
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
            Reference::widened(
                q[0].min(q[1]).min(q[2].min(q[3])),
                q[0].max(q[1]).max(q[2].max(q[3])),
            )
        }
    }

    /// Values with an error: zeros of both signs, exact values, tiny and huge magnitudes.
    fn random_value(rng: &mut Rng) -> (f32, f32) {
        let v = match rng.uniform_u32_below(8) {
            0 => 0.0,
            1 => -0.0,
            2 => 1.0,
            _ => {
                let magnitude = 10f32.powf(rng.uniform_f32() * 60.0 - 30.0);
                if rng.uniform_f32() < 0.5 {
                    -magnitude
                } else {
                    magnitude
                }
            }
        };
        let err = match rng.uniform_u32_below(3) {
            0 => 0.0,
            1 => v.abs() * 1e-6,
            _ => 10f32.powf(rng.uniform_f32() * 60.0 - 30.0),
        };
        (v, err)
    }

    fn same(e: EFloat, r: Reference) -> bool {
        e.lower_bound().to_bits() == r.low.to_bits()
            && e.upper_bound().to_bits() == r.high.to_bits()
    }

    macro_rules! ends_match_the_scalar_arithmetic {
        ($name:ident, $ends:ty) => {
            #[test]
            fn $name() {
                type E = $ends;
                let from = |r: Reference| E::new(-r.low, r.high);
                let agrees = |e: E, r: Reference| {
                    (-e.neg_low()).to_bits() == r.low.to_bits()
                        && e.high().to_bits() == r.high.to_bits()
                };
                let mut rng = Rng::with_sequence(11);
                for _ in 0..200_000 {
                    let (va, ea) = random_value(&mut rng);
                    let (vb, eb) = random_value(&mut rng);
                    let (a, b) = (Reference::new(va, ea), Reference::new(vb, eb));
                    let (na, nb) = (from(a), from(b));
                    let widened_new = (E::new(-va, va) + E::new(ea, ea)).widened();
                    assert!(ea == 0.0 || agrees(widened_new, a), "new {va} {ea}");
                    assert!(agrees((na + nb).widened(), a.add(b)), "{a:?} + {b:?}");
                    assert!(
                        agrees((na + nb.swapped()).widened(), a.sub(b)),
                        "{a:?} - {b:?}"
                    );
                    assert!(agrees(na.products(nb).widened(), a.mul(b)), "{a:?} * {b:?}");
                    if !(b.low < 0.0 && b.high > 0.0) {
                        assert!(
                            agrees(na.quotients(nb).widened(), a.div(b)),
                            "{a:?} / {b:?}"
                        );
                    }
                }
                // Widening at the edges
                for x in FLOAT_EDGES {
                    let w = E::new(x, x).widened();
                    assert_eq!(w.neg_low().to_bits(), next_float_up(x).to_bits(), "{x}");
                    assert_eq!(w.high().to_bits(), next_float_up(x).to_bits(), "{x}");
                }
            }
        };
    }

    #[cfg(target_arch = "x86_64")]
    ends_match_the_scalar_arithmetic!(sse_ends_match_the_scalar_arithmetic, sse::Ends);
    ends_match_the_scalar_arithmetic!(portable_ends_match_the_scalar_arithmetic, portable::Ends);

    /// The operators on [`EFloat`] give pbrt-v3's intervals, the sphere's expressions included.
    #[test]
    fn operators_match_the_scalar_arithmetic() {
        let mut rng = Rng::with_sequence(5);
        for _ in 0..50_000 {
            let (va, ea) = random_value(&mut rng);
            let (vb, eb) = random_value(&mut rng);
            let (a, b) = (EFloat::new(va, ea), EFloat::new(vb, eb));
            let (ra, rb) = (Reference::new(va, ea), Reference::new(vb, eb));
            assert!(same(a, ra) && same(b, rb));
            assert!(same(a + b, ra.add(rb)));
            assert!(same(a - b, ra.sub(rb)));
            assert!(same(a * b, ra.mul(rb)));
            assert!(same(a / b, ra.div(rb)));
            assert!(same(
                -a,
                Reference {
                    low: -ra.high,
                    high: -ra.low
                }
            ));
            assert!(same(2.0 * a, Reference::new(2.0, 0.0).mul(ra)));
            assert_eq!((a * b).v.to_bits(), (va * vb).to_bits());
        }
    }

    /// `Enclosed::new` and `Enclosed::quotient` take in `EFloat`'s intervals, which contain
    /// their central values, over the whole range of magnitudes.
    #[test]
    fn enclosed_operations_take_in_the_intervals() {
        let within = |e: EFloat, n: Enclosed| {
            let (lo, hi, v) = (
                f64::from(e.lower_bound()),
                f64::from(e.upper_bound()),
                f64::from(e.v),
            );
            let r = f64::from(n.radius());
            if !r.is_finite() {
                // Nothing is claimed but the central value
                return e.v.to_bits() == n.v.to_bits() || (e.v.is_nan() && n.v.is_nan());
            }
            e.v.to_bits() == n.v.to_bits() && lo <= v && v <= hi && lo >= v - r && hi <= v + r
        };
        let mut rng = Rng::with_sequence(9);
        let mut finite_quotients = 0;
        for _ in 0..200_000 {
            let (va, ea) = random_value(&mut rng);
            let (vb, eb) = random_value(&mut rng);
            let (a, b) = (EFloat::new(va, ea), EFloat::new(vb, eb));
            let (na, nb) = (Enclosed::new(va, ea), Enclosed::new(vb, eb));
            assert!(within(a, na), "new({va}, {ea})");
            let q = Enclosed::quotient(na, nb);
            assert!(within(a / b, q), "{a:?} / {b:?}: {q:?}");
            finite_quotients += usize::from(q.radius().is_finite());
        }
        assert!(finite_quotients > 100_000, "{finite_quotients}");
    }

    /// An `Enclosed` without a finite radius decides nothing: `EFloat`'s quotient by an
    /// interval that touches zero may have NaN ends.
    #[test]
    fn an_unbounded_enclosure_decides_nothing() {
        let one = Enclosed::new(1.0, 0.0);
        for divisor in [Enclosed::new(0.0, 1.0), Enclosed::new(1e-3, 1.0)] {
            let q = Enclosed::quotient(one, divisor);
            assert!(!q.radius().is_finite());
            for x in [-1e30, -1.0, 0.0, 1.0, 1e30] {
                assert_eq!(q.lower_above(x), None);
                assert_eq!(q.upper_above(x), None);
            }
            assert_eq!(q.lower_above_lower(one), None);
            assert_eq!(one.lower_above_lower(q), None);
        }
        // A bounded one decides what its radius settles
        assert_eq!(one.lower_above(0.5), Some(true));
        assert_eq!(one.upper_above(2.0), Some(false));
        assert_eq!(one.lower_above(1.0), Some(false));
        assert_eq!(one.upper_above(1.0), None);
    }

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
