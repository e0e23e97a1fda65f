//! pbrt-v3's `EFloat` (core/efloat.h): an `f32` with a conservative interval `[low, high]`
//! containing the exact value of the computation that produced it. The sphere's ray
//! quadratic is solved with it so that `t` is rejected when it might be <= 0.
//!
//! The interval is held as `(-low, high)`. Rounding is symmetric, so the ends of a sum,
//! product or quotient are the same `f32` operations on those lanes with signs flipped, and
//! widening both ends outward (`next_float_down` of `low`, `next_float_up` of `high`) is one
//! `next_float_up` of each lane: on x86-64 the two ends are computed together in SSE lanes,
//! every bound bit for bit what pbrt-v3's scalar code gives.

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
