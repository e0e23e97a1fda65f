//! pbrt-v3's random number generator: O'Neill's PCG32 (XSH-RR output, 64-bit LCG state).
//!
//! Every sampler draws from this generator, e.g. `Sampler "random" "integer pixelsamples" [4]`
//! or the stratified sampler's jitter, and the Halton sampler's digit permutations come from a
//! default-constructed [`Rng`]. The arithmetic is pbrt-v3's bit for bit, so a given sequence
//! index yields exactly the numbers pbrt-v3 yields.

/// The largest `f32` below one (`0x1.fffffep-1`); pbrt-v3 clamps `[0,1)` samples to it.
pub const ONE_MINUS_EPSILON: f32 = f32::from_bits(0x3f7f_ffff);

/// `v.min(ONE_MINUS_EPSILON)`, bit for bit for every `v` (NaN gives `ONE_MINUS_EPSILON`), as
/// the one `minss` instruction `f32::min` does not compile to (it also orders NaN operands).
#[must_use]
#[inline(always)]
pub fn below_one(v: f32) -> f32 {
    if v < ONE_MINUS_EPSILON {
        v
    } else {
        ONE_MINUS_EPSILON
    }
}

/// PCG32's initial state when no sequence is chosen.
const PCG32_DEFAULT_STATE: u64 = 0x853c_49e6_748f_ea9b;
/// PCG32's default stream increment.
const PCG32_DEFAULT_STREAM: u64 = 0xda3e_39cb_94b9_5bdb;
/// The LCG multiplier.
const PCG32_MULT: u64 = 0x5851_f42d_4c95_7f2d;

/// How many draws ahead [`JUMPS`] reaches.
const JUMP_TABLE: usize = 256;

/// For `n` in `0..=JUMP_TABLE`: `(mult^n, 1 + mult + ... + mult^(n-1))`, so that the state `n`
/// draws ahead of `state` is `mult^n * state + inc * sum`, for any stream `inc`.
static JUMPS: [(u64, u64); JUMP_TABLE + 1] = {
    let mut table = [(1u64, 0u64); JUMP_TABLE + 1];
    let mut n = 1;
    while n <= JUMP_TABLE {
        let (mult, sum) = table[n - 1];
        table[n] = (
            mult.wrapping_mul(PCG32_MULT),
            sum.wrapping_mul(PCG32_MULT).wrapping_add(1),
        );
        n += 1;
    }
    table
};

/// Bounds up to which [`remainder`] needs no division.
const FAST_REMAINDER_BOUNDS: usize = 1024;

/// At `b - 1` for `b` in `1..=FAST_REMAINDER_BOUNDS`: `ceil(2^64 / b)` (0 for `b = 1`, as it
/// wraps), the constant of Lemire, Kaser and Kurz's remainder by multiplication ("Faster
/// Remainder by Direct Computation", 2019), exact for every 32-bit dividend and divisor.
static REMAINDER_CONSTANTS: [u64; FAST_REMAINDER_BOUNDS] = {
    let mut table = [0u64; FAST_REMAINDER_BOUNDS];
    let mut i = 0;
    while i < FAST_REMAINDER_BOUNDS {
        table[i] = (u64::MAX / (i as u64 + 1)).wrapping_add(1);
        i += 1;
    }
    table
};

/// `r % b`, panicking for `b = 0` as `%` does: for the small bounds that samplers' shuffles
/// draw below, two multiplications instead of a division, which takes several times longer.
#[inline(always)]
fn remainder(r: u32, b: u32) -> u32 {
    // (b = 0 wraps to an index past the table, and divides)
    match REMAINDER_CONSTANTS.get((b as usize).wrapping_sub(1)) {
        Some(&c) => ((u128::from(c.wrapping_mul(u64::from(r))) * u128::from(b)) >> 64) as u32,
        None => r % b,
    }
}

/// PCG32's XSH-RR output for the state `old` (drawn before the step from it).
#[inline(always)]
fn output(old: u64) -> u32 {
    let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
    let rot = (old >> 59) as u32;
    xorshifted.rotate_right(rot)
}

/// pbrt-v3's `RNG`: a PCG32 generator with a selectable stream (sequence index).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    state: u64,
    inc: u64,
}

impl Default for Rng {
    fn default() -> Self {
        Self::new()
    }
}

impl Rng {
    /// The generator in pbrt-v3's default state (`RNG()`).
    #[must_use]
    pub const fn new() -> Self {
        Rng {
            state: PCG32_DEFAULT_STATE,
            inc: PCG32_DEFAULT_STREAM,
        }
    }

    /// A generator started on sequence `seq`, as pbrt-v3's `RNG(seq)`.
    #[must_use]
    pub fn with_sequence(seq: u64) -> Self {
        let mut rng = Self::new();
        rng.set_sequence(seq);
        rng
    }

