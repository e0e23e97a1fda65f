//! pbrt-v3's low-discrepancy building blocks: radical inverses (plain and digit-permuted),
//! the prime tables, base-2 generator matrices (van der Corput, Sobol', Gray-code
//! enumeration), the max-min-distance matrices and the 1024-dimensional Sobol' sequence.
//!
//! They back the quasi-random samplers: `Sampler "halton"` (radical inverses in prime bases),
//! `Sampler "sobol"`, `Sampler "02sequence"` and `Sampler "maxmindist"`. Floating-point
//! results are computed in `f32` with the same operation order as pbrt-v3, so the sample
//! values are identical bit for bit.

use crate::rng::{below_one, Rng};
use glam::{IVec2, Vec2};
use std::sync::OnceLock;

/// How many primes (and Halton dimensions with digit permutations) pbrt-v3 tabulates.
pub const PRIME_TABLE_SIZE: usize = 1000;

/// How many bases [`radical_inverse`] supports (pbrt-v3's switch has 1024 cases).
pub const RADICAL_INVERSE_BASES: usize = 1024;

/// `2^-32` as an `f32`.
const INV_2_32: f32 = f32::from_bits(0x2f80_0000);

/// The first 1024 primes, computed at compile time by trial division.
const PRIMES: [u32; RADICAL_INVERSE_BASES] = {
    let mut primes = [0u32; RADICAL_INVERSE_BASES];
    let mut count = 0;
    let mut candidate = 2u32;
    while count < RADICAL_INVERSE_BASES {
        let mut is_prime = true;
        let mut k = 0;
        while k < count {
            let p = primes[k];
            if p * p > candidate {
                break;
            }
            if candidate % p == 0 {
                is_prime = false;
                break;
            }
            k += 1;
        }
        if is_prime {
            primes[count] = candidate;
            count += 1;
        }
        candidate += 1;
    }
    primes
};

/// `PRIME_SUMS[i]` is the sum of the first `i` primes: the offset of base `i`'s digit
/// permutation in the array from [`compute_radical_inverse_permutations`].
const PRIME_SUMS: [u32; PRIME_TABLE_SIZE] = {
    let mut sums = [0u32; PRIME_TABLE_SIZE];
    let mut i = 1;
    while i < PRIME_TABLE_SIZE {
        sums[i] = sums[i - 1] + PRIMES[i - 1];
        i += 1;
    }
    sums
};

/// The `i`th prime (`prime(0) == 2`), for `i < 1024`.
///
/// # Panics
/// If `i >= 1024`.
#[must_use]
pub fn prime(i: usize) -> u32 {
    PRIMES[i]
}

/// The sum of the first `i` primes (`prime_sum(0) == 0`), for `i < 1000` as pbrt-v3's
/// `PrimeSums` table.
///
/// # Panics
/// If `i >= 1000`.
#[must_use]
pub fn prime_sum(i: usize) -> u32 {
    PRIME_SUMS[i]
}

/// Reverses the bits of a 32-bit word.
#[must_use]
pub fn reverse_bits32(n: u32) -> u32 {
    n.reverse_bits()
}

/// Reverses the bits of a 64-bit word.
#[must_use]
pub fn reverse_bits64(n: u64) -> u64 {
    n.reverse_bits()
}

/// The radical inverse of `a` in base `prime(base_index)`: its digits mirrored about the
/// radix point, clamped below one.
///
/// Base 2 reverses the bits and scales in `f64` before rounding to `f32`, as pbrt-v3 does.
///
/// # Panics
/// If `base_index >= 1024` (pbrt-v3 reports a fatal error there).
#[must_use]
pub fn radical_inverse(base_index: usize, a: u64) -> f32 {
    if base_index == 0 {
        return (a.reverse_bits() as f64 * f64::from_bits(0x3bf0_0000_0000_0000)) as f32;
    }
    assert!(
        base_index < RADICAL_INVERSE_BASES,
        "radical inverse base index {base_index} is >= 1024"
    );
    with_const_base!(
        base_index,
        radical_inverse_in_base,
        (a),
        radical_inverse_in_base_dyn(u64::from(PRIMES[base_index]), a)
    )
}

/// Expands to a `match` calling `$f::<BASE>($args)` with the prime of `$index` as a constant for
/// the first 128 bases (so the digit division compiles to a multiply, as pbrt-v3's
/// per-base specializations do), and to `$fallback` beyond.
macro_rules! with_const_base {
    ($index:expr, $f:ident, $args:tt, $fallback:expr) => {
        with_const_base!(@arms $index, $f, $args, $fallback, [0 => 2, 1 => 3, 2 => 5, 3 => 7, 4 => 11, 5 => 13, 6 => 17, 7 => 19, 8 => 23, 9 => 29, 10 => 31, 11 => 37, 12 => 41, 13 => 43, 14 => 47, 15 => 53, 16 => 59, 17 => 61, 18 => 67, 19 => 71, 20 => 73, 21 => 79, 22 => 83, 23 => 89, 24 => 97, 25 => 101, 26 => 103, 27 => 107, 28 => 109, 29 => 113, 30 => 127, 31 => 131, 32 => 137, 33 => 139, 34 => 149, 35 => 151, 36 => 157, 37 => 163, 38 => 167, 39 => 173, 40 => 179, 41 => 181, 42 => 191, 43 => 193, 44 => 197, 45 => 199, 46 => 211, 47 => 223, 48 => 227, 49 => 229, 50 => 233, 51 => 239, 52 => 241, 53 => 251, 54 => 257, 55 => 263, 56 => 269, 57 => 271, 58 => 277, 59 => 281, 60 => 283, 61 => 293, 62 => 307, 63 => 311, 64 => 313, 65 => 317, 66 => 331, 67 => 337, 68 => 347, 69 => 349, 70 => 353, 71 => 359, 72 => 367, 73 => 373, 74 => 379, 75 => 383, 76 => 389, 77 => 397, 78 => 401, 79 => 409, 80 => 419, 81 => 421, 82 => 431, 83 => 433, 84 => 439, 85 => 443, 86 => 449, 87 => 457, 88 => 461, 89 => 463, 90 => 467, 91 => 479, 92 => 487, 93 => 491, 94 => 499, 95 => 503, 96 => 509, 97 => 521, 98 => 523, 99 => 541, 100 => 547, 101 => 557, 102 => 563, 103 => 569, 104 => 571, 105 => 577, 106 => 587, 107 => 593, 108 => 599, 109 => 601, 110 => 607, 111 => 613, 112 => 617, 113 => 619, 114 => 631, 115 => 641, 116 => 643, 117 => 647, 118 => 653, 119 => 659, 120 => 661, 121 => 673, 122 => 677, 123 => 683, 124 => 691, 125 => 701, 126 => 709, 127 => 719])
    };
    (@arms $index:expr, $f:ident, $args:tt, $fallback:expr, [$($i:literal => $p:literal),*]) => {
        match $index {
            $($i => $f::<$p> $args,)*
            _ => $fallback,
        }
    };
}
use with_const_base;

