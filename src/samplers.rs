//! pbrt-v3's six samplers, reproducing its sample values exactly.
//!
//! | scene directive | variant | pbrt-v3 class |
//! | --- | --- | --- |
//! | `Sampler "random" "integer pixelsamples" [4]` | [`Sampler::Random`] | `RandomSampler` |
//! | `Sampler "stratified" "integer xsamples" [4] "integer ysamples" [4] "bool jitter" "true" "integer dimensions" [4]` | [`Sampler::Stratified`] | `StratifiedSampler` |
//! | `Sampler "halton" "integer pixelsamples" [16] "bool samplepixelcenter" "false"` (the default sampler) | [`Sampler::Halton`] | `HaltonSampler` |
//! | `Sampler "sobol" "integer pixelsamples" [16]` | [`Sampler::Sobol`] | `SobolSampler` |
//! | `Sampler "02sequence"` or `Sampler "lowdiscrepancy"`, `"integer pixelsamples" [16] "integer dimensions" [4]` | [`Sampler::ZeroTwo`] | `ZeroTwoSequenceSampler` |
//! | `Sampler "maxmindist" "integer pixelsamples" [16] "integer dimensions" [4]` | [`Sampler::MaxMinDist`] | `MaxMinDistSampler` |
//!
//! The renderer drives a sampler the way pbrt-v3's `SamplerIntegrator::Render` does: one
//! [`Sampler::clone_seeded`] per tile with the tile index as seed, then for each pixel
//! [`Sampling::start_pixel`] and a `loop { get_camera_sample, get_1d/get_2d ...;
//! if !start_next_sample() { break } }`.
//!
//! `seed` (pbrt-rs's `--seed`) is mixed into every random stream with
//! [`crate::rng::mix_seed`]; seed 0 reproduces pbrt-v3. Sample arrays (`Request1DArray`) are
//! not ported: the Whitted integrator does not request them (their dimensions are still
//! skipped the way pbrt-v3's global samplers skip them, see [`GlobalState`]).

use crate::lowdiscrepancy::{
    compute_radical_inverse_permutations, prime_sum, DigitPairs, PAIRED_BASES,
};
use crate::lowdiscrepancy::{
    inverse_radical_inverse, radical_inverse, sample_generator_matrix, shuffle, skip_02_samples,
    skip_shuffle, sobol_2d, sobol_sample, van_der_corput, SobolIntervalToIndex, C_MAX_MIN_DIST,
    NUM_SOBOL_DIMENSIONS, PRIME_TABLE_SIZE,
};
use crate::rng::{below_one, mix_seed, splitmix64, Rng, ONE_MINUS_EPSILON};
use glam::{IVec2, Vec2};
use std::sync::{Arc, OnceLock};

/// pbrt-v3's sampler when the scene names none.
pub const DEFAULT_SAMPLER_NAME: &str = "halton";
/// `"integer pixelsamples"` default of `Sampler "random"`.
pub const RANDOM_DEFAULT_PIXEL_SAMPLES: u32 = 4;
/// `"integer xsamples"` default of `Sampler "stratified"`.
pub const STRATIFIED_DEFAULT_X_SAMPLES: u32 = 4;
/// `"integer ysamples"` default of `Sampler "stratified"`.
pub const STRATIFIED_DEFAULT_Y_SAMPLES: u32 = 4;
/// The stratified sampler's `x x y` grid for exactly `n` samples, if one is near square: the
/// factors closest to each other, with `y <= x <= 2y` (`--spp 18` is 6 x 3; a prime above 2
/// has none).
#[must_use]
pub fn balanced_grid(n: u32) -> Option<(u32, u32)> {
    let n = u64::from(n);
    if n == 0 {
        return None;
    }
    let mut y = (n as f64).sqrt() as u64;
    while y * y > n {
        y -= 1;
    }
    while (y + 1) * (y + 1) <= n {
        y += 1;
    }
    // Every y with y <= x = n / y <= 2y, from the square root down
    while y > 0 && 2 * y * y >= n {
        if n % y == 0 {
            return Some((u32::try_from(n / y).ok()?, u32::try_from(y).ok()?));
        }
        y -= 1;
    }
    None
}

/// `"bool jitter"` default of `Sampler "stratified"`.
pub const STRATIFIED_DEFAULT_JITTER: bool = true;
/// `"integer dimensions"` default of `Sampler "stratified"`.
pub const STRATIFIED_DEFAULT_DIMENSIONS: u32 = 4;
/// `"integer pixelsamples"` default of `Sampler "halton"`.
pub const HALTON_DEFAULT_PIXEL_SAMPLES: u32 = 16;
/// `"bool samplepixelcenter"` default of `Sampler "halton"`.
pub const HALTON_DEFAULT_SAMPLE_PIXEL_CENTER: bool = false;
/// `"integer pixelsamples"` default of `Sampler "sobol"`.
pub const SOBOL_DEFAULT_PIXEL_SAMPLES: u32 = 16;
/// `"integer pixelsamples"` default of `Sampler "02sequence"` / `"lowdiscrepancy"`.
pub const ZERO_TWO_DEFAULT_PIXEL_SAMPLES: u32 = 16;
/// `"integer dimensions"` default of `Sampler "02sequence"` / `"lowdiscrepancy"`.
pub const ZERO_TWO_DEFAULT_DIMENSIONS: u32 = 4;
/// `"integer pixelsamples"` default of `Sampler "maxmindist"`.
pub const MAX_MIN_DIST_DEFAULT_PIXEL_SAMPLES: u32 = 16;
/// `"integer dimensions"` default of `Sampler "maxmindist"`.
pub const MAX_MIN_DIST_DEFAULT_DIMENSIONS: u32 = 4;

/// Order of the two random draws when a pixel sampler (stratified, 02sequence, maxmindist)
/// runs out of precomputed 2D dimensions.
///
/// pbrt-v3 writes `Point2f(rng.UniformFloat(), rng.UniformFloat())`, whose argument order C++
/// leaves unspecified: GCC (the usual Linux build) evaluates right to left, so `y` gets the
/// first draw; Clang evaluates left to right. `true` follows GCC.
pub const PIXEL_SAMPLER_FALLBACK_Y_DRAWN_FIRST: bool = true;

/// What a camera needs from a sampler for one ray.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraSample {
    /// Raster-space film position (pixel coordinates plus the in-pixel offset).
    pub p_film: Vec2,
    /// Lens position in `[0,1)^2`.
    pub p_lens: Vec2,
    /// Time in `[0,1)`.
    pub time: f32,
}

/// A closed set of samplers (pbrt-v3's `Sampler` subclasses).
#[derive(Clone, Debug)]
pub enum Sampler {
    /// Independent uniform samples.
    Random(RandomSampler),
    /// Jittered strata per dimension, shuffled across pixel samples.
    Stratified(StratifiedSampler),
    /// The Halton sequence over the whole image with permuted digits.
    Halton(HaltonSampler),
    /// The Sobol' sequence over the whole image.
    Sobol(SobolSampler),
    /// Scrambled (0,2)-sequence per pixel.
    ZeroTwo(ZeroTwoSampler),
    /// Max-min-distance point sets for the film, (0,2)-sequences elsewhere.
    MaxMinDist(MaxMinDistSampler),
}

/// pbrt-v3 `RoundUpPow2` for the sample counts (and `1` for `0`).
fn round_up_pow2(v: u64) -> u64 {
    v.max(1).next_power_of_two()
}

/// pbrt-v3 `Log2Int`: floor of the base-2 logarithm.
fn log2_int(v: u64) -> u32 {
    63 - v.max(1).leading_zeros()
}

/// The generator for a pixel sampler that pbrt-v3 default-constructs.
fn default_rng(seed: u64) -> Rng {
    if seed == 0 {
        Rng::new()
    } else {
        Rng::with_sequence(mix_seed(0, seed))
    }
}

impl Sampler {
    /// `Sampler "random"`: `spp` uniform samples per pixel.
    #[must_use]
    pub fn random(spp: u32, seed: u64) -> Sampler {
        Sampler::Random(RandomSampler {
            spp: u64::from(spp.max(1)),
            rng: Rng::with_sequence(mix_seed(0, seed)),
            seed,
            pixel: IVec2::ZERO,
            sample_index: 0,
        })
    }