    /// Restarts the generator on sequence `seq` (pbrt-v3 `RNG::SetSequence`).
    pub fn set_sequence(&mut self, seq: u64) {
        self.state = 0;
        self.inc = (seq << 1) | 1;
        self.uniform_u32();
        self.state = self.state.wrapping_add(PCG32_DEFAULT_STATE);
        self.uniform_u32();
    }

    /// The next 32 uniformly distributed bits.
    pub fn uniform_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(PCG32_MULT).wrapping_add(self.inc);
        output(old)
    }

    /// The state `n` draws ahead (`n` at most `JUMP_TABLE`), without a chain of steps.
    #[inline(always)]
    fn state_ahead(&self, n: usize) -> u64 {
        let (mult, sum) = JUMPS[n];
        mult.wrapping_mul(self.state)
            .wrapping_add(self.inc.wrapping_mul(sum))
    }

    /// A uniform integer in `[0, b)` without modulo bias, drawing as pbrt-v3 does
    /// (rejection below `2^32 mod b`).
    ///
    /// # Panics
    /// If `b` is zero.
    pub fn uniform_u32_below(&mut self, b: u32) -> u32 {
        loop {
            let r = self.uniform_u32();
            // The threshold 2^32 mod b is below b, so it needs computing only for r < b
            if r >= b || r >= remainder(b.wrapping_neg(), b) {
                return remainder(r, b);
            }
        }
    }

    /// Draws exactly what [`Rng::uniform_u32_below`] draws for `b` (at least 1), without
    /// computing the result: for a value nothing reads.
    pub fn skip_u32_below(&mut self, b: u32) {
        loop {
            let r = self.uniform_u32();
            // Accepted when r >= 2^32 mod b, which is below b
            if r >= b || r >= remainder(b.wrapping_neg(), b) {
                return;
            }
        }
    }

    /// Draws exactly what `uniform_u32_below(count)`, `uniform_u32_below(count - 1)`, ...,
    /// `uniform_u32_below(1)` draw, one after the other (a shuffle's draws), without computing
    /// the results. A draw can be rejected only if its 32 bits are below its bound; when none
    /// of the `count` draws ahead is, each is accepted at once, and the state the check
    /// stepped to is the generator's; otherwise it steps through them again, rejections
    /// included.
    pub fn skip_u32_below_descending(&mut self, count: usize) {
        let mut ahead = self.clone();
        let mut maybe_rejected = false;
        for i in 0..count {
            maybe_rejected |= ahead.uniform_u32() < (count - i) as u32;
        }
        if !maybe_rejected {
            *self = ahead;
            return;
        }
        for i in 0..count {
            self.skip_u32_below((count - i) as u32);
        }
    }

    /// A uniform `f32` in `[0, 1)`: `min(ONE_MINUS_EPSILON, u * 2^-32)`.
    pub fn uniform_f32(&mut self) -> f32 {
        // The u32 is rounded to f32 first, as in C++'s `uint32_t * float`.
        below_one(self.uniform_u32() as f32 * f32::from_bits(0x2f80_0000))
    }

    /// Skips `delta` outputs forward (or backward, if negative): up to `JUMP_TABLE` forward in
    /// one step from the table, otherwise in O(log |delta|).
    pub fn advance(&mut self, delta: i64) {
        if (0..=JUMP_TABLE as i64).contains(&delta) {
            self.state = self.state_ahead(delta as usize);
            return;
        }
        let mut cur_mult = PCG32_MULT;
        let mut cur_plus = self.inc;
        let mut acc_mult = 1u64;
        let mut acc_plus = 0u64;
        let mut delta = delta as u64;
        while delta > 0 {
            if delta & 1 != 0 {
                acc_mult = acc_mult.wrapping_mul(cur_mult);
                acc_plus = acc_plus.wrapping_mul(cur_mult).wrapping_add(cur_plus);
            }
            cur_plus = cur_mult.wrapping_add(1).wrapping_mul(cur_plus);
            cur_mult = cur_mult.wrapping_mul(cur_mult);
            delta /= 2;
        }
        self.state = acc_mult.wrapping_mul(self.state).wrapping_add(acc_plus);
    }
}

/// Mixes pbrt-rs's `--seed` into a pbrt-v3 sequence index.
///
/// Seed 0 returns `seq` unchanged so that pbrt-v3's streams are reproduced exactly; any other
/// seed XORs in a SplitMix64 hash of it, which keeps distinct `seq` values distinct.
#[must_use]
pub fn mix_seed(seq: u64, seed: u64) -> u64 {
    if seed == 0 {
        seq
    } else {
        seq ^ splitmix64(seed)
    }
}