#[inline(always)]
fn radical_inverse_in_base<const BASE: u64>(a: u64) -> f32 {
    radical_inverse_in_base_dyn(BASE, a)
}

#[inline(always)]
fn radical_inverse_in_base_dyn(base: u64, a: u64) -> f32 {
    let inv_base = 1.0f32 / base as f32;
    let mut reversed_digits = 0u64;
    let mut inv_base_n = 1.0f32;
    let mut a = a;
    while a != 0 {
        let next = a / base;
        let digit = a - next * base;
        reversed_digits = reversed_digits * base + digit;
        inv_base_n *= inv_base;
        a = next;
    }
    below_one(reversed_digits as f32 * inv_base_n)
}

/// The radical inverse of `a` in base `prime(base_index)` with every digit (including the
/// infinite tail of zeros) mapped through `perm`, a permutation of `0..base`.
///
/// # Panics
/// If `base_index >= 1024` or `perm` is shorter than the base.
#[must_use]
pub fn scrambled_radical_inverse(base_index: usize, a: u64, perm: &[u16]) -> f32 {
    with_const_base!(
        base_index,
        scrambled_radical_inverse_in_base,
        (a, perm),
        scrambled_radical_inverse_in_base_dyn(u64::from(PRIMES[base_index]), a, perm)
    )
}

#[inline(always)]
fn scrambled_radical_inverse_in_base<const BASE: u64>(a: u64, perm: &[u16]) -> f32 {
    scrambled_radical_inverse_in_base_dyn(BASE, a, perm)
}

#[inline(always)]
fn scrambled_radical_inverse_in_base_dyn(base: u64, a: u64, perm: &[u16]) -> f32 {
    let inv_base = 1.0f32 / base as f32;
    let mut reversed_digits = 0u64;
    let mut inv_base_n = 1.0f32;
    let mut a = a;
    while a != 0 {
        let next = a / base;
        let digit = a - next * base;
        debug_assert!(u64::from(perm[digit as usize]) < base);
        reversed_digits = reversed_digits
            .wrapping_mul(base)
            .wrapping_add(u64::from(perm[digit as usize]));
        inv_base_n *= inv_base;
        a = next;
    }
    // The tail of permuted zero digits sums to perm[0] / (base - 1).
    let tail = inv_base * f32::from(perm[0]) / (1.0 - inv_base);
    below_one(inv_base_n * (reversed_digits as f32 + tail))
}

/// How many bases, from the first, [`DigitPairs`] tabulates.
pub const PAIRED_BASES: usize = 16;

/// Most digits a `u64` has in base 3 or more.
const MAX_DIGITS: usize = 41;

/// [`scrambled_radical_inverse`] and [`radical_inverse`] two digits at a time for the first
/// [`PAIRED_BASES`] bases but base 2, with the same values bit for bit: each base's permuted
/// digit pairs, and the powers of the inverse base as the digit loop multiplies them up,
/// which take that chain of multiplies off the critical path.
#[derive(Debug)]
pub struct DigitPairs {
    /// For base `b` at `offsets[i]`: `b * b` entries, entry `hi * b + lo` holding
    /// `perm[lo] * b + perm[hi]` (`lo` the less significant digit, reversed first).
    pairs: Vec<u16>,
    offsets: [usize; PAIRED_BASES],
    /// `powers[i][n]`: `1.0` multiplied by `1 / b` `n` times in `f32`.
    powers: [[f32; MAX_DIGITS + 1]; PAIRED_BASES],
    /// `(1 / b) * perm[0] / (1 - 1 / b)`: the value of the infinite tail of zero digits.
    tails: [f32; PAIRED_BASES],
}

impl DigitPairs {
    /// The tables of the permutations `perms` (as from
    /// [`compute_radical_inverse_permutations`]).
    #[must_use]
    pub fn new(perms: &[u16]) -> DigitPairs {
        let mut pairs = Vec::new();
        let mut offsets = [0; PAIRED_BASES];
        let mut powers = [[0.0; MAX_DIGITS + 1]; PAIRED_BASES];
        let mut tails = [0.0; PAIRED_BASES];
        for i in 0..PAIRED_BASES {
            let b = PRIMES[i] as usize;
            let perm = &perms[PRIME_SUMS[i] as usize..][..b];
            offsets[i] = pairs.len();
            pairs.extend((0..b * b).map(|p| perm[p % b] * b as u16 + perm[p / b]));
            let inv_base = 1.0f32 / b as f32;
            let mut power = 1.0f32;
            for slot in &mut powers[i] {
                *slot = power;
                power *= inv_base;
            }
            tails[i] = inv_base * f32::from(perm[0]) / (1.0 - inv_base);
        }
        DigitPairs {
            pairs,
            offsets,
            powers,
            tails,
        }
    }