    /// `Sampler "stratified"`: `x_samples * y_samples` jittered (or centred) strata in each
    /// of `dimensions` 1D and 2D dimensions; later dimensions are uniform random.
    #[must_use]
    pub fn stratified(
        x_samples: u32,
        y_samples: u32,
        jitter: bool,
        dimensions: u32,
        seed: u64,
    ) -> Sampler {
        let (x, y) = (x_samples.max(1), y_samples.max(1));
        let spp = u64::from(x) * u64::from(y);
        Sampler::Stratified(StratifiedSampler {
            x_samples: x,
            y_samples: y,
            jitter,
            pixel: PixelSamples::new(
                spp,
                dimensions as usize,
                Rng::with_sequence(mix_seed(0, seed)),
                seed,
            ),
        })
    }

    /// `Sampler "halton"` over the sample bounds `[min, max)` (the film's sample bounds).
    /// pbrt-v3 never warns here, so the message is always `None`.
    #[must_use]
    pub fn halton(
        spp: u32,
        sample_bounds_min: IVec2,
        sample_bounds_max: IVec2,
        sample_at_pixel_center: bool,
        seed: u64,
    ) -> (Sampler, Option<String>) {
        let s = HaltonSampler::new(
            u64::from(spp.max(1)),
            sample_bounds_max - sample_bounds_min,
            sample_at_pixel_center,
            seed,
        );
        (Sampler::Halton(s), None)
    }

    /// `Sampler "sobol"`; `spp` is rounded up to a power of two with pbrt-v3's warning.
    #[must_use]
    pub fn sobol(
        spp: u32,
        sample_bounds_min: IVec2,
        sample_bounds_max: IVec2,
        seed: u64,
    ) -> (Sampler, Option<String>) {
        let requested = u64::from(spp);
        let spp = round_up_pow2(requested);
        let warning = (!requested.is_power_of_two()).then(|| {
            format!("Non power-of-two sample count rounded up to {spp} for SobolSampler.")
        });
        let diag = sample_bounds_max - sample_bounds_min;
        let resolution = round_up_pow2(diag.x.max(diag.y).max(1) as u64);
        let log2_resolution = log2_int(resolution);
        let s = SobolSampler {
            global: GlobalState::new(spp),
            bounds_min: sample_bounds_min,
            resolution: resolution as f32,
            indexer: SobolIntervalToIndex::new(log2_resolution),
            seed,
        };
        (Sampler::Sobol(s), warning)
    }

    /// `Sampler "02sequence"` (alias `"lowdiscrepancy"`); `spp` is rounded up to a power of
    /// two with pbrt-v3's warning.
    #[must_use]
    pub fn zero_two(spp: u32, dimensions: u32, seed: u64) -> (Sampler, Option<String>) {
        let requested = u64::from(spp);
        let rounded = round_up_pow2(requested);
        let warning = (!requested.is_power_of_two()).then(|| {
            format!("Pixel samples being rounded up to power of 2 (from {requested} to {rounded}).")
        });
        let s = ZeroTwoSampler {
            pixel: PixelSamples::new(rounded, dimensions as usize, default_rng(seed), seed),
        };
        (Sampler::ZeroTwo(s), warning)
    }

    /// `Sampler "maxmindist"`; `spp` is rounded up to a power of two (at most 2^16) with
    /// pbrt-v3's warnings.
    ///
    /// As in pbrt-v3, the film matrix is chosen from the *requested* count: 12 samples use the
    /// 8-point matrix for 16 samples.
    #[must_use]
    pub fn max_min_dist(spp: u32, dimensions: u32, seed: u64) -> (Sampler, Option<String>) {
        let requested = u64::from(spp.max(1));
        let mut warnings = Vec::new();
        let mut n = requested;
        let tables = C_MAX_MIN_DIST.len() as u32;
        if log2_int(n) >= tables {
            warnings.push(format!(
                "No more than {} samples per pixel are supported with MaxMinDistSampler. Rounding down.",
                (1u64 << tables) - 1
            ));
            // pbrt-v3 would go on to round 2^17 - 1 up to 2^17 and abort; stop at 2^16.
            n = 1 << (tables - 1);
        }
        if !n.is_power_of_two() {
            n = round_up_pow2(n);
            warnings.push(format!(
                "Non power-of-two sample count rounded up to {n} for MaxMinDistSampler."
            ));
        }
        let c_index = (log2_int(requested) as usize).min(C_MAX_MIN_DIST.len() - 1);
        let s = MaxMinDistSampler {
            c_pixel: &C_MAX_MIN_DIST[c_index],
            pixel: PixelSamples::new(n, dimensions as usize, default_rng(seed), seed),
        };
        let warning = (!warnings.is_empty()).then(|| warnings.join("\n"));
        (Sampler::MaxMinDist(s), warning)
    }

    /// The sampler's name in scene files (`Sampler "halton"`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Sampler::Random(_) => "random",
            Sampler::Stratified(_) => "stratified",
            Sampler::Halton(_) => "halton",
            Sampler::Sobol(_) => "sobol",
            Sampler::ZeroTwo(_) => "02sequence",
            Sampler::MaxMinDist(_) => "maxmindist",
        }
    }

    /// Prepares for camera samples that read at most `dims` dimensions each (more still
    /// work, only slower to set up): the Halton sampler makes only the digit permutations
    /// those need.
    pub fn reserve_dimensions(&mut self, dims: usize) {
        if let Sampler::Halton(s) = self {
            if s.tables.bases < dims.min(PRIME_TABLE_SIZE) {
                s.tables = Arc::new(HaltonTables::new(s.tables.seed, dims));
            }
        }
    }

    /// Whether a dimension past those reserved with [`Sampler::reserve_dimensions`] was asked
    /// for, so that the Halton sampler had to make all its permutations.
    #[must_use]
    pub fn read_past_reserve(&self) -> bool {
        matches!(self, Sampler::Halton(s) if s.tables.all.get().is_some())
    }

    /// pbrt-v3's `Sampler::Clone(seed)`: an independent copy for one tile.
    ///
    /// Random and pixel samplers restart their generator on sequence `seed` (mixed with the
    /// `--seed`); Halton and Sobol are deterministic and copy themselves unchanged.
    #[must_use]
    pub fn clone_seeded(&self, seed: u64) -> Sampler {
        let mut s = self.clone();
        match &mut s {
            Sampler::Random(r) => r.rng.set_sequence(mix_seed(seed, r.seed)),
            Sampler::Stratified(r) => r.pixel.reseed(seed),
            Sampler::ZeroTwo(r) => r.pixel.reseed(seed),
            Sampler::MaxMinDist(r) => r.pixel.reseed(seed),
            Sampler::Halton(_) | Sampler::Sobol(_) => {}
        }
        s
    }

    /// Declares dimensions that will never be read (bit `d` of `unread_1d` / `unread_2d`:
    /// 1D / 2D dimension `d`): the samplers that fill per-pixel tables (stratified,
    /// 02sequence, maxmindist) then leave those tables alone, advancing their generator
    /// exactly as filling them would, so every other sample is unchanged. The others need
    /// nothing (they compute a dimension only when it is drawn).
    pub fn set_unread_dimensions(&mut self, unread_1d: u64, unread_2d: u64) {
        let pixel = match self {
            Sampler::Stratified(s) => &mut s.pixel,
            Sampler::ZeroTwo(s) => &mut s.pixel,
            Sampler::MaxMinDist(s) => &mut s.pixel,
            Sampler::Random(_) | Sampler::Halton(_) | Sampler::Sobol(_) => return,
        };
        pixel.unread_1d = unread_1d;
        pixel.unread_2d = unread_2d;
    }
}

/// What rendering draws from a sampler, sample by sample. Each kind of sampler implements
/// it, and so does [`Sampler`], by dispatching on its kind; the render loop is generic over
/// it and runs on the tile's sampler kind itself, with no dispatch per sample.
pub trait Sampling {
    /// Samples taken in each pixel.
    fn samples_per_pixel(&self) -> u64;

    /// Starts sampling pixel `p` at its sample 0.
    fn start_pixel(&mut self, p: IVec2);

    /// Moves to the pixel's next sample; `false` once all samples were taken.
    fn start_next_sample(&mut self) -> bool;

    /// Jumps to sample `n` of the current pixel; `false` if `n` is past the last sample.
    fn set_sample_number(&mut self, n: u64) -> bool;

    /// The next 1D sample dimension, in `[0, 1)`.
    fn get_1d(&mut self) -> f32;

    /// The next 2D sample dimension, in `[0, 1)^2`.
    fn get_2d(&mut self) -> Vec2;