/// SplitMix64's finaliser: a cheap bijective 64-bit hash.
#[must_use]
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[should_panic]
    fn a_draw_below_zero_panics() {
        Rng::new().uniform_u32_below(0);
    }

    #[test]
    fn remainder_by_multiplication_is_the_remainder() {
        let mut rng = Rng::with_sequence(7);
        let bounds = (1..=FAST_REMAINDER_BOUNDS as u32 + 2).chain([4096, 1 << 31, u32::MAX]);
        for b in bounds {
            let mut dividends = vec![0, 1, b - 1, b, b.wrapping_neg(), u32::MAX, u32::MAX - 1];
            dividends.extend((1..=8).map(|k| b.wrapping_mul(k).wrapping_sub(1)));
            dividends.extend((0..200).map(|_| rng.uniform_u32()));
            for r in dividends {
                assert_eq!(remainder(r, b), r % b, "{r} % {b}");
            }
        }
    }

    /// An independent, deliberately literal PCG32 (O'Neill's `pcg32_random_r`), used to check
    /// the optimised one above.
    struct Reference {
        state: u64,
        inc: u64,
    }

    impl Reference {
        fn next(&mut self) -> u32 {
            let old = self.state;
            self.state = old.wrapping_mul(6364136223846793005).wrapping_add(self.inc);
            let xorshifted = ((old >> 18) ^ old) >> 27;
            let xorshifted = xorshifted as u32;
            let rot = (old >> 59) as u32;
            let neg = (!rot).wrapping_add(1) & 31;
            (xorshifted >> rot) | (xorshifted << neg)
        }
        fn seeded(initstate: u64, initseq: u64) -> Self {
            // pcg32_srandom_r: state 0, inc = 2*seq+1, step, add initstate, step.
            let mut r = Reference {
                state: 0,
                inc: (initseq << 1) | 1,
            };
            r.next();
            r.state = r.state.wrapping_add(initstate);
            r.next();
            r
        }
    }

    /// `below_one` is `f32::min` with `ONE_MINUS_EPSILON`, bit for bit: on the float edges,
    /// NaN, both zeros, the values next to one, and a sweep of bit patterns.
    #[test]
    fn below_one_is_min_bit_for_bit() {
        let near_one = [0x3f7f_fffe, 0x3f7f_ffff, 0x3f80_0000, 0x3f80_0001].map(f32::from_bits);
        let sweep = (0..=u32::MAX).step_by(4093).map(f32::from_bits);
        let specials = [
            f32::NAN,
            -f32::NAN,
            0.0,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        let mut n = 0;
        for v in sweep.chain(near_one).chain(specials) {
            let want = v.min(ONE_MINUS_EPSILON);
            assert_eq!(
                below_one(v).to_bits(),
                want.to_bits(),
                "{v:e} ({:#x})",
                v.to_bits()
            );
            n += 1;
        }
        assert!(n > 1_000_000);
    }

    #[test]
    fn constants_match_pbrt() {
        assert_eq!(PCG32_MULT, 6364136223846793005);
        assert_eq!(ONE_MINUS_EPSILON, 1.0 - f32::EPSILON / 2.0);
        const { assert!(ONE_MINUS_EPSILON < 1.0) };
        assert_eq!(f32::from_bits(0x2f80_0000), 2f32.powi(-32));
    }

    #[test]
    fn default_state_first_outputs() {
        // First output by hand: old = 0x853c49e6748fea9b; the output is
        // ((old >> 18) ^ old) >> 27 truncated to 32 bits, rotated right by old >> 59 = 16.
        let old: u64 = 0x853c49e6748fea9b;
        let xs = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        assert_eq!(rot, 16);
        let mut rng = Rng::new();
        assert_eq!(rng.uniform_u32(), xs.rotate_right(16));
        let mut reference = Reference {
            state: PCG32_DEFAULT_STATE,
            inc: PCG32_DEFAULT_STREAM,
        };
        let mut rng = Rng::new();
        for _ in 0..1000 {
            assert_eq!(rng.uniform_u32(), reference.next());
        }
    }

    #[test]
    fn pcg_reference_vector() {
        // pcg32-global demo: pcg32_srandom_r(&rng, 42u, 54u) prints 0xa15c02b7 0x7b47f409
        // 0xba1d3330 0x83d2f293 0xbfa4784b 0xcbed606e as its first outputs.
        let mut r = Reference::seeded(42, 54);
        let expected = [
            0xa15c02b7u32,
            0x7b47f409,
            0xba1d3330,
            0x83d2f293,
            0xbfa4784b,
            0xcbed606e,
        ];
        for e in expected {
            assert_eq!(r.next(), e);
        }
    }

    #[test]
    fn set_sequence_matches_reference() {
        for seq in [0u64, 1, 2, 7, 123456789, u64::MAX >> 1] {
            let mut rng = Rng::with_sequence(seq);
            let mut reference = Reference::seeded(PCG32_DEFAULT_STATE, seq);
            for _ in 0..100 {
                assert_eq!(rng.uniform_u32(), reference.next(), "seq {seq}");
            }
            let mut again = Rng::new();
            again.set_sequence(seq);
            assert_eq!(again, Rng::with_sequence(seq));
        }
        assert_ne!(Rng::with_sequence(0), Rng::with_sequence(1));
    }

    #[test]
    fn below_is_in_range_and_uses_rejection() {
        let mut rng = Rng::with_sequence(3);
        for b in [1u32, 2, 3, 5, 7, 100, 1 << 31, u32::MAX] {
            for _ in 0..200 {
                assert!(rng.uniform_u32_below(b) < b);
            }
        }
        // b = 1 still draws exactly one number (pbrt's Shuffle relies on that).
        let mut a = Rng::with_sequence(9);
        let mut c = a.clone();
        a.uniform_u32_below(1);
        c.uniform_u32();
        assert_eq!(a, c);
        // Threshold for 3 is 2^32 mod 3 = 1, so only r = 0 is rejected.
        assert_eq!(3u32.wrapping_neg() % 3, 1);
    }

    #[test]
    fn uniform_f32_range() {
        let mut rng = Rng::new();
        for _ in 0..10000 {
            let u = rng.uniform_f32();
            assert!((0.0..1.0).contains(&u));
        }
    }

    #[test]
    fn skip_below_draws_what_uniform_below_draws() {
        // 3e9 rejects about 30% of draws, so rejections are exercised
        for b in [1u32, 2, 3, 7, 1000, 3_000_000_000, u32::MAX] {
            for seq in 0..200 {
                let mut a = Rng::with_sequence(seq);
                let mut c = a.clone();
                a.uniform_u32_below(b);
                c.skip_u32_below(b);
                assert_eq!(a, c, "b = {b}, sequence {seq}");
            }
        }
    }

    /// The skip of a shuffle's draws steps as the draws do: on ordinary sequences, and where a
    /// draw is rejected (a state of 0 gives the output 0, below `2^32 mod b` for `b = 3`), at
    /// the first draw, in the middle, at the last one, and in shuffles of up to 301 items.
    #[test]
    fn skip_below_descending_draws_what_a_shuffle_draws() {
        let shuffle_draws = |rng: &mut Rng, count: usize| {
            for i in 0..count {
                rng.uniform_u32_below((count - i) as u32);
            }
        };
        let mut starts: Vec<Rng> = (0..300).map(Rng::with_sequence).collect();
        // Starts whose draw `zero_at` has the output 0: rejected in a shuffle of
        // `zero_at + 3` items (bound 3), accepted in one of `zero_at + 1` (bound 1)
        for zero_at in [0, 2, 17, 298] {
            let mut rng = Rng {
                state: 0,
                inc: (7 << 1) | 1,
            };
            rng.advance(-(zero_at as i64));
            let mut at_zero = rng.clone();
            for _ in 0..zero_at {
                at_zero.uniform_u32();
            }
            assert_eq!(at_zero.uniform_u32(), 0);
            starts.push(rng);
        }
        for count in [0, 1, 2, 3, 5, 16, 18, 20, 255, 256, 257, 299, 301] {
            for start in &starts {
                let mut a = start.clone();
                let mut b = start.clone();
                shuffle_draws(&mut a, count);
                b.skip_u32_below_descending(count);
                assert_eq!(a, b, "count {count} from {start:?}");
            }
        }
        // The rejections cost draws past the count: the states 0 and then `inc` = 15 both
        // give the output 0
        let mut rng = Rng { state: 0, inc: 15 };
        let mut stepped = rng.clone();
        rng.skip_u32_below_descending(3);
        stepped.advance(5);
        assert_eq!(rng, stepped);
    }

    #[test]
    fn advance_equals_stepping() {
        for k in [0i64, 1, 2, 3, 17, 255, 256, 257, 1000] {
            let mut a = Rng::with_sequence(5);
            let mut b = a.clone();
            a.advance(k);
            for _ in 0..k {
                b.uniform_u32();
            }
            assert_eq!(a, b, "k = {k}");
        }
        let mut a = Rng::with_sequence(11);
        let start = a.clone();
        for _ in 0..37 {
            a.uniform_u32();
        }
        a.advance(-37);
        assert_eq!(a, start);
    }

    #[test]
    fn mix_seed_zero_is_identity() {
        assert_eq!(mix_seed(42, 0), 42);
        assert_ne!(mix_seed(42, 1), 42);
        assert_ne!(mix_seed(1, 5), mix_seed(2, 5));
    }
}