    /// [`scrambled_radical_inverse`]`(base_index, a, perm)`, where `perm` must be the
    /// permutation these tables were made from.
    #[must_use]
    #[inline]
    pub fn scrambled_radical_inverse(&self, base_index: usize, a: u64, perm: &[u16]) -> f32 {
        with_paired_base!(
            base_index,
            scrambled,
            (self, base_index, a, perm),
            scrambled_radical_inverse(base_index, a, perm)
        )
    }

    /// [`radical_inverse`]`(1, a)`: base 3, without the dispatch on the base.
    #[must_use]
    #[inline]
    pub fn radical_inverse_base_3(&self, a: u64) -> f32 {
        plain::<3>(self, 1, a)
    }

    /// [`radical_inverse`]`(base_index, a)`.
    #[must_use]
    #[inline]
    pub fn radical_inverse(&self, base_index: usize, a: u64) -> f32 {
        with_paired_base!(
            base_index,
            plain,
            (self, base_index, a),
            radical_inverse(base_index, a)
        )
    }
}

/// `$f::<BASE>$args` for the bases [`DigitPairs`] tabulates, else `$fallback`.
macro_rules! with_paired_base {
    ($index:expr, $f:ident, $args:tt, $fallback:expr) => {
        match $index {
            // Base 2 has up to 64 digits, more than the power tables hold; its plain radical
            // inverse is a bit reversal
            1 => $f::<3> $args,
            2 => $f::<5> $args,
            3 => $f::<7> $args,
            4 => $f::<11> $args,
            5 => $f::<13> $args,
            6 => $f::<17> $args,
            7 => $f::<19> $args,
            8 => $f::<23> $args,
            9 => $f::<29> $args,
            10 => $f::<31> $args,
            11 => $f::<37> $args,
            12 => $f::<41> $args,
            13 => $f::<43> $args,
            14 => $f::<47> $args,
            15 => $f::<53> $args,
            _ => $fallback,
        }
    };
}
use with_paired_base;

/// The digits of `a` in `BASE`, mapped by `digit` and reversed, two at a time with `pair`
/// (which maps `hi * BASE + lo` to the mapped `lo * BASE + hi`), and how many digits `a` has.
#[inline(always)]
fn reversed_digits<const BASE: u64>(
    a: u64,
    pair: impl Fn(u64) -> u64,
    digit: impl Fn(u64) -> u64,
) -> (u64, usize) {
    let (mut reversed, mut digits, mut a) = (0u64, 0usize, a);
    while a >= BASE {
        let next = a / (BASE * BASE);
        let p = a - next * (BASE * BASE);
        reversed = reversed.wrapping_mul(BASE * BASE).wrapping_add(pair(p));
        digits += 2;
        a = next;
    }
    if a != 0 {
        reversed = reversed.wrapping_mul(BASE).wrapping_add(digit(a));
        digits += 1;
    }
    (reversed, digits)
}

#[inline(always)]
fn scrambled<const BASE: u64>(t: &DigitPairs, i: usize, a: u64, perm: &[u16]) -> f32 {
    let pairs = &t.pairs[t.offsets[i]..][..(BASE * BASE) as usize];
    let (reversed, digits) = reversed_digits::<BASE>(
        a,
        |p| u64::from(pairs[p as usize]),
        |d| u64::from(perm[d as usize]),
    );
    below_one(t.powers[i][digits] * (reversed as f32 + t.tails[i]))
}

#[inline(always)]
fn plain<const BASE: u64>(t: &DigitPairs, i: usize, a: u64) -> f32 {
    let (reversed, digits) = reversed_digits::<BASE>(a, |p| p % BASE * BASE + p / BASE, |d| d);
    below_one(reversed as f32 * t.powers[i][digits])
}

/// One random digit permutation per prime base for the first `bases` primes (at most 1000),
/// concatenated; the permutation for base index `i` starts at `prime_sum(i)`. Base `i`'s
/// permutation depends only on the ones before it, so fewer bases give a prefix of the
/// whole table.
///
/// pbrt-v3's Halton sampler calls this with a default-constructed [`Rng`] for all 1000.
#[must_use]
pub fn compute_radical_inverse_permutations(rng: &mut Rng, bases: usize) -> Vec<u16> {
    let bases = bases.min(PRIME_TABLE_SIZE);
    let total = PRIMES[..bases].iter().map(|&p| p as usize).sum();
    let mut perms = vec![0u16; total];
    let mut offset = 0;
    for &p in &PRIMES[..bases] {
        let p = p as usize;
        let perm = &mut perms[offset..offset + p];
        for (j, d) in perm.iter_mut().enumerate() {
            *d = j as u16;
        }
        shuffle(perm, p, 1, rng);
        offset += p;
    }
    perms
}

/// pbrt-v3's `Shuffle`: permutes `count` blocks of `n_dimensions` consecutive values.
///
/// Every block draws one number, even the last one (whose only choice is itself).
///
/// # Panics
/// If `samples` holds fewer than `count * n_dimensions` values.
pub fn shuffle<T>(samples: &mut [T], count: usize, n_dimensions: usize, rng: &mut Rng) {
    for i in 0..count {
        let other = i + rng.uniform_u32_below((count - i) as u32) as usize;
        for j in 0..n_dimensions {
            samples.swap(n_dimensions * i + j, n_dimensions * other + j);
        }
    }
}