    /// Consumes the next 1D dimension exactly as [`Sampling::get_1d`] does (the same
    /// dimension counter, the same generator draws), without computing its value: for a
    /// sample nothing reads, so that every later sample stays what it would have been.
    fn skip_1d(&mut self);

    /// [`Sampling::skip_2d`] `n` times.
    fn skip_2d_n(&mut self, n: usize);

    /// Whether the camera samples of a pixel's samples may all be read before any of them is
    /// shaded: true when reading a camera sample never draws from a generator that later
    /// dimensions draw from too, so every value read is the same in either order. The
    /// random sampler draws everything from one generator; a pixel sampler draws from its
    /// generator past its tables, which must then hold the camera's two 2D dimensions.
    fn camera_samples_read_ahead(&self) -> bool;

    /// Consumes the next 2D dimension exactly as [`Sampling::get_2d`] does, without
    /// computing its value (see [`Sampling::skip_1d`]).
    #[inline]
    fn skip_2d(&mut self) {
        self.skip_2d_n(1);
    }

    /// Consumes a camera sample's dimensions without reading them, as
    /// [`Sampling::get_camera_sample`] would consume them.
    fn skip_camera_sample(&mut self) {
        self.skip_2d();
        self.skip_1d();
        self.skip_2d();
    }

    /// pbrt-v3 `GetCameraSample`: film position `p_raster + get_2d()`, then time `get_1d()`,
    /// then lens `get_2d()`.
    fn get_camera_sample(&mut self, p_raster: IVec2) -> CameraSample {
        self.get_camera_sample_for(p_raster, true, true)
    }

    /// [`Sampling::get_camera_sample`] that consumes the time and lens dimensions without
    /// computing them when the camera does not read them (`time` / `lens` false): they are
    /// then 0. The film position and every later sample are unchanged.
    fn get_camera_sample_for(&mut self, p_raster: IVec2, time: bool, lens: bool) -> CameraSample {
        let p_film = p_raster.as_vec2() + self.get_2d();
        let time = if time {
            self.get_1d()
        } else {
            self.skip_1d();
            0.0
        };
        let p_lens = if lens {
            self.get_2d()
        } else {
            self.skip_2d();
            Vec2::ZERO
        };
        CameraSample {
            p_film,
            p_lens,
            time,
        }
    }
}

/// Calls `$call` on the sampler of whichever kind `$sampler` holds, bound to `$s`.
macro_rules! dispatch {
    ($sampler:expr, $s:ident => $call:expr) => {
        match $sampler {
            Sampler::Random($s) => $call,
            Sampler::Stratified($s) => $call,
            Sampler::Halton($s) => $call,
            Sampler::Sobol($s) => $call,
            Sampler::ZeroTwo($s) => $call,
            Sampler::MaxMinDist($s) => $call,
        }
    };
}

impl Sampling for Sampler {
    fn samples_per_pixel(&self) -> u64 {
        dispatch!(self, s => s.samples_per_pixel())
    }

    fn start_pixel(&mut self, p: IVec2) {
        dispatch!(self, s => s.start_pixel(p));
    }

    fn start_next_sample(&mut self) -> bool {
        dispatch!(self, s => s.start_next_sample())
    }

    fn set_sample_number(&mut self, n: u64) -> bool {
        dispatch!(self, s => s.set_sample_number(n))
    }

    fn get_1d(&mut self) -> f32 {
        dispatch!(self, s => s.get_1d())
    }

    fn get_2d(&mut self) -> Vec2 {
        dispatch!(self, s => s.get_2d())
    }

    fn skip_1d(&mut self) {
        dispatch!(self, s => s.skip_1d());
    }

    fn skip_2d_n(&mut self, n: usize) {
        dispatch!(self, s => s.skip_2d_n(n));
    }

    fn camera_samples_read_ahead(&self) -> bool {
        dispatch!(self, s => s.camera_samples_read_ahead())
    }
}

impl Sampling for RandomSampler {
    fn samples_per_pixel(&self) -> u64 {
        self.spp
    }

    fn start_pixel(&mut self, p: IVec2) {
        self.pixel = p;
        self.sample_index = 0;
    }

    fn start_next_sample(&mut self) -> bool {
        self.sample_index += 1;
        self.sample_index < self.spp
    }

    fn set_sample_number(&mut self, n: u64) -> bool {
        self.sample_index = n;
        n < self.spp
    }

    #[inline]
    fn get_1d(&mut self) -> f32 {
        self.rng.uniform_f32()
    }

    #[inline]
    fn get_2d(&mut self) -> Vec2 {
        // pbrt-v3 uses a braced initialiser here: x is drawn first.
        let x = self.rng.uniform_f32();
        let y = self.rng.uniform_f32();
        Vec2::new(x, y)
    }

    #[inline]
    fn skip_1d(&mut self) {
        self.rng.uniform_u32();
    }

    #[inline]
    fn skip_2d_n(&mut self, n: usize) {
        for _ in 0..2 * n {
            self.rng.uniform_u32();
        }
    }

    fn camera_samples_read_ahead(&self) -> bool {
        false
    }
}

/// [`Sampling`] for a sampler of per-pixel tables (its [`PixelSamples`] in `pixel`), which
/// fills them with its own `fill_tables`.
macro_rules! pixel_sampling {
    ($kind:ty) => {
        impl Sampling for $kind {
            fn samples_per_pixel(&self) -> u64 {
                self.pixel.spp
            }

            fn start_pixel(&mut self, _p: IVec2) {
                self.fill_tables();
                self.pixel.start();
            }

            fn start_next_sample(&mut self) -> bool {
                self.pixel.start_next_sample()
            }

            fn set_sample_number(&mut self, n: u64) -> bool {
                self.pixel.set_sample_number(n)
            }

            #[inline]
            fn get_1d(&mut self) -> f32 {
                self.pixel.get_1d()
            }

            #[inline]
            fn get_2d(&mut self) -> Vec2 {
                self.pixel.get_2d()
            }

            #[inline]
            fn skip_1d(&mut self) {
                self.pixel.skip_1d();
            }

            #[inline]
            fn skip_2d_n(&mut self, n: usize) {
                (0..n).for_each(|_| self.pixel.skip_2d());
            }

            fn camera_samples_read_ahead(&self) -> bool {
                self.pixel.n_dimensions >= 2
            }
        }
    };
}

pixel_sampling!(StratifiedSampler);
pixel_sampling!(ZeroTwoSampler);
pixel_sampling!(MaxMinDistSampler);

/// [`Sampling`] for a sampler of one sequence over the whole image (its [`GlobalState`] in
/// `global`), with its own `index_for_sample`, `sample_dimension` and `sample_pair`.
macro_rules! global_sampling {
    ($kind:ty) => {
        impl Sampling for $kind {
            fn samples_per_pixel(&self) -> u64 {
                self.global.spp
            }

            fn start_pixel(&mut self, p: IVec2) {
                self.global.start_pixel(p);
                self.global.interval_sample_index = self.index_for_sample(0);
            }

            fn start_next_sample(&mut self) -> bool {
                let next = self.global.sample_index + 1;
                self.set_sample_number(next)
            }

            fn set_sample_number(&mut self, n: u64) -> bool {
                self.global.interval_sample_index = self.index_for_sample(n);
                self.global.advance_to(n)
            }

            #[inline]
            fn get_1d(&mut self) -> f32 {
                let (index, dim) = self.global.next_1d();
                self.sample_dimension(index, dim)
            }

            #[inline]
            fn get_2d(&mut self) -> Vec2 {
                let (index, dim) = self.global.next_2d();
                self.sample_pair(index, dim)
            }

            #[inline]
            fn skip_1d(&mut self) {
                self.global.next_1d();
            }

            #[inline]
            fn skip_2d_n(&mut self, n: usize) {
                (0..n).for_each(|_| {
                    self.global.next_2d();
                });
            }

            fn camera_samples_read_ahead(&self) -> bool {
                true
            }
        }
    };
}

global_sampling!(HaltonSampler);
global_sampling!(SobolSampler);

/// `Sampler "random"`.
#[derive(Clone, Debug)]
pub struct RandomSampler {
    spp: u64,
    rng: Rng,
    seed: u64,
    pixel: IVec2,
    sample_index: u64,
}