/// Advances `rng` exactly as [`shuffle`] of `count` items does (any `n_dimensions`), without
/// moving anything.
pub fn skip_shuffle(count: usize, rng: &mut Rng) {
    rng.skip_u32_below_descending(count);
}

/// Advances `rng` exactly as [`van_der_corput`] (`two_d` false) or [`sobol_2d`] (`two_d`
/// true) with these counts does, without computing the samples.
pub fn skip_02_samples(
    n_samples_per_pixel_sample: usize,
    n_pixel_samples: usize,
    two_d: bool,
    rng: &mut Rng,
) {
    rng.uniform_u32();
    if two_d {
        rng.uniform_u32();
    }
    for _ in 0..n_pixel_samples {
        skip_shuffle(n_samples_per_pixel_sample, rng);
    }
    skip_shuffle(n_pixel_samples, rng);
}

/// The index whose first `n_digits` base-`base` digits, reversed, give `inverse`.
#[must_use]
pub fn inverse_radical_inverse(base: u64, inverse: u64, n_digits: u32) -> u64 {
    let mut inverse = inverse;
    let mut index = 0;
    for _ in 0..n_digits {
        let digit = inverse % base;
        inverse /= base;
        index = index * base + digit;
    }
    index
}

/// Multiplies the base-2 generator matrix `c` (one column per word) by the bits of `a`.
#[must_use]
pub fn multiply_generator(c: &[u32], a: u32) -> u32 {
    multiply_generator_bits(c, u64::from(a))
}

/// [`multiply_generator`] for a 64-bit index (as many columns as `a` has bits are read).
/// Column `i` is XORed in for each set bit `i` of `a`, lowest first, visiting only the set
/// bits.
#[inline]
fn multiply_generator_bits(c: &[u32], a: u64) -> u32 {
    let mut v = 0;
    let mut a = a;
    while a != 0 {
        v ^= c[a.trailing_zeros() as usize];
        a &= a - 1;
    }
    v
}

/// The `a`th point of the sequence generated by `c`, XOR-scrambled, as a float in `[0, 1]`
/// (no clamp, as in pbrt-v3: a word within 128 of `2^32` rounds to 1).
#[must_use]
pub fn sample_generator_matrix(c: &[u32], a: u32, scramble: u32) -> f32 {
    (multiply_generator(c, a) ^ scramble) as f32 * INV_2_32
}

/// The Gray code of `v`.
#[must_use]
pub fn gray_code(v: u32) -> u32 {
    (v >> 1) ^ v
}

/// Fills `p[..n]` with the first `n` points of the sequence generated by `c`, in Gray-code
/// order (one XOR per point).
pub fn gray_code_sample_1d(c: &[u32], n: u32, scramble: u32, p: &mut [f32]) {
    let mut v = scramble;
    for i in 0..n {
        p[i as usize] = v as f32 * INV_2_32;
        v ^= c[(i + 1).trailing_zeros() as usize];
    }
}

/// Two-dimensional [`gray_code_sample_1d`] with matrices `c0`, `c1`.
pub fn gray_code_sample_2d(c0: &[u32], c1: &[u32], n: u32, scramble: [u32; 2], p: &mut [Vec2]) {
    let mut v = scramble;
    for i in 0..n {
        p[i as usize] = Vec2::new(v[0] as f32 * INV_2_32, v[1] as f32 * INV_2_32);
        let bit = (i + 1).trailing_zeros() as usize;
        v[0] ^= c0[bit];
        v[1] ^= c1[bit];
    }
}

/// The van der Corput generator matrix (bit reversal).
pub const C_VAN_DER_CORPUT: [u32; 32] = {
    let mut c = [0u32; 32];
    let mut i = 0;
    while i < 32 {
        c[i] = 1 << (31 - i);
        i += 1;
    }
    c
};

/// The generator matrix of the second Sobol' dimension.
pub const C_SOBOL_1: [u32; 32] = {
    let mut c = [0u32; 32];
    c[0] = 1 << 31;
    let mut i = 1;
    while i < 32 {
        c[i] = c[i - 1] ^ (c[i - 1] >> 1);
        i += 1;
    }
    c
};

/// Scrambled van der Corput points for `n_pixel_samples` pixel samples of
/// `n_samples_per_pixel_sample` values each, shuffled within and across pixel samples.
pub fn van_der_corput(
    n_samples_per_pixel_sample: usize,
    n_pixel_samples: usize,
    samples: &mut [f32],
    rng: &mut Rng,
) {
    let scramble = rng.uniform_u32();
    let total = n_samples_per_pixel_sample * n_pixel_samples;
    gray_code_sample_1d(&C_VAN_DER_CORPUT, total as u32, scramble, samples);
    // Randomly shuffle 1D sample points
    for i in 0..n_pixel_samples {
        let start = i * n_samples_per_pixel_sample;
        shuffle(&mut samples[start..], n_samples_per_pixel_sample, 1, rng);
    }
    shuffle(samples, n_pixel_samples, n_samples_per_pixel_sample, rng);
}

/// Scrambled (0,2)-sequence points, arranged and shuffled as [`van_der_corput`].
pub fn sobol_2d(
    n_samples_per_pixel_sample: usize,
    n_pixel_samples: usize,
    samples: &mut [Vec2],
    rng: &mut Rng,
) {
    let sx = rng.uniform_u32();
    let sy = rng.uniform_u32();
    let total = n_samples_per_pixel_sample * n_pixel_samples;
    gray_code_sample_2d(
        &C_VAN_DER_CORPUT,
        &C_SOBOL_1,
        total as u32,
        [sx, sy],
        samples,
    );
    for i in 0..n_pixel_samples {
        let start = i * n_samples_per_pixel_sample;
        shuffle(&mut samples[start..], n_samples_per_pixel_sample, 1, rng);
    }
    shuffle(samples, n_pixel_samples, n_samples_per_pixel_sample, rng);
}

/// Generator matrices with maximised minimum distance (Grünschloß & Keller), one per
/// power-of-two sample count `2^0 ..= 2^16`, bit-reversed columns.
pub const C_MAX_MIN_DIST: [[u32; 32]; 17] = {
    const fn pad(head: &[u32]) -> [u32; 32] {
        let mut c = [0u32; 32];
        let mut i = 0;
        while i < head.len() {
            c[i] = head[i];
            i += 1;
        }
        c
    }
    let mut one = [0u32; 32];
    one[31] = 0x8000_0000;
    [
        [0; 32],
        one,
        pad(&[0xc0000000, 0x80000000]),
        pad(&[0xa0000000, 0x40000000, 0x80000000]),
        pad(&[0xc0000000, 0x50000000, 0x20000000, 0x30000000]),
        pad(&[0x88000000, 0x58000000, 0x20000000, 0x40000000, 0x80000000]),
        pad(&[
            0xe0000000, 0x60000000, 0x28000000, 0x10000000, 0x18000000, 0x04000000,
        ]),
        pad(&[
            0x82000000, 0x44000000, 0x2c000000, 0x10000000, 0x20000000, 0x40000000, 0x80000000,
        ]),
        pad(&[
            0x80000000, 0x70000000, 0x30000000, 0x14000000, 0x08000000, 0x0c000000, 0x02000000,
            0x01000000,
        ]),
        pad(&[
            0xc0000000, 0x41000000, 0x22000000, 0x16000000, 0x08000000, 0x10000000, 0x20000000,
            0x40800000, 0x80000000,
        ]),
        pad(&[
            0x80000000, 0x40000000, 0x20000000, 0x18000000, 0x08000000, 0x1c000000, 0x1e000000,
            0x03000000, 0x00800000, 0x00400000,
        ]),
        pad(&[
            0x80000000, 0x60400000, 0x20800000, 0x11000000, 0x0b000000, 0x04000000, 0x08000000,
            0x10000000, 0x20000000, 0x40000000, 0x00200000,
        ]),
        pad(&[
            0x80000000, 0x40000000, 0x20000000, 0x1c000000, 0x0c000000, 0x05000000, 0x02000000,
            0x03000000, 0x00800000, 0x00400000, 0x00200000, 0x00100000,
        ]),
        pad(&[
            0x80000000, 0x40000000, 0x30200000, 0x10400000, 0x08800000, 0x05800000, 0x02000000,
            0x04000000, 0x08000000, 0x10000000, 0x20000000, 0x00100000, 0x00080000,
        ]),
        pad(&[
            0x80000000, 0x40000000, 0x20000000, 0x10000000, 0x0e000000, 0x06000000, 0x02800000,
            0x01000000, 0x01800000, 0x00400000, 0x00200000, 0x00100000, 0x00080000, 0x00040000,
        ]),
        pad(&[
            0x80000000, 0x40000000, 0x20000000, 0x18100000, 0x08200000, 0x04400000, 0x02c00000,
            0x01000000, 0x02000000, 0x04000000, 0x08000000, 0x10000000, 0x00080000, 0x00040000,
            0x00020000,
        ]),
        pad(&[
            0x80000000, 0x40000000, 0x20000000, 0x10000000, 0x08000000, 0x07000000, 0x03000000,
            0x01400000, 0x00800000, 0x00c00000, 0x00200000, 0x00100000, 0x00080000, 0x00040000,
            0x00020000, 0x00010000,
        ]),
    ]
};

/// How many Sobol' dimensions are tabulated (as in pbrt-v3).
pub const NUM_SOBOL_DIMENSIONS: usize = 1024;
/// Columns per Sobol' generator matrix (as in pbrt-v3).
pub const SOBOL_MATRIX_SIZE: usize = 52;

/// Joe & Kuo's direction numbers for the first 1024 dimensions.
const SOBOL_DIRECTION_NUMBERS: &str = include_str!("data/sobol_direction_numbers.txt");

/// pbrt-v3's `SobolMatrices32`: `NUM_SOBOL_DIMENSIONS * SOBOL_MATRIX_SIZE` columns, dimension
/// after dimension; column `i` is the top 32 bits of the 52-bit direction number `v_i`.
///
/// Built once from Joe & Kuo's direction numbers with the standard recurrence (the same
/// construction pbrt-v3's table was generated with; the tests compare entries with it).
#[must_use]
pub fn sobol_matrices_32() -> &'static [u32] {
    static MATRICES: OnceLock<Vec<u32>> = OnceLock::new();
    MATRICES.get_or_init(build_sobol_matrices_32)
}

fn build_sobol_matrices_32() -> Vec<u32> {
    const BITS: usize = SOBOL_MATRIX_SIZE;
    let mut out = Vec::with_capacity(NUM_SOBOL_DIMENSIONS * BITS);
    let lines = SOBOL_DIRECTION_NUMBERS
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    for (dim, line) in lines.enumerate().take(NUM_SOBOL_DIMENSIONS) {
        let nums: Vec<u64> = line
            .split_whitespace()
            .map(|t| t.parse().expect("malformed Sobol' direction number"))
            .collect();
        let mut v = [0u64; BITS];
        if dim == 0 {
            for (i, vi) in v.iter_mut().enumerate() {
                *vi = 1 << (BITS - 1 - i);
            }
        } else {
            let s = nums[0] as usize;
            let a = nums[1];
            for i in 0..s.min(BITS) {
                v[i] = nums[2 + i] << (BITS - 1 - i);
            }
            for i in s..BITS {
                let mut x = v[i - s] ^ (v[i - s] >> s);
                for k in 1..s {
                    if (a >> (s - 1 - k)) & 1 != 0 {
                        x ^= v[i - k];
                    }
                }
                v[i] = x;
            }
        }
        out.extend(v.iter().map(|&x| (x >> (BITS - 32)) as u32));
    }
    assert_eq!(out.len(), NUM_SOBOL_DIMENSIONS * BITS);
    out
}