/// pbrt-v3's `PixelSampler` state: per-pixel tables of precomputed sample values for the
/// first `n_dimensions` 1D and 2D dimensions (allocated once, refilled per pixel) and a
/// generator for everything past them.
#[derive(Clone, Debug)]
pub struct PixelSamples {
    spp: u64,
    n_dimensions: usize,
    /// Dimension-major: dimension `d`, sample `i` at `d * spp + i`.
    samples_1d: Vec<f32>,
    samples_2d: Vec<Vec2>,
    current_1d: usize,
    current_2d: usize,
    sample_index: u64,
    rng: Rng,
    seed: u64,
    /// Bit `d` set: 1D (2D) dimension `d` is never read, so its table is not filled in (the
    /// generator still advances as if it were).
    unread_1d: u64,
    unread_2d: u64,
}

impl PixelSamples {
    fn new(spp: u64, n_dimensions: usize, rng: Rng, seed: u64) -> Self {
        let len = spp as usize * n_dimensions;
        PixelSamples {
            spp,
            n_dimensions,
            samples_1d: vec![0.0; len],
            samples_2d: vec![Vec2::ZERO; len],
            current_1d: 0,
            current_2d: 0,
            sample_index: 0,
            rng,
            seed,
            unread_1d: 0,
            unread_2d: 0,
        }
    }

    /// Whether 1D dimension `d` is filled in.
    fn fills_1d(&self, d: usize) -> bool {
        d >= 64 || self.unread_1d >> d & 1 == 0
    }

    /// Whether 2D dimension `d` is filled in.
    fn fills_2d(&self, d: usize) -> bool {
        d >= 64 || self.unread_2d >> d & 1 == 0
    }

    fn reseed(&mut self, tile_seed: u64) {
        self.rng.set_sequence(mix_seed(tile_seed, self.seed));
    }

    fn dim_range(&self, d: usize) -> std::ops::Range<usize> {
        let n = self.spp as usize;
        d * n..(d + 1) * n
    }

    fn start(&mut self) {
        self.sample_index = 0;
        self.current_1d = 0;
        self.current_2d = 0;
    }

    fn start_next_sample(&mut self) -> bool {
        self.current_1d = 0;
        self.current_2d = 0;
        self.sample_index += 1;
        self.sample_index < self.spp
    }

    fn set_sample_number(&mut self, n: u64) -> bool {
        self.current_1d = 0;
        self.current_2d = 0;
        self.sample_index = n;
        n < self.spp
    }

    fn get_1d(&mut self) -> f32 {
        if self.current_1d < self.n_dimensions {
            let v =
                self.samples_1d[self.current_1d * self.spp as usize + self.sample_index as usize];
            self.current_1d += 1;
            v
        } else {
            self.rng.uniform_f32()
        }
    }

    fn skip_1d(&mut self) {
        if self.current_1d < self.n_dimensions {
            self.current_1d += 1;
        } else {
            self.rng.uniform_u32();
        }
    }

    fn skip_2d(&mut self) {
        if self.current_2d < self.n_dimensions {
            self.current_2d += 1;
        } else {
            self.rng.uniform_u32();
            self.rng.uniform_u32();
        }
    }

    fn get_2d(&mut self) -> Vec2 {
        if self.current_2d < self.n_dimensions {
            let v =
                self.samples_2d[self.current_2d * self.spp as usize + self.sample_index as usize];
            self.current_2d += 1;
            v
        } else {
            let first = self.rng.uniform_f32();
            let second = self.rng.uniform_f32();
            if PIXEL_SAMPLER_FALLBACK_Y_DRAWN_FIRST {
                Vec2::new(second, first)
            } else {
                Vec2::new(first, second)
            }
        }
    }
}

/// pbrt-v3 `StratifiedSample1D`: one value per stratum of `[0,1)`, jittered or centred.
pub fn stratified_sample_1d(samples: &mut [f32], rng: &mut Rng, jitter: bool) {
    let inv_n = 1.0f32 / samples.len() as f32;
    for (i, s) in samples.iter_mut().enumerate() {
        let delta = if jitter { rng.uniform_f32() } else { 0.5 };
        *s = below_one((i as f32 + delta) * inv_n);
    }
}

/// pbrt-v3 `StratifiedSample2D`: one point per cell of an `nx x ny` grid, row by row.
pub fn stratified_sample_2d(
    samples: &mut [Vec2],
    nx: usize,
    ny: usize,
    rng: &mut Rng,
    jitter: bool,
) {
    let dx = 1.0f32 / nx as f32;
    let dy = 1.0f32 / ny as f32;
    for y in 0..ny {
        for x in 0..nx {
            let jx = if jitter { rng.uniform_f32() } else { 0.5 };
            let jy = if jitter { rng.uniform_f32() } else { 0.5 };
            samples[y * nx + x] = Vec2::new(
                below_one((x as f32 + jx) * dx),
                below_one((y as f32 + jy) * dy),
            );
        }
    }
}

/// pbrt-v3 `LatinHypercube`: `n_samples` points of `n_dim` values (interleaved), one per
/// stratum along every axis.
pub fn latin_hypercube(samples: &mut [f32], n_samples: usize, n_dim: usize, rng: &mut Rng) {
    let inv_n = 1.0f32 / n_samples as f32;
    for i in 0..n_samples {
        for j in 0..n_dim {
            let sj = (i as f32 + rng.uniform_f32()) * inv_n;
            samples[n_dim * i + j] = below_one(sj);
        }
    }
    for i in 0..n_dim {
        for j in 0..n_samples {
            let other = j + rng.uniform_u32_below((n_samples - j) as u32) as usize;
            samples.swap(n_dim * j + i, n_dim * other + i);
        }
    }
}

/// `Sampler "stratified"`.
#[derive(Clone, Debug)]
pub struct StratifiedSampler {
    x_samples: u32,
    y_samples: u32,
    jitter: bool,
    pixel: PixelSamples,
}

impl StratifiedSampler {
    /// Fills the pixel's tables (pbrt-v3 `StartPixel`).
    fn fill_tables(&mut self) {
        let n = self.pixel.spp as usize;
        let (nx, ny) = (self.x_samples as usize, self.y_samples as usize);
        let ps = &mut self.pixel;
        // Generate single stratified samples for the pixel
        for d in 0..ps.n_dimensions {
            if !ps.fills_1d(d) {
                if self.jitter {
                    ps.rng.advance(n as i64);
                }
                skip_shuffle(n, &mut ps.rng);
                continue;
            }
            let r = ps.dim_range(d);
            stratified_sample_1d(&mut ps.samples_1d[r.clone()], &mut ps.rng, self.jitter);
            shuffle(&mut ps.samples_1d[r], n, 1, &mut ps.rng);
        }
        for d in 0..ps.n_dimensions {
            if !ps.fills_2d(d) {
                if self.jitter {
                    ps.rng.advance(2 * (nx * ny) as i64);
                }
                skip_shuffle(n, &mut ps.rng);
                continue;
            }
            let r = ps.dim_range(d);
            stratified_sample_2d(
                &mut ps.samples_2d[r.clone()],
                nx,
                ny,
                &mut ps.rng,
                self.jitter,
            );
            shuffle(&mut ps.samples_2d[r], n, 1, &mut ps.rng);
        }
    }
}

/// `Sampler "02sequence"` / `Sampler "lowdiscrepancy"`.
#[derive(Clone, Debug)]
pub struct ZeroTwoSampler {
    pixel: PixelSamples,
}

impl ZeroTwoSampler {
    /// Fills the pixel's tables (pbrt-v3 `StartPixel`).
    fn fill_tables(&mut self) {
        let n = self.pixel.spp as usize;
        let ps = &mut self.pixel;
        // Generate 1D and 2D pixel sample components using the (0,2)-sequence
        for d in 0..ps.n_dimensions {
            if !ps.fills_1d(d) {
                skip_02_samples(1, n, false, &mut ps.rng);
                continue;
            }
            let r = ps.dim_range(d);
            van_der_corput(1, n, &mut ps.samples_1d[r], &mut ps.rng);
        }
        for d in 0..ps.n_dimensions {
            if !ps.fills_2d(d) {
                skip_02_samples(1, n, true, &mut ps.rng);
                continue;
            }
            let r = ps.dim_range(d);
            sobol_2d(1, n, &mut ps.samples_2d[r], &mut ps.rng);
        }
    }
}

/// `Sampler "maxmindist"`.
#[derive(Clone, Debug)]
pub struct MaxMinDistSampler {
    c_pixel: &'static [u32; 32],
    pixel: PixelSamples,
}