/// Dimension `dimension` of the `index`th Sobol' point, XOR-scrambled, in `[0, 1]` (as in
/// pbrt-v3 there is no clamp below one).
///
/// # Panics
/// If `dimension >= 1024`.
#[must_use]
pub fn sobol_sample(index: u64, dimension: usize, scramble: u32) -> f32 {
    assert!(dimension < NUM_SOBOL_DIMENSIONS);
    (scramble ^ sobol_matrix_product(dimension, index)) as f32 * INV_2_32
}

/// Finds, for a `2^m x 2^m` pixel grid, the Sobol' index of the `frame`th sample whose first
/// two dimensions fall in a given pixel (pbrt-v3's `SobolIntervalToIndex`).
///
/// The answer is unique (each block of `2^2m` consecutive points of the first two Sobol'
/// dimensions puts one point in every cell), so instead of pbrt-v3's precomputed tables this
/// solves the same linear system over GF(2) once, at construction.
#[derive(Clone, Debug)]
pub struct SobolIntervalToIndex {
    m: u32,
    /// `inverse[k]`: the low `2m` index bits that move the sample into cell bit `k` only.
    inverse: Vec<u64>,
}

impl SobolIntervalToIndex {
    /// Precomputes the solve for a `2^log2_resolution` grid (`log2_resolution <= 16`; larger
    /// values are clamped to 16).
    #[must_use]
    pub fn new(log2_resolution: u32) -> Self {
        let m = log2_resolution.min(16);
        let n = 2 * m as usize;
        let mut inverse = vec![0u64; n];
        // Gauss-Jordan elimination on the columns g(e_c), tracking which index bits built them.
        let mut cols: Vec<(u64, u64)> = (0..n)
            .map(|c| (Self::cell_bits(m, 1 << c), 1 << c))
            .collect();
        for row in (0..n).rev() {
            let bit = 1u64 << row;
            let pivot = (n - 1 - row..n)
                .find(|&c| cols[c].0 & bit != 0)
                .expect("Sobol' pixel system is singular");
            cols.swap(n - 1 - row, pivot);
            let (pv, pc) = cols[n - 1 - row];
            for (c, col) in cols.iter_mut().enumerate() {
                if c != n - 1 - row && col.0 & bit != 0 {
                    col.0 ^= pv;
                    col.1 ^= pc;
                }
            }
        }
        for &(value, combo) in &cols {
            inverse[value.trailing_zeros() as usize] = combo;
        }
        SobolIntervalToIndex { m, inverse }
    }

    /// The cell of the first two Sobol' dimensions of `index`: `(x << m) | y` with `m` bits each.
    fn cell_bits(m: u32, index: u64) -> u64 {
        if m == 0 {
            return 0;
        }
        let x = sobol_matrix_product(0, index);
        let y = sobol_matrix_product(1, index);
        (u64::from(x >> (32 - m)) << m) | u64::from(y >> (32 - m))
    }

    /// The Sobol' index of the `frame`th sample in pixel `p` (relative to the sample bounds).
    #[must_use]
    pub fn index(&self, frame: u64, p: IVec2) -> u64 {
        let m = self.m;
        if m == 0 {
            return 0;
        }
        let base = frame << (2 * m);
        let target = ((p.x as u32 as u64) << m) | (p.y as u32 as u64);
        let mut rhs = (target ^ Self::cell_bits(m, base)) & ((1u64 << (2 * m)) - 1);
        let mut low = 0u64;
        while rhs != 0 {
            let k = rhs.trailing_zeros() as usize;
            low ^= self.inverse[k];
            rhs &= rhs - 1;
        }
        base ^ low
    }
}

/// The raw 32-bit product of Sobol' matrix `dimension` with the bits of `index`.
fn sobol_matrix_product(dimension: usize, index: u64) -> u32 {
    multiply_generator_bits(&sobol_matrices_32()[dimension * SOBOL_MATRIX_SIZE..], index)
}

/// One-off form of [`SobolIntervalToIndex::index`] (pbrt-v3's free function); samplers keep
/// a [`SobolIntervalToIndex`] instead.
#[must_use]
pub fn sobol_interval_to_index(log2_resolution: u32, frame: u64, p: IVec2) -> u64 {
    SobolIntervalToIndex::new(log2_resolution).index(frame, p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paired tables give the digit loop's value bit for bit: small and random indices,
    /// powers of the base and their neighbours (where the digit count changes), the largest
    /// index, and bases past the tables.
    #[test]
    fn digit_pairs_match_the_digit_loop() {
        let perms =
            compute_radical_inverse_permutations(&mut Rng::with_sequence(3), PRIME_TABLE_SIZE);
        let pairs = DigitPairs::new(&perms);
        let mut rng = Rng::with_sequence(11);
        for i in 0..PAIRED_BASES + 3 {
            let perm = &perms[prime_sum(i) as usize..];
            let plain = |a| (radical_inverse(i, a), pairs.radical_inverse(i, a));
            let b = u64::from(prime(i));
            let mut indices: Vec<u64> = (0..3000).collect();
            indices.extend(
                (0..3000).map(|_| u64::from(rng.uniform_u32()) << (rng.uniform_u32() % 33)),
            );
            let mut power = b;
            while let Some(next) = power.checked_mul(b) {
                indices.extend([power - 1, power, power + 1]);
                power = next;
            }
            indices.push(u64::MAX);
            for a in indices {
                let expected = scrambled_radical_inverse(i, a, perm);
                let got = pairs.scrambled_radical_inverse(i, a, perm);
                assert_eq!(got.to_bits(), expected.to_bits(), "base {b}, index {a}");
                let (expected, got) = plain(a);
                assert_eq!(
                    got.to_bits(),
                    expected.to_bits(),
                    "plain, base {b}, index {a}"
                );
            }
        }
    }

    #[test]
    fn skips_advance_the_generator_as_the_fills_do() {
        for n in [1usize, 2, 5, 16, 64] {
            let mut a = Rng::with_sequence(n as u64);
            let mut b = a.clone();
            let mut v = vec![0.0f32; n];
            shuffle(&mut v, n, 1, &mut a);
            skip_shuffle(n, &mut b);
            assert_eq!(a, b);
            van_der_corput(1, n, &mut v, &mut a);
            skip_02_samples(1, n, false, &mut b);
            assert_eq!(a, b);
            let mut v2 = vec![glam::Vec2::ZERO; n];
            sobol_2d(1, n, &mut v2, &mut a);
            skip_02_samples(1, n, true, &mut b);
            assert_eq!(a, b);
        }
    }

    #[test]
    fn prime_tables() {
        assert_eq!(&PRIMES[..10], &[2, 3, 5, 7, 11, 13, 17, 19, 23, 29]);
        // pbrt-v3's table ends with 7919 (the 1000th prime); its RadicalInverse goes to 8161.
        assert_eq!(prime(999), 7919);
        assert_eq!(prime(1023), 8161);
        assert_eq!(&PRIME_SUMS[..6], &[0, 2, 5, 10, 17, 28]);
        // Last entry of pbrt-v3's PrimeSums.
        assert_eq!(prime_sum(999), 3674994);
    }

    #[test]
    fn base2_is_bit_reversal() {
        for a in [0u64, 1, 2, 3, 5, 6, 1234, 0xdead_beef, u64::from(u32::MAX)] {
            let expected = (a.reverse_bits() as f64 / 2f64.powi(64)) as f32;
            assert_eq!(radical_inverse(0, a), expected);
        }
        assert_eq!(radical_inverse(0, 1), 0.5);
        assert_eq!(radical_inverse(0, 2), 0.25);
        assert_eq!(radical_inverse(0, 3), 0.75);
        assert_eq!(radical_inverse(0, 6), 0.375);
    }

    #[test]
    fn known_radical_inverses() {
        assert_eq!(radical_inverse(1, 0), 0.0);
        assert_eq!(radical_inverse(1, 1), 1.0 / 3.0);
        assert_eq!(
            radical_inverse(1, 2),
            (2.0f32 * (1.0 / 3.0)).min(crate::rng::ONE_MINUS_EPSILON)
        );
        // 5 in base 3 is 12, mirrored 0.21 = 7/9.
        assert!((radical_inverse(1, 5) - 7.0 / 9.0).abs() < 1e-6);
        assert!((radical_inverse(2, 1) - 0.2).abs() < 1e-7);
        // 7 in base 5 is 12, mirrored 0.21 = 11/25.
        assert!((radical_inverse(2, 7) - 11.0 / 25.0).abs() < 1e-6);
        for i in 0..200 {
            for b in [0, 1, 2, 10, 500, 1023] {
                let v = radical_inverse(b, i);
                assert!((0.0..1.0).contains(&v));
            }
        }
    }

    #[test]
    fn identity_permutation_scrambles_like_plain() {
        let ident: Vec<u16> = (0..7).collect();
        for a in 0..300 {
            let s = scrambled_radical_inverse(3, a, &ident);
            assert!((s - radical_inverse(3, a)).abs() < 1e-6);
        }
    }

    #[test]
    fn permutations_are_permutations() {
        let perms = compute_radical_inverse_permutations(&mut Rng::new(), PRIME_TABLE_SIZE);
        assert_eq!(perms.len(), 3674994 + 7919);
        for i in [0, 1, 2, 17, 500, 999] {
            let p = prime(i) as usize;
            let start = prime_sum(i) as usize;
            let mut seen = vec![false; p];
            for &d in &perms[start..start + p] {
                assert!(!seen[d as usize]);
                seen[d as usize] = true;
            }
        }
        // Deterministic for a given generator state.
        assert_eq!(
            perms,
            compute_radical_inverse_permutations(&mut Rng::new(), PRIME_TABLE_SIZE)
        );
        // Fewer bases give the start of the table.
        for bases in [0, 1, 16, 191, 999] {
            let prefix = compute_radical_inverse_permutations(&mut Rng::new(), bases);
            assert_eq!(prefix, perms[..prime_sum(bases) as usize], "{bases} bases");
        }
    }

    #[test]
    fn first_permutation_follows_shuffle_by_hand() {
        // Base 2: shuffle([0, 1]) draws below(2) then below(1) from the default RNG.
        let mut rng = Rng::new();
        let first = rng.uniform_u32_below(2) as usize;
        let mut expected = [0u16, 1];
        expected.swap(0, first);
        let perms = compute_radical_inverse_permutations(&mut Rng::new(), 1);
        assert_eq!(&perms[..2], &expected);
    }

    #[test]
    fn inverse_radical_inverse_roundtrip() {
        for a in 0..81u64 {
            // Four base-3 digits of a, reversed, and back.
            let mut digits = a;
            let mut reversed = 0;
            for _ in 0..4 {
                reversed = reversed * 3 + digits % 3;
                digits /= 3;
            }
            assert_eq!(inverse_radical_inverse(3, reversed, 4), a);
        }
    }

    #[test]
    fn sobol_matrices_match_pbrt_table() {
        let m = sobol_matrices_32();
        // Runs copied from pbrt-v3's SobolMatrices32 (dimension starts at 52 * dim).
        let dim2 = [
            0x80000000u32,
            0xc0000000,
            0x60000000,
            0x90000000,
            0xe8000000,
            0x5c000000,
        ];
        assert_eq!(&m[104..110], &dim2);
        // Dimension 1's 32-bit columns repeat after 32 (upper-triangular 52-bit columns).
        assert_eq!(m[52 + 31], 0xffffffff);
        assert_eq!(m[52 + 32], 0x80000000);
        assert_eq!(m[52 + 33], 0xc0000000);
        let run = [
            0x0d6f1800u32,
            0x2f5aa400,
            0x1ce7ce00,
            0xd5145100,
            0xb8000080,
            0x040000c0,
        ];
        assert!(m.windows(6).any(|w| w == run));
        let late = [0x4d870386u32, 0xe0c64553, 0xbf27c825, 0x7a310c06];
        let pos = m.windows(4).position(|w| w == late).expect("late run");
        assert_eq!(pos / SOBOL_MATRIX_SIZE, 987);
        assert_eq!(m[pos + 4], 0x80000000);
        assert_eq!(m[pos + 9], 0xfc000000);
        for (dim, cols) in m.chunks(SOBOL_MATRIX_SIZE).enumerate() {
            assert_eq!(cols[0], 0x80000000, "dim {dim}");
        }
        assert_eq!(&m[..32], &C_VAN_DER_CORPUT);
        assert_eq!(&m[52..84], &C_SOBOL_1);
    }

    #[test]
    fn generator_products_visit_every_set_bit() {
        // pbrt-v3's loop, one column per bit of the index whether set or not
        let bit_by_bit = |c: &[u32], a: u64| -> u32 {
            (0..64)
                .filter(|&i| a >> i & 1 != 0)
                .fold(0, |v, i| v ^ c[i as usize])
        };
        let m = sobol_matrices_32();
        let mut rng = Rng::with_sequence(5);
        let mut indices = vec![0u64, 1, 2, 3, u64::from(u32::MAX), 1 << 40, (1 << 52) - 1];
        indices.extend((0..2000).map(|_| {
            let wide = (u64::from(rng.uniform_u32()) << 32) | u64::from(rng.uniform_u32());
            wide >> (rng.uniform_u32() % 64).max(12)
        }));
        for (k, &a) in indices.iter().enumerate() {
            let dim = k % 900;
            let cols = &m[dim * SOBOL_MATRIX_SIZE..];
            assert_eq!(sobol_matrix_product(dim, a), bit_by_bit(cols, a), "{a:#x}");
        }
    }

    #[test]
    fn sobol_first_dims_are_02_sequence() {
        // The first 2^k points of dims (0, 1) form a (0, k, 2)-net: one per elementary box.
        for k in 0..=8u32 {
            let n = 1u64 << k;
            for split in 0..=k {
                let (nx, ny) = (1u64 << split, 1u64 << (k - split));
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let x = (sobol_sample(i, 0, 0) * nx as f32) as u64;
                    let y = (sobol_sample(i, 1, 0) * ny as f32) as u64;
                    let cell = (x * ny + y) as usize;
                    assert!(!seen[cell]);
                    seen[cell] = true;
                }
            }
        }
        assert_eq!(sobol_sample(1, 5, 0), 0.5);
        assert_eq!(sobol_sample(0, 7, 0x8000_0000), 0.5);
    }

    #[test]
    fn interval_to_index_lands_in_pixel() {
        for m in [0u32, 1, 2, 3, 5, 8] {
            let table = SobolIntervalToIndex::new(m);
            let res = 1i32 << m;
            for frame in [0u64, 1, 2, 7, 31] {
                for (px, py) in [(0, 0), (res - 1, 0), (0, res - 1), (res / 2, res / 3)] {
                    let idx = table.index(frame, IVec2::new(px, py));
                    if m == 0 {
                        assert_eq!(idx, 0);
                        continue;
                    }
                    assert_eq!(idx >> (2 * m), frame);
                    let x = sobol_sample(idx, 0, 0) * res as f32;
                    let y = sobol_sample(idx, 1, 0) * res as f32;
                    assert_eq!((x as i32, y as i32), (px, py), "m {m} frame {frame}");
                }
            }
        }
    }

    #[test]
    fn gray_code_enumerates_same_points() {
        let mut p = [0.0f32; 64];
        gray_code_sample_1d(&C_VAN_DER_CORPUT, 64, 0, &mut p);
        let mut sorted: Vec<f32> = p.to_vec();
        sorted.sort_by(f32::total_cmp);
        for (i, v) in sorted.iter().enumerate() {
            assert_eq!(*v, i as f32 / 64.0);
        }
        assert_eq!(gray_code(5), 7);
        assert_eq!(multiply_generator(&C_VAN_DER_CORPUT, 1), 0x8000_0000);
        assert_eq!(sample_generator_matrix(&C_SOBOL_1, 3, 0), 0.25);
    }

    #[test]
    fn max_min_dist_table_shape() {
        assert_eq!(C_MAX_MIN_DIST[1][31], 0x8000_0000);
        assert_eq!(C_MAX_MIN_DIST[16][15], 0x0001_0000);
        assert_eq!(C_MAX_MIN_DIST[9][7], 0x4080_0000);
        // Each C_k with k >= 2 yields 2^k distinct points.
        for (k, c) in C_MAX_MIN_DIST.iter().enumerate().skip(2).take(10) {
            let mut v: Vec<u32> = (0..1u32 << k).map(|i| multiply_generator(c, i)).collect();
            v.sort_unstable();
            v.dedup();
            assert_eq!(v.len(), 1 << k);
        }
    }
}