impl MaxMinDistSampler {
    /// Fills the pixel's tables (pbrt-v3 `StartPixel`).
    fn fill_tables(&mut self) {
        let n = self.pixel.spp as usize;
        let ps = &mut self.pixel;
        if ps.n_dimensions > 0 {
            // The film dimension: i/N against the max-min-distance generator matrix.
            let inv_spp = 1.0f32 / n as f32;
            let r = ps.dim_range(0);
            for (i, s) in ps.samples_2d[r.clone()].iter_mut().enumerate() {
                *s = Vec2::new(
                    i as f32 * inv_spp,
                    sample_generator_matrix(self.c_pixel, i as u32, 0),
                );
            }
            shuffle(&mut ps.samples_2d[r], n, 1, &mut ps.rng);
        }
        // Generate remaining samples
        for d in 0..ps.n_dimensions {
            if !ps.fills_1d(d) {
                skip_02_samples(1, n, false, &mut ps.rng);
                continue;
            }
            let r = ps.dim_range(d);
            van_der_corput(1, n, &mut ps.samples_1d[r], &mut ps.rng);
        }
        for d in 1..ps.n_dimensions {
            if !ps.fills_2d(d) {
                skip_02_samples(1, n, true, &mut ps.rng);
                continue;
            }
            let r = ps.dim_range(d);
            sobol_2d(1, n, &mut ps.samples_2d[r], &mut ps.rng);
        }
    }
}

/// pbrt-v3's `GlobalSampler` state: the sample's index in the image-wide sequence and the
/// next dimension to hand out.
///
/// Dimensions from `ARRAY_START_DIM` (5) to `array_end_dim` belong to sample arrays; with no
/// arrays requested the range is empty, but a 2D request starting at dimension 4 still jumps
/// to 5, exactly as in pbrt-v3.
#[derive(Clone, Debug)]
pub struct GlobalState {
    spp: u64,
    pixel: IVec2,
    sample_index: u64,
    dimension: usize,
    interval_sample_index: u64,
    array_end_dim: usize,
}

const ARRAY_START_DIM: usize = 5;

impl GlobalState {
    fn new(spp: u64) -> Self {
        GlobalState {
            spp,
            pixel: IVec2::ZERO,
            sample_index: 0,
            dimension: 0,
            interval_sample_index: 0,
            array_end_dim: ARRAY_START_DIM,
        }
    }

    fn start_pixel(&mut self, p: IVec2) {
        self.pixel = p;
        self.sample_index = 0;
        self.dimension = 0;
    }

    fn advance_to(&mut self, n: u64) -> bool {
        self.dimension = 0;
        self.sample_index = n;
        n < self.spp
    }

    fn next_1d(&mut self) -> (u64, usize) {
        if self.dimension >= ARRAY_START_DIM && self.dimension < self.array_end_dim {
            self.dimension = self.array_end_dim;
        }
        let d = self.dimension;
        self.dimension += 1;
        (self.interval_sample_index, d)
    }

    fn next_2d(&mut self) -> (u64, usize) {
        if self.dimension + 1 >= ARRAY_START_DIM && self.dimension < self.array_end_dim {
            self.dimension = self.array_end_dim;
        }
        let d = self.dimension;
        self.dimension += 2;
        (self.interval_sample_index, d)
    }
}

/// Largest image extent (per axis) over which Halton samples are spread before repeating.
const HALTON_MAX_RESOLUTION: i32 = 128;

/// `Sampler "halton"`.
#[derive(Clone, Debug)]
pub struct HaltonSampler {
    global: GlobalState,
    tables: Arc<HaltonTables>,
    base_scales: [i64; 2],
    base_exponents: [u32; 2],
    sample_stride: i64,
    mult_inverse: [i64; 2],
    pixel_for_offset: IVec2,
    offset_for_current_pixel: i64,
    sample_at_pixel_center: bool,
}

/// pbrt-v3 `Mod`: the non-negative remainder.
fn modulo(a: i64, b: i64) -> i64 {
    let r = a - (a / b) * b;
    if r < 0 {
        r + b
    } else {
        r
    }
}

fn extended_gcd(a: i64, b: i64) -> (i64, i64) {
    if b == 0 {
        return (1, 0);
    }
    let d = a / b;
    let (xp, yp) = extended_gcd(b, a % b);
    (yp, xp - d * yp)
}

fn multiplicative_inverse(a: i64, n: i64) -> i64 {
    let (x, _) = extended_gcd(a, n);
    modulo(x, n)
}

/// The Halton digit permutations: pbrt-v3's (from a default [`Rng`]) for seed 0, otherwise
/// drawn from a generator on a seed-derived sequence.
///
/// pbrt-v3 makes all 1000 bases' (3.7 million digits, about 20 ms), but a scene reads only
/// as many dimensions as its integrator can ask for, often a dozen. So they are made for the
/// first `bases` bases, a prefix of the whole table, with the others made (all at once, and
/// only once) if a dimension past those is asked for.
#[derive(Debug)]
struct HaltonTables {
    seed: u64,
    bases: usize,
    prefix: Vec<u16>,
    /// The prefix's digit pairs, for the first dimensions' radical inverses.
    pairs: DigitPairs,
    all: OnceLock<Vec<u16>>,
}

impl HaltonTables {
    fn new(seed: u64, bases: usize) -> HaltonTables {
        let bases = bases.clamp(PAIRED_BASES, PRIME_TABLE_SIZE);
        let prefix = compute_radical_inverse_permutations(&mut Self::rng(seed), bases);
        HaltonTables {
            seed,
            bases,
            pairs: DigitPairs::new(&prefix),
            prefix,
            all: OnceLock::new(),
        }
    }

    fn rng(seed: u64) -> Rng {
        if seed == 0 {
            Rng::new()
        } else {
            Rng::with_sequence(splitmix64(seed))
        }
    }

    /// A table holding the permutation of base index `dim` (at `prime_sum(dim)`).
    #[inline]
    fn permutations(&self, dim: usize) -> &[u16] {
        if dim < self.bases {
            &self.prefix
        } else {
            self.all.get_or_init(|| {
                compute_radical_inverse_permutations(&mut Self::rng(self.seed), PRIME_TABLE_SIZE)
            })
        }
    }
}

impl HaltonSampler {
    fn new(spp: u64, res: IVec2, sample_at_pixel_center: bool, seed: u64) -> Self {
        // Find radical inverse base scales and exponents that cover the sampling area
        let mut base_scales = [1i64; 2];
        let mut base_exponents = [0u32; 2];
        for i in 0..2 {
            let base = if i == 0 { 2 } else { 3 };
            let (mut scale, mut exp) = (1i64, 0u32);
            while scale < i64::from(res[i].min(HALTON_MAX_RESOLUTION)) {
                scale *= base;
                exp += 1;
            }
            base_scales[i] = scale;
            base_exponents[i] = exp;
        }
        let sample_stride = base_scales[0] * base_scales[1];
        let mult_inverse = [
            multiplicative_inverse(base_scales[1], base_scales[0]),
            multiplicative_inverse(base_scales[0], base_scales[1]),
        ];
        HaltonSampler {
            global: GlobalState::new(spp),
            tables: Arc::new(HaltonTables::new(seed, 0)),
            base_scales,
            base_exponents,
            sample_stride,
            mult_inverse,
            pixel_for_offset: IVec2::splat(i32::MAX),
            offset_for_current_pixel: 0,
            sample_at_pixel_center,
        }
    }

    /// The global Halton index of the current pixel's `sample_num`th sample.
    fn index_for_sample(&mut self, sample_num: u64) -> u64 {
        let pixel = self.global.pixel;
        if pixel != self.pixel_for_offset {
            // Compute the Halton sample offset for the current pixel
            let mut offset = 0i64;
            if self.sample_stride > 1 {
                let pm = [
                    modulo(i64::from(pixel.x), i64::from(HALTON_MAX_RESOLUTION)),
                    modulo(i64::from(pixel.y), i64::from(HALTON_MAX_RESOLUTION)),
                ];
                for (i, (base, p)) in [2u64, 3].into_iter().zip(pm).enumerate() {
                    let dim_offset =
                        inverse_radical_inverse(base, p as u64, self.base_exponents[i]) as i64;
                    offset += dim_offset
                        * (self.sample_stride / self.base_scales[i])
                        * self.mult_inverse[i];
                }
                offset %= self.sample_stride;
            }
            self.offset_for_current_pixel = offset;
            self.pixel_for_offset = pixel;
        }
        (self.offset_for_current_pixel + sample_num as i64 * self.sample_stride) as u64
    }

    /// Dimensions 0 and 1 of global sample `index`, the sample's position in its pixel, for a
    /// caller that knows it is at dimension 0: no dispatch on the dimension and the base.
    #[inline]
    fn position_in_pixel(&self, index: u64) -> Vec2 {
        Vec2::new(
            self.pixel_dimension::<0>(index),
            self.pixel_dimension::<1>(index),
        )
    }

    /// Dimension `DIM` (0 or 1) of global sample `index`: the radical inverse, in base 2 or
    /// 3, of the index without its digits that pick the pixel.
    #[inline(always)]
    fn pixel_dimension<const DIM: usize>(&self, index: u64) -> f32 {
        if self.sample_at_pixel_center {
            0.5
        } else if DIM == 0 {
            radical_inverse(0, index >> self.base_exponents[0])
        } else {
            self.tables
                .pairs
                .radical_inverse_base_3(index / self.base_scales[1] as u64)
        }
    }

    /// Dimensions `dim` and `dim + 1` of global sample `index`; dimensions 0 and 1 without
    /// a dispatch on the dimension.
    #[inline]
    fn sample_pair(&self, index: u64, dim: usize) -> Vec2 {
        if dim == 0 {
            return self.position_in_pixel(index);
        }
        Vec2::new(
            self.sample_dimension(index, dim),
            self.sample_dimension(index, dim + 1),
        )
    }

    /// Dimension `dim` of global sample `index`.
    ///
    /// pbrt-v3 aborts past dimension 999 (no more permutations); here such dimensions wrap
    /// around onto dimensions 2..999.
    fn sample_dimension(&self, index: u64, dim: usize) -> f32 {
        match dim {
            0 => self.pixel_dimension::<0>(index),
            1 => self.pixel_dimension::<1>(index),
            _ => {
                let dim = if dim < PRIME_TABLE_SIZE {
                    dim
                } else {
                    2 + (dim - 2) % (PRIME_TABLE_SIZE - 2)
                };
                let start = prime_sum(dim) as usize;
                let perm = &self.tables.permutations(dim)[start..];
                self.tables
                    .pairs
                    .scrambled_radical_inverse(dim, index, perm)
            }
        }
    }
}

/// `Sampler "sobol"`.
#[derive(Clone, Debug)]
pub struct SobolSampler {
    global: GlobalState,
    bounds_min: IVec2,
    resolution: f32,
    indexer: SobolIntervalToIndex,
    seed: u64,
}

impl SobolSampler {
    fn index_for_sample(&self, sample_num: u64) -> u64 {
        self.indexer
            .index(sample_num, self.global.pixel - self.bounds_min)
    }

    /// Dimensions `dim` and `dim + 1` of Sobol' sample `index`.
    #[inline]
    fn sample_pair(&self, index: u64, dim: usize) -> Vec2 {
        Vec2::new(
            self.sample_dimension(index, dim),
            self.sample_dimension(index, dim + 1),
        )
    }

    /// Dimension `dim` of Sobol' sample `index`; the first two are mapped into the pixel.
    ///
    /// pbrt-v3 aborts past dimension 1023; here such dimensions wrap onto 2..1023 with an
    /// XOR scramble derived from the wrap count. A nonzero `--seed` XOR-scrambles dimensions
    /// from 2 on (dimensions 0 and 1 must stay unscrambled to stay in the pixel).
    fn sample_dimension(&self, index: u64, dim: usize) -> f32 {
        let (d, mut scramble) = if dim < NUM_SOBOL_DIMENSIONS {
            (dim, 0u32)
        } else {
            let wraps = (dim - 2) / (NUM_SOBOL_DIMENSIONS - 2);
            (
                2 + (dim - 2) % (NUM_SOBOL_DIMENSIONS - 2),
                splitmix64(wraps as u64) as u32,
            )
        };
        if self.seed != 0 && d >= 2 {
            scramble ^= splitmix64(mix_seed(d as u64, self.seed)) as u32;
        }
        let mut s = sobol_sample(index, d, scramble);
        if d < 2 {
            s = s * self.resolution + self.bounds_min[d] as f32;
            s = (s - self.global.pixel[d] as f32).clamp(0.0, ONE_MINUS_EPSILON);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balanced_grids_are_exact_and_near_square() {
        assert_eq!(balanced_grid(16), Some((4, 4)));
        assert_eq!(balanced_grid(18), Some((6, 3)));
        assert_eq!(balanced_grid(20), Some((5, 4)));
        assert_eq!(balanced_grid(2), Some((2, 1)));
        assert_eq!(balanced_grid(1), Some((1, 1)));
        assert_eq!(balanced_grid(0), None);
        assert_eq!(balanced_grid(17), None);
        assert_eq!(balanced_grid(14), None); // 7 x 2 is too long
        for n in 1..2000 {
            if let Some((x, y)) = balanced_grid(n) {
                assert!(x * y == n && y <= x && x <= 2 * y, "{n}: {x} x {y}");
            } else {
                assert!(
                    (1..=n).all(|y| n % y != 0 || !(y <= n / y && n / y <= 2 * y)),
                    "{n} has a grid"
                );
            }
        }
    }
    use crate::lowdiscrepancy::{multiply_generator, prime_sum, scrambled_radical_inverse};

    fn all_samplers(seed: u64) -> Vec<Sampler> {
        let (lo, hi) = (IVec2::ZERO, IVec2::new(16, 8));
        vec![
            Sampler::random(8, seed),
            Sampler::stratified(2, 3, true, 4, seed),
            Sampler::halton(8, lo, hi, false, seed).0,
            Sampler::sobol(8, lo, hi, seed).0,
            Sampler::zero_two(8, 4, seed).0,
            Sampler::max_min_dist(8, 4, seed).0,
        ]
    }

    /// Every value a pixel hands out: per sample, a camera sample and `extra` 2D + 1D pairs.
    fn pixel_values(s: &mut Sampler, p: IVec2, extra: usize) -> Vec<f32> {
        let mut out = Vec::new();
        s.start_pixel(p);
        loop {
            let cs = s.get_camera_sample(p);
            let off = cs.p_film - p.as_vec2();
            out.extend([off.x, off.y, cs.time, cs.p_lens.x, cs.p_lens.y]);
            for _ in 0..extra {
                let u = s.get_2d();
                out.extend([u.x, u.y, s.get_1d()]);
            }
            if !s.start_next_sample() {
                break;
            }
        }
        out
    }

    /// [`pixel_values`] with the camera samples read ahead, `batch` samples at a time, as
    /// the render loop reads them when [`Sampling::camera_samples_read_ahead`] allows.
    fn pixel_values_read_ahead(s: &mut Sampler, p: IVec2, extra: usize, batch: u64) -> Vec<f32> {
        let mut out = Vec::new();
        s.start_pixel(p);
        let spp = s.samples_per_pixel();
        for first in (0..spp).step_by(batch as usize) {
            let samples: Vec<u64> = (first..(first + batch).min(spp)).collect();
            let camera: Vec<CameraSample> = samples
                .iter()
                .map(|&i| {
                    s.set_sample_number(i);
                    s.get_camera_sample(p)
                })
                .collect();
            for (&i, cs) in samples.iter().zip(camera) {
                s.set_sample_number(i);
                s.skip_camera_sample();
                let off = cs.p_film - p.as_vec2();
                out.extend([off.x, off.y, cs.time, cs.p_lens.x, cs.p_lens.y]);
                for _ in 0..extra {
                    let u = s.get_2d();
                    out.extend([u.x, u.y, s.get_1d()]);
                }
            }
        }
        out
    }

    /// `skip_2d_n(n)` (and so `skip_2d`) leaves every sampler where reading `n` 2D values
    /// does, inside the pixel samplers' tables and past them.
    #[test]
    fn skipping_several_2d_samples_is_skipping_each() {
        for (mut a, mut b) in all_samplers(3).into_iter().zip(all_samplers(3)) {
            let p = IVec2::new(5, 2);
            a.start_pixel(p);
            b.start_pixel(p);
            let mut values = 0;
            for n in [0, 1, 2, 3, 2, 5] {
                a.skip_2d_n(n);
                (0..n).for_each(|_| {
                    b.get_2d();
                });
                let (u, v) = (a.get_2d(), b.get_2d());
                assert_eq!(
                    u.to_array().map(f32::to_bits),
                    v.to_array().map(f32::to_bits)
                );
                values += usize::from(u != Vec2::ZERO);
            }
            assert!(values > 3, "{a:?}");
        }
    }

    #[test]
    fn camera_samples_read_ahead_give_the_same_values() {
        let (lo, hi) = (IVec2::ZERO, IVec2::new(16, 8));
        let mut samplers = all_samplers(0);
        samplers.extend(all_samplers(7));
        // Pixel samplers with one table dimension draw the lens sample from their generator
        samplers.push(Sampler::stratified(3, 3, true, 1, 0));
        samplers.push(Sampler::zero_two(8, 1, 0).0);
        samplers.push(Sampler::halton(9, lo, hi, true, 0).0);
        for s in samplers {
            let ahead = s.camera_samples_read_ahead();
            let expected = !matches!(s, Sampler::Random(_))
                && !matches!(&s, Sampler::Stratified(t) if t.pixel.n_dimensions < 2)
                && !matches!(&s, Sampler::ZeroTwo(t) if t.pixel.n_dimensions < 2);
            assert_eq!(ahead, expected, "{s:?}");
            for p in [IVec2::new(0, 0), IVec2::new(5, 7)] {
                let in_order = pixel_values(&mut s.clone_seeded(3), p, 6);
                for batch in [1, 3, 8] {
                    let read_ahead = pixel_values_read_ahead(&mut s.clone_seeded(3), p, 6, batch);
                    // Whether the values agree is what the read-ahead check promises
                    // (where it says no, reading the camera sample twice draws twice)
                    assert_eq!(in_order == read_ahead, ahead, "{s:?} batch {batch}");
                }
            }
        }
    }

    #[test]
    fn values_in_unit_interval() {
        for seed in [0, 9] {
            for s in all_samplers(seed) {
                let mut t = s.clone_seeded(3);
                for p in [IVec2::new(0, 0), IVec2::new(5, 7), IVec2::new(15, 1)] {
                    for v in pixel_values(&mut t, p, 12) {
                        assert!((0.0..1.0).contains(&v), "{v} from {s:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn loops_visit_exactly_spp_samples() {
        for s in all_samplers(0) {
            let mut t = s.clone_seeded(0);
            for p in [IVec2::new(0, 0), IVec2::new(3, 4)] {
                t.start_pixel(p);
                let mut n = 1;
                while t.start_next_sample() {
                    n += 1;
                }
                assert_eq!(n, s.samples_per_pixel());
            }
        }
        assert_eq!(Sampler::stratified(2, 3, true, 4, 0).samples_per_pixel(), 6);
        let (z, w) = Sampler::zero_two(12, 4, 0);
        assert_eq!(z.samples_per_pixel(), 16);
        assert!(w.unwrap().contains("from 12 to 16"));
        let (m, w) = Sampler::max_min_dist(5, 4, 0);
        assert_eq!(m.samples_per_pixel(), 8);
        assert!(w.is_some());
        let (so, w) = Sampler::sobol(3, IVec2::ZERO, IVec2::new(4, 4), 0);
        assert_eq!(so.samples_per_pixel(), 4);
        assert!(w.is_some());
        assert!(Sampler::sobol(4, IVec2::ZERO, IVec2::new(4, 4), 0)
            .1
            .is_none());
        assert!(Sampler::halton(7, IVec2::ZERO, IVec2::new(4, 4), false, 0)
            .1
            .is_none());
        let mut s = Sampler::halton(4, IVec2::ZERO, IVec2::new(4, 4), false, 0).0;
        s.start_pixel(IVec2::ZERO);
        assert!(s.set_sample_number(3));
        assert!(!s.set_sample_number(4));
    }

    #[test]
    fn deterministic_and_clones_independent() {
        for (a, b) in all_samplers(0).into_iter().zip(all_samplers(0)) {
            let p = IVec2::new(2, 3);
            let va = pixel_values(&mut a.clone_seeded(4), p, 6);
            let vb = pixel_values(&mut b.clone_seeded(4), p, 6);
            assert_eq!(va, vb);
            let other = pixel_values(&mut a.clone_seeded(5), p, 6);
            match a {
                // Deterministic samplers ignore the clone seed, as in pbrt-v3.
                Sampler::Halton(_) | Sampler::Sobol(_) => {
                    assert_eq!(va, other);
                    let mut t = a.clone();
                    assert_eq!(pixel_values(&mut t, p, 6), pixel_values(&mut t, p, 6));
                }
                _ => assert_ne!(va, other, "{a:?}"),
            }
        }
    }

    #[test]
    fn nonzero_seed_changes_streams() {
        let p = IVec2::new(1, 1);
        for (a, b) in all_samplers(0).into_iter().zip(all_samplers(77)) {
            let va = pixel_values(&mut a.clone_seeded(2), p, 4);
            let vb = pixel_values(&mut b.clone_seeded(2), p, 4);
            assert_ne!(va, vb, "{a:?}");
            let again = pixel_values(&mut all_samplers(77)[0].clone_seeded(2), p, 4);
            if matches!(b, Sampler::Random(_)) {
                assert_eq!(vb, again);
            }
        }
    }

    #[test]
    fn random_matches_pbrt_stream() {
        let mut s = Sampler::random(4, 0).clone_seeded(6);
        let mut rng = Rng::with_sequence(6);
        s.start_pixel(IVec2::new(10, 20));
        let cs = s.get_camera_sample(IVec2::new(10, 20));
        let (a, b, c, d, e) = (
            rng.uniform_f32(),
            rng.uniform_f32(),
            rng.uniform_f32(),
            rng.uniform_f32(),
            rng.uniform_f32(),
        );
        assert_eq!(cs.p_film, Vec2::new(10.0 + a, 20.0 + b));
        assert_eq!(cs.time, c);
        assert_eq!(cs.p_lens, Vec2::new(d, e));
    }

    #[test]
    fn stratified_draw_order_by_hand() {
        // One sample, one dimension: StartPixel draws [1D jitter, shuffle, jx, jy, shuffle];
        // the lens sample is past the tables and falls back to two draws in GCC order.
        let mut s = Sampler::stratified(1, 1, true, 1, 0).clone_seeded(11);
        let mut rng = Rng::with_sequence(11);
        let d: Vec<f32> = (0..7).map(|_| rng.uniform_f32()).collect();
        s.start_pixel(IVec2::ZERO);
        let cs = s.get_camera_sample(IVec2::ZERO);
        assert_eq!(cs.time, d[0]);
        assert_eq!(cs.p_film, Vec2::new(d[2], d[3]));
        let lens = if PIXEL_SAMPLER_FALLBACK_Y_DRAWN_FIRST {
            Vec2::new(d[6], d[5])
        } else {
            Vec2::new(d[5], d[6])
        };
        assert_eq!(cs.p_lens, lens);
    }

    #[test]
    fn stratified_one_sample_per_stratum() {
        for jitter in [true, false] {
            let (nx, ny) = (4usize, 3usize);
            let mut s = Sampler::stratified(nx as u32, ny as u32, jitter, 3, 0).clone_seeded(1);
            s.start_pixel(IVec2::new(4, 4));
            let mut cells = vec![[0u32; 3]; nx * ny];
            let mut strata = vec![[0u32; 3]; nx * ny];
            loop {
                for d in 0..3 {
                    let u = s.get_2d();
                    cells[(u.y * ny as f32) as usize * nx + (u.x * nx as f32) as usize][d] += 1;
                    let v = s.get_1d();
                    strata[(v * (nx * ny) as f32) as usize][d] += 1;
                    if !jitter {
                        let fx = u.x * nx as f32 - (u.x * nx as f32).floor();
                        assert!((fx - 0.5).abs() < 1e-5);
                    }
                }
                if !s.start_next_sample() {
                    break;
                }
            }
            assert!(cells.iter().all(|c| *c == [1, 1, 1]));
            assert!(strata.iter().all(|c| *c == [1, 1, 1]));
        }
    }

    /// Samples from permutations made for the first bases only are those from all of them,
    /// in the reserved dimensions and past them (where the rest are made when first read).
    #[test]
    fn halton_reserved_dimensions_give_the_same_samples() {
        let res = IVec2::new(40, 30);
        let (mut reserved, _) = Sampler::halton(4, IVec2::ZERO, res, false, 0);
        reserved.reserve_dimensions(40);
        let (mut all, _) = Sampler::halton(4, IVec2::ZERO, res, false, 0);
        all.reserve_dimensions(PRIME_TABLE_SIZE);
        let (Sampler::Halton(r), Sampler::Halton(a)) = (&reserved, &all) else {
            unreachable!()
        };
        assert_eq!(r.tables.bases, 40);
        for index in [0, 1, 7, 1234, 98765] {
            for dim in 0..40 {
                assert_eq!(
                    r.sample_dimension(index, dim),
                    a.sample_dimension(index, dim)
                );
            }
        }
        assert!(!reserved.read_past_reserve());
        for index in [0, 1, 7, 1234, 98765] {
            for dim in (40..1200).step_by(7) {
                assert_eq!(
                    r.sample_dimension(index, dim),
                    a.sample_dimension(index, dim)
                );
            }
        }
        assert!(reserved.read_past_reserve());
    }

    #[test]
    fn halton_camera_samples_match_radical_inverses() {
        // 256x256 image: pbrt-v3 scales base 2 to 128 = 2^7 and base 3 to 243 = 3^5, so the
        // stride is 31104 and pixel (0,0) takes global indices i * 31104.
        let (s, _) = Sampler::halton(16, IVec2::ZERO, IVec2::splat(256), false, 0);
        let perms = compute_radical_inverse_permutations(&mut Rng::new(), PRIME_TABLE_SIZE);
        let mut t = s.clone_seeded(0);
        t.start_pixel(IVec2::ZERO);
        for i in 0..16u64 {
            let cs = t.get_camera_sample(IVec2::ZERO);
            let idx = i * 128 * 243;
            let x = radical_inverse(0, i * 243);
            let y = radical_inverse(1, i * 128);
            assert_eq!(cs.p_film, Vec2::new(x, y), "sample {i}");
            let scrambled =
                |d: usize| scrambled_radical_inverse(d, idx, &perms[prime_sum(d) as usize..]);
            assert_eq!(cs.time, scrambled(2));
            assert_eq!(cs.p_lens, Vec2::new(scrambled(3), scrambled(4)));
            // The next 2D request starts at dimension 4 and so jumps to 5.
            let u = t.get_2d();
            assert_eq!(u, Vec2::new(scrambled(5), scrambled(6)));
            assert_eq!(t.get_1d(), scrambled(7));
            t.start_next_sample();
        }
    }

    #[test]
    fn halton_pixels_get_their_own_points() {
        // Each pixel's global indices put the full Halton point inside that pixel.
        let (s, _) = Sampler::halton(4, IVec2::ZERO, IVec2::new(100, 60), false, 0);
        let mut t = s.clone_seeded(0);
        for p in [
            IVec2::new(0, 0),
            IVec2::new(3, 5),
            IVec2::new(99, 59),
            IVec2::new(64, 1),
        ] {
            t.start_pixel(p);
            for _ in 0..4 {
                let cs = t.get_camera_sample(p);
                let Sampler::Halton(h) = &t else {
                    unreachable!()
                };
                let idx = h.global.interval_sample_index;
                // 100 -> 128 = 2^7, 60 -> 81 = 3^4.
                let gx = radical_inverse(0, idx) as f64 * 128.0;
                let gy = radical_inverse(1, idx) as f64 * 81.0;
                assert_eq!((gx as i32, gy as i32), (p.x, p.y));
                assert!((gx - f64::from(p.x) - f64::from(cs.p_film.x - p.x as f32)).abs() < 1e-4);
                t.start_next_sample();
            }
        }
        let (c, _) = Sampler::halton(4, IVec2::ZERO, IVec2::new(8, 8), true, 0);
        let mut c = c.clone_seeded(0);
        c.start_pixel(IVec2::new(2, 2));
        assert_eq!(
            c.get_camera_sample(IVec2::new(2, 2)).p_film,
            Vec2::splat(2.5)
        );
    }

    fn assert_02_net(points: &[Vec2]) {
        let n = points.len();
        let k = n.trailing_zeros();
        for split in 0..=k {
            let (nx, ny) = (1usize << split, 1usize << (k - split));
            let mut seen = vec![false; n];
            for p in points {
                let cell = (p.x * nx as f32) as usize * ny + (p.y * ny as f32) as usize;
                assert!(!seen[cell], "two points in one {nx}x{ny} box");
                seen[cell] = true;
            }
        }
    }

    #[test]
    fn zero_two_pixel_samples_are_02_nets() {
        let (s, _) = Sampler::zero_two(16, 2, 0);
        let mut t = s.clone_seeded(8);
        t.start_pixel(IVec2::new(7, 7));
        let (mut film, mut lens, mut times) = (vec![], vec![], vec![]);
        loop {
            let cs = t.get_camera_sample(IVec2::new(7, 7));
            film.push(cs.p_film - Vec2::splat(7.0));
            lens.push(cs.p_lens);
            times.push(cs.time);
            if !t.start_next_sample() {
                break;
            }
        }
        assert_02_net(&film);
        assert_02_net(&lens);
        let mut strata: Vec<usize> = times.iter().map(|t| (t * 16.0) as usize).collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..16).collect::<Vec<_>>());
    }

    #[test]
    fn max_min_dist_film_points_are_the_matrix_points() {
        let (s, _) = Sampler::max_min_dist(16, 2, 0);
        let mut t = s.clone_seeded(2);
        t.start_pixel(IVec2::ZERO);
        let mut film = vec![];
        loop {
            film.push(t.get_camera_sample(IVec2::ZERO).p_film);
            if !t.start_next_sample() {
                break;
            }
        }
        let mut expected: Vec<(u32, u32)> = (0..16u32)
            .map(|i| {
                let y = multiply_generator(&C_MAX_MIN_DIST[4], i) as f32 * 2f32.powi(-32);
                ((i as f32 / 16.0).to_bits(), y.to_bits())
            })
            .collect();
        let mut got: Vec<(u32, u32)> = film
            .iter()
            .map(|p| (p.x.to_bits(), p.y.to_bits()))
            .collect();
        expected.sort_unstable();
        got.sort_unstable();
        assert_eq!(got, expected);
    }

    #[test]
    fn halton_position_in_pixel_is_its_first_two_dimensions() {
        let mut rng = Rng::with_sequence(9);
        for (res, center) in [
            (IVec2::new(400, 400), false),
            (IVec2::new(7, 300), false),
            (IVec2::new(1, 1), false),
            (IVec2::new(640, 480), true),
        ] {
            let h = HaltonSampler::new(16, res, center, 0);
            for k in 0..5000u64 {
                let index = if k < 100 {
                    k
                } else {
                    (u64::from(rng.uniform_u32()) << 8) | u64::from(rng.uniform_u32() >> 24)
                };
                // The position get_2d reads at dimension 0, against the dimension-by-dimension
                // path and pbrt-v3's generic radical inverse
                let p = h.position_in_pixel(index);
                let want = [h.sample_dimension(index, 0), h.sample_dimension(index, 1)];
                if !center {
                    let generic = [
                        radical_inverse(0, index >> h.base_exponents[0]),
                        radical_inverse(1, index / h.base_scales[1] as u64),
                    ];
                    assert_eq!(want.map(f32::to_bits), generic.map(f32::to_bits), "{index}");
                }
                assert_eq!(
                    p.to_array().map(f32::to_bits),
                    want.map(f32::to_bits),
                    "{index}"
                );
            }
        }
    }

    #[test]
    fn sobol_samples_stay_in_pixel_and_form_nets() {
        let (s, _) = Sampler::sobol(16, IVec2::ZERO, IVec2::new(4, 3), 0);
        let mut t = s.clone_seeded(0);
        for p in [IVec2::new(0, 0), IVec2::new(1, 2), IVec2::new(3, 2)] {
            t.start_pixel(p);
            let mut offsets = vec![];
            loop {
                let cs = t.get_camera_sample(p);
                let off = cs.p_film - p.as_vec2();
                assert!(off.cmpge(Vec2::ZERO).all() && off.cmplt(Vec2::ONE).all());
                offsets.push(off);
                if !t.start_next_sample() {
                    break;
                }
            }
            assert_02_net(&offsets);
        }
        // Sample 0 of pixel (0,0) is the sequence's first point: dims 2.. are all zero.
        t.start_pixel(IVec2::ZERO);
        let cs = t.get_camera_sample(IVec2::ZERO);
        assert_eq!(
            (cs.p_film, cs.time, cs.p_lens),
            (Vec2::ZERO, 0.0, Vec2::ZERO)
        );
    }

    #[test]
    fn high_dimensions_fall_back_without_panicking() {
        let lo = IVec2::ZERO;
        for s in [
            Sampler::halton(2, lo, IVec2::splat(4), false, 0).0,
            Sampler::sobol(2, lo, IVec2::splat(4), 0).0,
        ] {
            let mut t = s.clone_seeded(0);
            t.start_pixel(IVec2::ONE);
            t.start_next_sample();
            for _ in 0..1100 {
                let v = t.get_1d();
                assert!((0.0..=1.0).contains(&v));
            }
        }
    }
}
