//! The film: pbrt-v3's filter-weighted image reconstruction (`src/core/film.{h,cpp}`).
//!
//! ```text
//! Film "image" "integer xresolution" [400] "integer yresolution" [400]
//!     "string filename" ["out.exr"] "float cropwindow" [0.25 0.75 0 1]
//!     "float scale" [1] "float diagonal" [35] "float maxsampleluminance" [1e30]
//! PixelFilter "gaussian" "float xwidth" [2] "float ywidth" [2]
//! ```
//!
//! Rendering works on tiles, as in pbrt-v3: the renderer asks for a [`FilmTile`] covering a
//! block of sample positions ([`Film::tile`]), adds radiance samples to it
//! ([`FilmTile::add_sample`]) and hands it back ([`Film::merge_tile`]). A sample adds
//! `filter(offset) * weight * L` and `filter(offset)` to every pixel within the filter radius,
//! with the filter looked up in the same 16x16 table and with the same index arithmetic as
//! pbrt-v3, so the reconstructed image matches pbrt-v3's to float rounding.
//!
//! Storage follows pbrt-v3 built with `RGBSpectrum` and `Float = float`: tiles keep `f32` RGB
//! sums, the film keeps `f32` XYZ sums (each merged tile pixel is converted RGB to XYZ as
//! pbrt-v3's `MergeFilmTile` does) and [`Film::image`] converts back to RGB. Keeping pbrt-v3's
//! precision and its RGB to XYZ to RGB round trip is deliberate: it reproduces pbrt-v3's
//! rounding instead of being "more accurate" than the reference. Merging is a plain sum per
//! pixel, so merging tiles in a fixed order gives a bit-identical image whatever the thread
//! count.
//!
//! Optionally ([`Film::with_variance`]) the film also keeps, per pixel and in `f64`, the sums
//! over every sample that reaches the pixel through the filter that give the variance of the
//! pixel's filter-weighted mean ([`Film::variance_image`], [`Film::sample_count_image`]), for
//! the statistical golden tests. A pixel value is the ratio estimator
//! `mu = sum(w_i y_i) / sum(w_i)` (filter weights `w_i`, camera-weighted radiance `y_i`); to
//! first order (the delta method) its variance is `sum(w_i^2 (y_i - mu)^2) / (sum w_i)^2`, which
//! needs `sum w`, `sum w^2`, `sum w y`, `sum w^2 y` and `sum w^2 y^2`.

use glam::{IVec2, Vec2, Vec3, Vec4};

use crate::filters::{validate_radius, Filter};
use crate::imageio::Image;

/// Width of pbrt-v3's tabulated filter (`filterTableWidth`).
pub const FILTER_TABLE_WIDTH: usize = 16;

/// Largest accepted resolution per side.
pub const MAX_RESOLUTION: i32 = 65536;

/// Largest accepted pixel count (2^28, about 268 megapixels).
pub const MAX_PIXELS: i64 = 1 << 28;

/// pbrt-v3's "float diagonal" default, in millimetres.
pub const DEFAULT_DIAGONAL_MM: f32 = 35.0;

/// pbrt-v3's `CreateFilm` defaults for the `Film "image"` parameters.
pub mod defaults {
    /// `"integer xresolution"`.
    pub const XRESOLUTION: i32 = 1280;
    /// `"integer yresolution"`.
    pub const YRESOLUTION: i32 = 720;
    /// `"string filename"`.
    pub const FILENAME: &str = "pbrt.exr";
    /// `"float cropwindow"` `[x0 x1 y0 y1]`.
    pub const CROP_WINDOW: [f32; 4] = [0.0, 1.0, 0.0, 1.0];
    /// `"float scale"`.
    pub const SCALE: f32 = 1.0;
    /// `"float maxsampleluminance"`: no clamping.
    pub const MAX_SAMPLE_LUMINANCE: f32 = f32::INFINITY;
    /// `"float diagonal"`, in millimetres.
    pub const DIAGONAL_MM: f32 = super::DEFAULT_DIAGONAL_MM;
}

/// Longest span of pixels one sample can touch along an axis: `2 * MAX_RADIUS + 1`, plus slack.
const MAX_FOOTPRINT: usize = 2 * crate::filters::MAX_RADIUS as usize + 2;
/// Pixels per side below which a sample's offset tables use a small array.
const SMALL_FOOTPRINT: usize = 16;

/// An integer rectangle `[min, max)`, pbrt's `Bounds2i` (max exclusive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bounds2i {
    pub min: IVec2,
    pub max: IVec2,
}

impl Bounds2i {
    #[must_use]
    pub fn new(min: IVec2, max: IVec2) -> Bounds2i {
        Bounds2i { min, max }
    }

    /// Columns covered; 0 if empty.
    #[must_use]
    pub fn width(&self) -> i32 {
        (i64::from(self.max.x) - i64::from(self.min.x)).clamp(0, i64::from(i32::MAX)) as i32
    }

    /// Rows covered; 0 if empty.
    #[must_use]
    pub fn height(&self) -> i32 {
        (i64::from(self.max.y) - i64::from(self.min.y)).clamp(0, i64::from(i32::MAX)) as i32
    }

    /// Number of pixels; 0 if empty.
    #[must_use]
    pub fn area(&self) -> i64 {
        i64::from(self.width()) * i64::from(self.height())
    }

    /// True when no pixel is inside.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.max.x <= self.min.x || self.max.y <= self.min.y
    }

    /// The overlap of two rectangles (possibly empty, with `max < min`).
    #[must_use]
    pub fn intersect(&self, o: &Bounds2i) -> Bounds2i {
        Bounds2i {
            min: self.min.max(o.min),
            max: self.max.min(o.max),
        }
    }

    /// True if `p` is inside (pbrt's `InsideExclusive`).
    #[must_use]
    pub fn contains(&self, p: IVec2) -> bool {
        p.x >= self.min.x && p.x < self.max.x && p.y >= self.min.y && p.y < self.max.y
    }

    /// Row-major offset of `p` (which must be inside).
    fn offset(&self, p: IVec2) -> usize {
        debug_assert!(self.contains(p));
        ((p.x - self.min.x) + (p.y - self.min.y) * self.width()) as usize
    }
}

/// Running per-pixel sums for the variance of the filter-weighted pixel mean: over every sample
/// `i` reaching the pixel with filter weight `w_i` and value `y_i` (radiance after the
/// `maxsampleluminance` clamp, times the camera ray weight), `sum w`, `sum w^2`, `sum w y`,
/// `sum w^2 y` and `sum w^2 y^2`, per channel where `y` appears.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct PixelStats {
    sum_w: f64,
    sum_w2: f64,
    sum_wy: [f64; 3],
    sum_w2y: [f64; 3],
    sum_w2y2: [f64; 3],
}

impl PixelStats {
    fn add(&mut self, w: f32, y: [f32; 3]) {
        let w = f64::from(w);
        let w2 = w * w;
        self.sum_w += w;
        self.sum_w2 += w2;
        for (c, v) in y.into_iter().enumerate() {
            let v = f64::from(v);
            self.sum_wy[c] += w * v;
            self.sum_w2y[c] += w2 * v;
            self.sum_w2y2[c] += w2 * v * v;
        }
    }

    fn merge(&mut self, o: &PixelStats) {
        self.sum_w += o.sum_w;
        self.sum_w2 += o.sum_w2;
        for c in 0..3 {
            self.sum_wy[c] += o.sum_wy[c];
            self.sum_w2y[c] += o.sum_w2y[c];
            self.sum_w2y2[c] += o.sum_w2y2[c];
        }
    }

    /// Kish's effective sample count `(sum w)^2 / sum w^2`: the number of equally weighted
    /// samples whose mean would have the same variance. It equals the sample count for the box
    /// filter; 0 without samples.
    fn effective_count(&self) -> f64 {
        if self.sum_w2 > 0.0 {
            self.sum_w * self.sum_w / self.sum_w2
        } else {
            0.0
        }
    }

    /// Delta-method variance of the ratio estimator `sum(w y) / sum(w)`, with the small-sample
    /// factor `n / (n - 1)` for the effective count `n` (so that for equal weights it is the
    /// usual `s^2 / n`). 0 when `n <= 1`.
    fn estimator_variance(&self) -> [f64; 3] {
        let n = self.effective_count();
        if n <= 1.0 || self.sum_w == 0.0 {
            return [0.0; 3];
        }
        std::array::from_fn(|c| {
            let mu = self.sum_wy[c] / self.sum_w;
            // sum w^2 (y - mu)^2, expanded
            let ss = self.sum_w2y2[c] - 2.0 * mu * self.sum_w2y[c] + mu * mu * self.sum_w2;
            (ss.max(0.0) / (self.sum_w * self.sum_w) * n / (n - 1.0)).max(0.0)
        })
    }
}

/// A film pixel: pbrt-v3's `Film::Pixel` without the splat sums (the Whitted integrator never
/// splats).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Pixel {
    xyz: [f32; 3],
    filter_weight_sum: f32,
}

/// A tile pixel: pbrt-v3's `FilmTilePixel` with an RGB spectrum, its weighted RGB sums and
/// filter weight sum in one vector (lanes r, g, b, weight), so a sample updates them in one
/// multiply-add.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct TilePixel {
    sums: Vec4,
}

impl TilePixel {
    fn contrib_sum(&self) -> [f32; 3] {
        self.sums.truncate().to_array()
    }

    fn filter_weight_sum(&self) -> f32 {
        self.sums.w
    }
}

/// The image being rendered: pbrt-v3's `Film`.
#[derive(Clone, Debug)]
pub struct Film {
    full_resolution: IVec2,
    diagonal: f32,
    filter: Filter,
    filename: String,
    cropped_pixel_bounds: Bounds2i,
    pixels: Vec<Pixel>,
    filter_table: [f32; FILTER_TABLE_WIDTH * FILTER_TABLE_WIDTH],
    scale: f32,
    max_sample_luminance: f32,
    stats: Option<Vec<PixelStats>>,
}

/// A pixel coordinate from `p`, which holds integers within a tile's bounds.
#[inline(always)]
fn to_pixel(p: Vec2) -> IVec2 {
    debug_assert!(p.is_finite() && p.abs().max_element() <= (1 << 24) as f32);
    // SAFETY: the caller's integers are finite and far inside i32's range (the film is at
    // most MAX_RESOLUTION wide, its filter at most MAX_RADIUS), so the conversion is exact
    unsafe { IVec2::new(p.x.to_int_unchecked::<i32>(), p.y.to_int_unchecked::<i32>()) }
}

/// pbrt's `RGBSpectrum::y()`: luminance with the sRGB/Rec.709 Y weights.
#[must_use]
pub fn luminance(l: Vec3) -> f32 {
    0.212_671 * l.x + 0.715_16 * l.y + 0.072_169 * l.z
}

/// pbrt's `RGBToXYZ`.
#[must_use]
pub fn rgb_to_xyz(rgb: [f32; 3]) -> [f32; 3] {
    [
        0.412_453 * rgb[0] + 0.357_58 * rgb[1] + 0.180_423 * rgb[2],
        0.212_671 * rgb[0] + 0.715_16 * rgb[1] + 0.072_169 * rgb[2],
        0.019_334 * rgb[0] + 0.119_193 * rgb[1] + 0.950_227 * rgb[2],
    ]
}

/// pbrt's `XYZToRGB`.
#[must_use]
pub fn xyz_to_rgb(xyz: [f32; 3]) -> [f32; 3] {
    [
        3.240_479 * xyz[0] - 1.537_15 * xyz[1] - 0.498_535 * xyz[2],
        -0.969_256 * xyz[0] + 1.875_991 * xyz[1] + 0.041_556 * xyz[2],
        0.055_648 * xyz[0] - 0.204_043 * xyz[1] + 1.057_311 * xyz[2],
    ]
}

impl Film {
    /// Creates the film; pbrt-v3's `Film::Film` plus the checks pbrt-v3 lacks.
    ///
    /// `crop` is `"float cropwindow" [x0 x1 y0 y1]` in NDC; like pbrt-v3's `CreateFilm` each pair
    /// is ordered and clamped to `[0, 1]`. Returns `Err` (before allocating) for non-positive or
    /// absurd resolutions (more than 65536 per side or 2^28 pixels), NaN or empty crop windows,
    /// invalid filter radii, and a non-finite `scale`. `max_sample_luminance` is
    /// `f32::INFINITY` for pbrt's default (no clamping); NaN is refused.
    pub fn new(
        full_resolution: IVec2,
        crop: [f32; 4],
        filter: Filter,
        filename: String,
        scale: f32,
        max_sample_luminance: f32,
    ) -> Result<Film, String> {
        let (xres, yres) = (full_resolution.x, full_resolution.y);
        if xres <= 0 || yres <= 0 {
            return Err(format!("film resolution {xres}x{yres} must be positive"));
        }
        if xres > MAX_RESOLUTION || yres > MAX_RESOLUTION {
            return Err(format!(
                "film resolution {xres}x{yres} is too large (at most {MAX_RESOLUTION} per side)"
            ));
        }
        if i64::from(xres) * i64::from(yres) > MAX_PIXELS {
            return Err(format!(
                "film resolution {xres}x{yres} is too large (at most {MAX_PIXELS} pixels)"
            ));
        }
        if crop.iter().any(|v| v.is_nan()) {
            return Err(format!("\"cropwindow\" {crop:?} contains NaN"));
        }
        validate_radius(filter.radius())?;
        if !scale.is_finite() {
            return Err(format!("film \"scale\" {scale} must be finite"));
        }
        if max_sample_luminance.is_nan() {
            return Err("film \"maxsampleluminance\" is NaN".into());
        }

        // Order and clamp the crop window, as pbrt-v3's CreateFilm does
        let (x0, x1) = (crop[0].min(crop[1]), crop[0].max(crop[1]));
        let (y0, y1) = (crop[2].min(crop[3]), crop[2].max(crop[3]));
        let (x0, x1, y0, y1) = (
            x0.clamp(0.0, 1.0),
            x1.clamp(0.0, 1.0),
            y0.clamp(0.0, 1.0),
            y1.clamp(0.0, 1.0),
        );

        // Compute film image bounds
        let res = full_resolution.as_vec2();
        let cropped_pixel_bounds = Bounds2i::new(
            IVec2::new((res.x * x0).ceil() as i32, (res.y * y0).ceil() as i32),
            IVec2::new((res.x * x1).ceil() as i32, (res.y * y1).ceil() as i32),
        );
        if cropped_pixel_bounds.is_empty() {
            return Err(format!(
                "\"cropwindow\" {crop:?} covers no pixel of the {xres}x{yres} film"
            ));
        }

        // Precompute filter weight table
        let radius = filter.radius();
        let mut filter_table = [0.0; FILTER_TABLE_WIDTH * FILTER_TABLE_WIDTH];
        let w = FILTER_TABLE_WIDTH as f32;
        for y in 0..FILTER_TABLE_WIDTH {
            for x in 0..FILTER_TABLE_WIDTH {
                let p = Vec2::new(
                    (x as f32 + 0.5) * radius.x / w,
                    (y as f32 + 0.5) * radius.y / w,
                );
                filter_table[y * FILTER_TABLE_WIDTH + x] = filter.evaluate(p);
            }
        }

        Ok(Film {
            full_resolution,
            diagonal: DEFAULT_DIAGONAL_MM * 0.001,
            filter,
            filename,
            cropped_pixel_bounds,
            pixels: vec![Pixel::default(); cropped_pixel_bounds.area() as usize],
            filter_table,
            scale,
            max_sample_luminance,
            stats: None,
        })
    }

    /// Sets `"float diagonal"` (in millimetres, default 35); used by the realistic camera only.
    #[must_use]
    pub fn with_diagonal(mut self, diagonal_mm: f32) -> Film {
        self.diagonal = diagonal_mm * 0.001;
        self
    }

    /// Turns on the per-pixel sample statistics behind [`Film::variance_image`] and
    /// [`Film::sample_count_image`] (88 extra bytes per pixel, in the film and in each tile,
    /// and a second pass over each sample's filter footprint).
    /// Must be called before tiles are created.
    #[must_use]
    pub fn with_variance(mut self, enabled: bool) -> Film {
        self.stats = enabled.then(|| vec![PixelStats::default(); self.pixels.len()]);
        self
    }

    /// A copy of the film's settings without its pixels: enough to make tiles
    /// ([`Film::tile`]) while the film itself is being merged into.
    #[must_use]
    pub fn without_pixels(&self) -> Film {
        Film {
            full_resolution: self.full_resolution,
            diagonal: self.diagonal,
            filter: self.filter.clone(),
            filename: self.filename.clone(),
            cropped_pixel_bounds: self.cropped_pixel_bounds,
            pixels: Vec::new(),
            filter_table: self.filter_table,
            scale: self.scale,
            max_sample_luminance: self.max_sample_luminance,
            stats: self.stats.as_ref().map(|_| Vec::new()),
        }
    }

    /// True if [`Film::with_variance`] turned the sample statistics on.
    #[must_use]
    pub fn has_variance(&self) -> bool {
        self.stats.is_some()
    }

    /// `"integer xresolution"`, `"integer yresolution"`.
    #[must_use]
    pub fn full_resolution(&self) -> IVec2 {
        self.full_resolution
    }

    /// The pixels actually rendered and written (the crop window in pixels).
    #[must_use]
    pub fn cropped_pixel_bounds(&self) -> Bounds2i {
        self.cropped_pixel_bounds
    }

    /// The film diagonal in metres.
    #[must_use]
    pub fn diagonal(&self) -> f32 {
        self.diagonal
    }

    /// The reconstruction filter.
    #[must_use]
    pub fn filter(&self) -> &Filter {
        &self.filter
    }

    /// `"float scale"`.
    #[must_use]
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// `"string filename"`.
    #[must_use]
    pub fn filename(&self) -> &str {
        &self.filename
    }

    /// The integer pixel area in which camera samples must be taken so every cropped pixel gets
    /// its full filter support (pbrt-v3 `GetSampleBounds`): the cropped bounds grown by the
    /// filter radius, minus the half-pixel offset of pixel centres.
    #[must_use]
    pub fn sample_bounds(&self) -> Bounds2i {
        let r = self.filter.radius();
        let half = Vec2::splat(0.5);
        let min = (self.cropped_pixel_bounds.min.as_vec2() + half - r).floor();
        let max = (self.cropped_pixel_bounds.max.as_vec2() - half + r).ceil();
        Bounds2i::new(min.as_ivec2(), max.as_ivec2())
    }

    /// The physical extent of the film in metres, centred on the origin (pbrt-v3
    /// `GetPhysicalExtent`): `(min, max)` corners.
    #[must_use]
    pub fn physical_extent(&self) -> (Vec2, Vec2) {
        let aspect = self.full_resolution.y as f32 / self.full_resolution.x as f32;
        let x = (self.diagonal * self.diagonal / (1.0 + aspect * aspect)).sqrt();
        let y = aspect * x;
        (Vec2::new(-x / 2.0, -y / 2.0), Vec2::new(x / 2.0, y / 2.0))
    }

    /// A tile for the samples taken in `sample_bounds` (pbrt-v3 `GetFilmTile`): it covers every
    /// cropped pixel those samples can reach through the filter.
    #[must_use]
    pub fn tile(&self, sample_bounds: Bounds2i) -> FilmTile {
        // Bound image pixels that samples in sample_bounds contribute to
        let half = Vec2::splat(0.5);
        let r = self.filter.radius();
        let p0 = (sample_bounds.min.as_vec2() - half - r).ceil().as_ivec2();
        let p1 = ((sample_bounds.max.as_vec2() - half + r).floor() + Vec2::ONE).as_ivec2();
        let pixel_bounds = Bounds2i::new(p0, p1).intersect(&self.cropped_pixel_bounds);
        let n = pixel_bounds.area() as usize;
        FilmTile {
            pixel_bounds,
            filter_radius: r,
            inv_filter_radius: Vec2::new(1.0 / r.x, 1.0 / r.y),
            filter_table: self.filter_table,
            uniform_weight: uniform_weight(&self.filter_table),
            max_sample_luminance: self.max_sample_luminance,
            pixels: vec![TilePixel::default(); n],
            stats: self.stats.as_ref().map(|_| vec![PixelStats::default(); n]),
        }
    }

    /// Adds a finished tile's sums into the film (pbrt-v3 `MergeFilmTile`). Tile pixels outside
    /// the film's cropped bounds are ignored. Merging the same tiles in the same order always
    /// gives the same bits.
    pub fn merge_tile(&mut self, tile: FilmTile) {
        let bounds = tile.pixel_bounds.intersect(&self.cropped_pixel_bounds);
        if bounds.is_empty() {
            return;
        }
        for y in bounds.min.y..bounds.max.y {
            for x in bounds.min.x..bounds.max.x {
                let p = IVec2::new(x, y);
                let ti = tile.pixel_bounds.offset(p);
                let fi = self.cropped_pixel_bounds.offset(p);
                // Merge the tile pixel into the film pixel, converting RGB to XYZ
                let tp = &tile.pixels[ti];
                let xyz = rgb_to_xyz(tp.contrib_sum());
                let fp = &mut self.pixels[fi];
                for (sum, v) in fp.xyz.iter_mut().zip(xyz) {
                    *sum += v;
                }
                fp.filter_weight_sum += tp.filter_weight_sum();
                if let (Some(fs), Some(ts)) = (self.stats.as_mut(), tile.stats.as_ref()) {
                    fs[fi].merge(&ts[ti]);
                }
            }
        }
    }

    /// The final image over the cropped bounds, top row first (pbrt-v3 `WriteImage`'s pixel
    /// math): XYZ to RGB, divide by the filter weight sum when it is non-zero, clamp negatives
    /// (and NaN) to 0, multiply by `scale`.
    #[must_use]
    pub fn image(&self) -> Image {
        let b = self.cropped_pixel_bounds;
        let pixels = self
            .pixels
            .iter()
            .map(|p| {
                // Convert pixel XYZ color to RGB
                let mut rgb = xyz_to_rgb(p.xyz);
                // Normalize pixel with weight sum
                if p.filter_weight_sum != 0.0 {
                    let inv_wt = 1.0 / p.filter_weight_sum;
                    for v in &mut rgb {
                        let w = *v * inv_wt;
                        // std::max(0, w): also maps NaN to 0
                        *v = if 0.0 < w { w } else { 0.0 };
                    }
                }
                // pbrt adds the (here always zero) splat value, which turns -0 into +0, then
                // scales the pixel value
                rgb.map(|v| (v + 0.0) * self.scale)
            })
            .collect();
        Image {
            width: b.width() as usize,
            height: b.height() as usize,
            pixels,
        }
    }

    /// Writes [`Film::image`] to `"string filename"`, an EXR carrying the crop window's position
    /// in the full frame as pbrt-v3's does (see [`crate::imageio::write_image_in_frame`]).
    pub fn write_image(&self) -> Result<crate::imageio::WriteSummary, String> {
        crate::imageio::write_image_in_frame(
            std::path::Path::new(&self.filename),
            &self.image(),
            self.cropped_pixel_bounds.min,
            self.full_resolution,
        )
    }

    /// Per-pixel variance of the pixel value itself (the filter-weighted mean of every sample
    /// reaching the pixel), in the units of [`Film::image`] (times `scale^2`), for Mitsuba-style
    /// z-tests against a reference.
    ///
    /// This is the delta-method variance of the ratio estimator,
    /// `n/(n-1) * sum(w_i^2 (y_i - mu)^2) / (sum w_i)^2` over the samples `y_i` (after the
    /// `maxsampleluminance` clamp and times the camera ray weight) with filter weights `w_i`
    /// and `n` the effective sample count of [`Film::sample_count_image`]. It treats the
    /// samples as independent, so for stratified and low-discrepancy samplers it is an upper
    /// estimate; it ignores the final clamp of negative pixels to 0. Pixels with `n <= 1`, and
    /// every pixel when [`Film::with_variance`] was not enabled, get 0. Neighbouring pixels
    /// share samples when the filter is wider than a pixel, so their errors are correlated.
    #[must_use]
    pub fn variance_image(&self) -> Image {
        let s2 = f64::from(self.scale) * f64::from(self.scale);
        self.stats_image(|st| st.estimator_variance().map(|v| (v * s2) as f32))
    }

    /// Per-pixel effective sample count (the same in all three channels) of the samples behind
    /// [`Film::variance_image`]: Kish's `(sum w)^2 / sum w^2` over the filter weights of every
    /// sample reaching the pixel. For the box filter of radius 0.5 this is the number of samples
    /// inside the pixel; wider filters give more. All 0 if [`Film::with_variance`] was not
    /// enabled.
    #[must_use]
    pub fn sample_count_image(&self) -> Image {
        self.stats_image(|st| [st.effective_count() as f32; 3])
    }

    fn stats_image(&self, f: impl Fn(&PixelStats) -> [f32; 3]) -> Image {
        let b = self.cropped_pixel_bounds;
        let pixels = match &self.stats {
            None => vec![[0.0; 3]; self.pixels.len()],
            Some(stats) => stats.iter().map(f).collect(),
        };
        Image {
            width: b.width() as usize,
            height: b.height() as usize,
            pixels,
        }
    }
}

/// The value of every entry of `table`, if they are all the same bits.
fn uniform_weight(table: &[f32]) -> Option<f32> {
    let w = table[0];
    table
        .iter()
        .all(|v| v.to_bits() == w.to_bits())
        .then_some(w)
}

/// Sums for one block of the image, filled by one thread (pbrt-v3's `FilmTile`).
#[derive(Clone, Debug)]
pub struct FilmTile {
    pixel_bounds: Bounds2i,
    filter_radius: Vec2,
    inv_filter_radius: Vec2,
    /// A copy of the film's table (1 KiB), so tiles don't borrow the film.
    filter_table: [f32; FILTER_TABLE_WIDTH * FILTER_TABLE_WIDTH],
    /// The table's one value when every entry is the same (the box filter's 1), so that a
    /// sample needs no table offsets.
    uniform_weight: Option<f32>,
    max_sample_luminance: f32,
    pixels: Vec<TilePixel>,
    stats: Option<Vec<PixelStats>>,
}

impl FilmTile {
    /// The pixels this tile accumulates into.
    #[must_use]
    pub fn pixel_bounds(&self) -> Bounds2i {
        self.pixel_bounds
    }

    /// Adds radiance `l` (linear RGB) seen at continuous film position `p_film` with camera ray
    /// weight `sample_weight` (pbrt-v3 `FilmTile::AddSample`).
    ///
    /// Samples brighter than `maxsampleluminance` are scaled down to it. Contributions to
    /// pixels outside the tile are dropped; a non-finite `p_film` is ignored. The caller is
    /// expected to have replaced NaN/infinite radiance by black already.
    pub fn add_sample(&mut self, p_film: Vec2, l: Vec3, sample_weight: f32) {
        if !p_film.is_finite() {
            return;
        }
        let mut l = l;
        let y = luminance(l);
        if y > self.max_sample_luminance {
            l *= self.max_sample_luminance / y;
        }

        // Compute sample's raster bounds, clamped to the tile's in f32 (whose integer bounds
        // are exact there): the same bounds as clamping after the conversion, where they
        // overlap the tile, and an empty range where they do not
        let p_discrete = p_film - Vec2::splat(0.5);
        let r = self.filter_radius;
        let (lo, hi) = (
            self.pixel_bounds.min.as_vec2(),
            self.pixel_bounds.max.as_vec2(),
        );
        // (floor + 1 in f32: exact for any coordinate near the film, and cannot overflow)
        let p0 = to_pixel((p_discrete - r).ceil().max(lo).min(hi));
        let p1 = to_pixel(((p_discrete + r).floor() + Vec2::ONE).max(lo).min(hi));
        if p1.x <= p0.x || p1.y <= p0.y {
            return;
        }
        let (nx, ny) = ((p1.x - p0.x) as usize, (p1.y - p0.y) as usize);
        debug_assert!(nx <= MAX_FOOTPRINT && ny <= MAX_FOOTPRINT);
        // A box filter needs no table offsets. Filters of radius up to 2 cover a square of at
        // most 4 pixels a side, fully unrolled in `splat_square`. Other filters cover a few
        // pixels too; their offset tables fit in a small array, which is cheaper to set up
        // than one sized for the widest filter.
        if self.stats.is_none() {
            if let Some(w) = self.uniform_weight {
                return self.splat_uniform(p0, p1, l * sample_weight, w);
            }
        }
        if self.stats.is_none() && nx == ny {
            match nx {
                1 => return self.splat_square::<1>(p0, p_discrete, l, sample_weight),
                2 => return self.splat_square::<2>(p0, p_discrete, l, sample_weight),
                3 => return self.splat_square::<3>(p0, p_discrete, l, sample_weight),
                4 => return self.splat_square::<4>(p0, p_discrete, l, sample_weight),
                _ => {}
            }
        }
        if nx <= SMALL_FOOTPRINT && ny <= SMALL_FOOTPRINT {
            self.splat::<SMALL_FOOTPRINT>(p0, p1, p_discrete, l, sample_weight);
        } else {
            self.splat::<MAX_FOOTPRINT>(p0, p1, p_discrete, l, sample_weight);
        }
    }

    /// [`FilmTile::splat`] for a footprint of `K` by `K` pixels from `p0`: the radiance times
    /// the sample weight, then times the filter weight, as pbrt-v3 orders it. (The general
    /// loop multiplies the two weights first: the same bits while the sample weight is 1, as
    /// it is for every camera pbrt-rs has.)
    #[inline(always)]
    fn splat_square<const K: usize>(
        &mut self,
        p0: IVec2,
        p_discrete: Vec2,
        l: Vec3,
        sample_weight: f32,
    ) {
        let table_w = FILTER_TABLE_WIDTH as f32;
        let last = (FILTER_TABLE_WIDTH - 1) as f32;
        let offsets = |first: i32, discrete: f32, inv_radius: f32| -> [usize; K] {
            let mut out = [0; K];
            for (i, slot) in out.iter_mut().enumerate() {
                let f = ((first + i as i32) as f32 - discrete) * inv_radius * table_w;
                // SAFETY: in [0, last] and not NaN (`f32::min` returns `last` for a NaN), so
                // the truncation is exact. (To i32, not usize: x86 truncates a float to a
                // signed integer in one instruction, to an unsigned 64-bit one in eight.)
                *slot = unsafe { f.abs().min(last).to_int_unchecked::<i32>() } as usize;
            }
            out
        };
        let ifx = offsets(p0.x, p_discrete.x, self.inv_filter_radius.x);
        let ify = offsets(p0.y, p_discrete.y, self.inv_filter_radius.y);
        let width = self.pixel_bounds.width() as usize;
        let first = (p0.y - self.pixel_bounds.min.y) as usize * width
            + (p0.x - self.pixel_bounds.min.x) as usize;
        let lw = (l * sample_weight).extend(1.0);
        let block = &mut self.pixels[first..first + (K - 1) * width + K];
        for (j, &iy) in ify.iter().enumerate() {
            let table_row = &self.filter_table[iy * FILTER_TABLE_WIDTH..][..FILTER_TABLE_WIDTH];
            let row = &mut block[j * width..][..K];
            for (pixel, &ix) in row.iter_mut().zip(&ifx) {
                pixel.sums += lw * table_row[ix % FILTER_TABLE_WIDTH];
            }
        }
    }

    /// [`FilmTile::splat`] for a filter table whose entries are all `w` (the box filter's):
    /// the same sums without the table offsets. `lw` is the radiance times the sample weight.
    #[inline(always)]
    fn splat_uniform(&mut self, p0: IVec2, p1: IVec2, lw: Vec3, w: f32) {
        let width = self.pixel_bounds.width() as usize;
        let min = self.pixel_bounds.min;
        let (x0, x1) = ((p0.x - min.x) as usize, (p1.x - min.x) as usize);
        let lw = lw.extend(1.0);
        for y in p0.y..p1.y {
            let row = (y - min.y) as usize * width;
            for pixel in &mut self.pixels[row + x0..row + x1] {
                pixel.sums += lw * w;
            }
        }
    }

    /// Adds the sample to the pixels `p0..p1`, whose sides are at most `N` pixels long.
    fn splat<const N: usize>(
        &mut self,
        p0: IVec2,
        p1: IVec2,
        p_discrete: Vec2,
        l: Vec3,
        sample_weight: f32,
    ) {
        let (nx, ny) = ((p1.x - p0.x) as usize, (p1.y - p0.y) as usize);
        let (nx, ny) = (nx.min(N), ny.min(N));

        // Precompute x and y filter table offsets: the floor of these finite, non-negative
        // values (p_film is finite), at most the table's last entry
        let table_w = FILTER_TABLE_WIDTH as f32;
        let last = (FILTER_TABLE_WIDTH - 1) as f32;
        // (Filled in place: a table moved as a whole right after its bytes are stored would
        // wait for the stores to reach the cache.)
        let offsets = |out: &mut [u8], first: i32, discrete: f32, inv_radius: f32| {
            for (i, slot) in out.iter_mut().enumerate() {
                let f = ((first + i as i32) as f32 - discrete) * inv_radius * table_w;
                // SAFETY: as in `splat_square`
                *slot = unsafe { f.abs().min(last).to_int_unchecked::<i32>() } as u8;
            }
        };
        let (mut ifx, mut ify) = ([0u8; N], [0u8; N]);
        offsets(&mut ifx[..nx], p0.x, p_discrete.x, self.inv_filter_radius.x);
        offsets(&mut ify[..ny], p0.y, p_discrete.y, self.inv_filter_radius.y);

        // Loop over filter support and add sample to pixel arrays. A pixel's four sums are
        // updated together: lane by lane the products and sums are the scalar ones (the
        // weight sum's lane multiplies the filter weight by 1, which is exact).
        let width = self.pixel_bounds.width() as usize;
        let first_column = (p0.x - self.pixel_bounds.min.x) as usize;
        let first_row = (p0.y - self.pixel_bounds.min.y) as usize;
        let l1 = Vec4::new(l.x, l.y, l.z, 1.0);
        let sample_weight1 = Vec4::new(sample_weight, sample_weight, sample_weight, 1.0);
        for (j, &iy) in ify[..ny].iter().enumerate() {
            let table_row =
                &self.filter_table[usize::from(iy) * FILTER_TABLE_WIDTH..][..FILTER_TABLE_WIDTH];
            let start = (first_row + j) * width + first_column;
            let pixels = &mut self.pixels[start..start + nx];
            for (pixel, &ix) in pixels.iter_mut().zip(&ifx[..nx]) {
                // Evaluate filter value at (x, y) pixel
                let filter_weight = table_row[usize::from(ix) % FILTER_TABLE_WIDTH];
                // Update pixel values with filtered sample contribution
                let weight = sample_weight1 * filter_weight;
                pixel.sums += l1 * weight;
            }
        }

        // Optionally accumulate the statistics behind Film::variance_image, in a separate pass
        // so the loop above stays as it is
        if let Some(stats) = self.stats.as_mut() {
            let y = (l * sample_weight).to_array();
            for (j, &iy) in ify[..ny].iter().enumerate() {
                let base = (first_row + j) * width + first_column;
                for (i, &ix) in ifx[..nx].iter().enumerate() {
                    let filter_weight =
                        self.filter_table[usize::from(iy) * FILTER_TABLE_WIDTH + usize::from(ix)];
                    stats[base + i].add(filter_weight, y);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn film(res: i32, filter: Filter) -> Film {
        Film::new(
            IVec2::splat(res),
            [0.0, 1.0, 0.0, 1.0],
            filter,
            "out.exr".into(),
            1.0,
            f32::INFINITY,
        )
        .unwrap()
    }

    /// A small deterministic generator for sample positions.
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((self.0 >> 40) as f32) / (1u64 << 24) as f32
        }
    }

    #[test]
    fn sample_bounds_gaussian_256() {
        let f = film(256, Filter::gaussian(Vec2::splat(2.0), 2.0));
        let b = f.sample_bounds();
        assert_eq!(b, Bounds2i::new(IVec2::splat(-2), IVec2::splat(258)));
        assert_eq!((b.width(), b.height()), (260, 260));
        let bx = film(256, Filter::boxed(Vec2::splat(0.5)));
        assert_eq!(
            bx.sample_bounds(),
            Bounds2i::new(IVec2::ZERO, IVec2::splat(256))
        );
    }

    #[test]
    fn crop_window_bounds() {
        let f = Film::new(
            IVec2::new(400, 300),
            [0.75, 0.25, 0.1, 0.9],
            Filter::boxed(Vec2::splat(0.5)),
            "a.png".into(),
            1.0,
            f32::INFINITY,
        )
        .unwrap();
        // ceil(400 * 0.25) = 100, ceil(400 * 0.75) = 300, ceil(300 * 0.1) = 30, ceil(270) = 270
        assert_eq!(
            f.cropped_pixel_bounds(),
            Bounds2i::new(IVec2::new(100, 30), IVec2::new(300, 270))
        );
        let img = f.image();
        assert_eq!((img.width, img.height), (200, 240));
        // Out of range values are clamped into [0, 1].
        let g = Film::new(
            IVec2::new(10, 10),
            [-1.0, 2.0, 0.5, 3.0],
            Filter::boxed(Vec2::splat(0.5)),
            String::new(),
            1.0,
            f32::INFINITY,
        )
        .unwrap();
        assert_eq!(
            g.cropped_pixel_bounds(),
            Bounds2i::new(IVec2::new(0, 5), IVec2::new(10, 10))
        );
    }

    #[test]
    fn refuses_bad_parameters() {
        let b = || Filter::boxed(Vec2::splat(0.5));
        let mk = |res: IVec2, crop: [f32; 4], f: Filter| {
            Film::new(res, crop, f, String::new(), 1.0, f32::INFINITY)
        };
        let full = [0.0, 1.0, 0.0, 1.0];
        assert!(mk(IVec2::new(0, 10), full, b()).is_err());
        assert!(mk(IVec2::new(10, -1), full, b()).is_err());
        assert!(mk(IVec2::new(70000, 1), full, b()).is_err());
        assert!(mk(IVec2::new(65536, 65536), full, b()).is_err());
        assert!(mk(IVec2::new(16385, 16384), full, b()).is_err());
        assert!(mk(IVec2::new(10, 10), [0.5, 0.5, 0.0, 1.0], b()).is_err());
        assert!(mk(IVec2::new(10, 10), [0.0, 0.01, 0.0, 1.0], b()).is_ok());
        assert!(mk(IVec2::new(10, 10), [f32::NAN, 1.0, 0.0, 1.0], b()).is_err());
        assert!(mk(IVec2::new(10, 10), full, Filter::boxed(Vec2::ZERO)).is_err());
        assert!(mk(
            IVec2::new(10, 10),
            full,
            Filter::gaussian(Vec2::splat(100.0), 2.0)
        )
        .is_err());
    }

    #[test]
    fn box_filter_reconstructs_constant() {
        for filter in [
            Filter::boxed(Vec2::splat(0.5)),
            Filter::gaussian(Vec2::splat(2.0), 2.0),
            Filter::mitchell(Vec2::splat(2.0), 1.0 / 3.0, 1.0 / 3.0),
        ] {
            let mut f = film(8, filter.clone());
            let mut t = f.tile(f.sample_bounds());
            let mut rng = Lcg(7);
            let sb = f.sample_bounds();
            for y in sb.min.y..sb.max.y {
                for x in sb.min.x..sb.max.x {
                    for _ in 0..4 {
                        let p = Vec2::new(x as f32 + rng.next(), y as f32 + rng.next());
                        t.add_sample(p, Vec3::new(0.25, 0.5, 1.0), 1.0);
                    }
                }
            }
            f.merge_tile(t);
            for p in f.image().pixels {
                for (got, want) in p.iter().zip([0.25, 0.5, 1.0]) {
                    assert!((got - want).abs() < 1e-5, "{filter:?}: {p:?}");
                }
            }
        }
    }

    #[test]
    fn filter_weights_follow_the_table() {
        // One sample at a pixel centre with a triangle filter of radius 2: pixel (x, y) at
        // integer offset (dx, dy) gets table[ify][ifx] with ifx = floor(|dx| / 2 * 16).
        let mut f = film(8, Filter::triangle(Vec2::splat(2.0)));
        let mut t = f.tile(f.sample_bounds());
        t.add_sample(Vec2::new(4.5, 4.5), Vec3::ONE, 1.0);
        let tri = |i: usize| 2.0 - (i as f32 + 0.5) * 2.0 / 16.0;
        let w = |dx: i32, dy: i32| {
            let ix = ((dx.unsigned_abs() as usize) * 8).min(15);
            let iy = ((dy.unsigned_abs() as usize) * 8).min(15);
            tri(ix) * tri(iy)
        };
        let b = t.pixel_bounds();
        let get = |t: &FilmTile, x: i32, y: i32| t.pixels[b.offset(IVec2::new(x, y))];
        assert_eq!(get(&t, 4, 4).filter_weight_sum(), w(0, 0));
        assert_eq!(get(&t, 5, 4).filter_weight_sum(), w(1, 0));
        assert_eq!(get(&t, 3, 6).filter_weight_sum(), w(1, 2));
        // |dx| = 2 is inside floor(x + r) + 1, gets the last table entry.
        assert_eq!(get(&t, 6, 6).filter_weight_sum(), tri(15) * tri(15));
        assert_eq!(get(&t, 7, 4).filter_weight_sum(), 0.0);
        assert_eq!(get(&t, 4, 4).contrib_sum(), [w(0, 0); 3]);
        // Sample weight scales the contribution but not the weight sum.
        let mut t2 = f.tile(f.sample_bounds());
        t2.add_sample(Vec2::new(4.5, 4.5), Vec3::ONE, 0.5);
        assert_eq!(get(&t2, 4, 4).filter_weight_sum(), w(0, 0));
        assert_eq!(get(&t2, 4, 4).contrib_sum(), [0.5 * w(0, 0); 3]);
        f.merge_tile(t2);
        let img = f.image();
        assert!((img.get(4, 4)[1] - 0.5).abs() < 1e-6);
    }

    #[test]
    fn samples_outside_are_ignored() {
        let mut f = film(4, Filter::boxed(Vec2::splat(0.5)));
        let mut t = f.tile(Bounds2i::new(IVec2::ZERO, IVec2::splat(2)));
        // pbrt-v3's tile bounds are conservative: floor(2 - 0.5 + 0.5) + 1 = 3.
        assert_eq!(
            t.pixel_bounds(),
            Bounds2i::new(IVec2::ZERO, IVec2::splat(3))
        );
        t.add_sample(Vec2::new(3.5, 3.5), Vec3::ONE, 1.0);
        t.add_sample(Vec2::new(-10.0, 1.0), Vec3::ONE, 1.0);
        t.add_sample(Vec2::new(f32::NAN, 1.0), Vec3::ONE, 1.0);
        t.add_sample(Vec2::new(1e30, -1e30), Vec3::ONE, 1.0);
        assert!(t.pixels.iter().all(|p| *p == TilePixel::default()));
        f.merge_tile(t);
        assert!(f.image().pixels.iter().all(|p| *p == [0.0; 3]));
    }

    #[test]
    fn tiles_merge_like_one_big_tile() {
        let filter = Filter::gaussian(Vec2::splat(1.5), 2.0);
        let mut whole = film(20, filter.clone()).with_variance(true);
        let mut split = film(20, filter).with_variance(true);
        let sb = whole.sample_bounds();
        // Samples per sample-pixel, generated in the same order for both films.
        let samples: Vec<(Vec2, Vec3)> = {
            let mut rng = Lcg(42);
            let mut v = Vec::new();
            for y in sb.min.y..sb.max.y {
                for x in sb.min.x..sb.max.x {
                    for _ in 0..3 {
                        let p = Vec2::new(x as f32 + rng.next(), y as f32 + rng.next());
                        let l = Vec3::new(rng.next(), 2.0 * rng.next(), 0.5);
                        v.push((p, l));
                    }
                }
            }
            v
        };
        let mut big = whole.tile(sb);
        for &(p, l) in &samples {
            big.add_sample(p, l, 1.0);
        }
        whole.merge_tile(big);

        // 8x8 sample tiles, merged in tile order.
        let mut ty = sb.min.y;
        while ty < sb.max.y {
            let mut tx = sb.min.x;
            while tx < sb.max.x {
                let tb = Bounds2i::new(
                    IVec2::new(tx, ty),
                    IVec2::new((tx + 8).min(sb.max.x), (ty + 8).min(sb.max.y)),
                );
                let mut t = split.tile(tb);
                for &(p, l) in &samples {
                    if tb.contains(p.floor().as_ivec2()) {
                        t.add_sample(p, l, 1.0);
                    }
                }
                split.merge_tile(t);
                tx += 8;
            }
            ty += 8;
        }
        let (a, b) = (whole.image(), split.image());
        for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
            for c in 0..3 {
                assert!(
                    (pa[c] - pb[c]).abs() <= 1e-5 * pa[c].abs().max(1.0),
                    "{pa:?} {pb:?}"
                );
            }
        }
        // The f64 statistics are summed in a different order, so compare to rounding
        let close = |a: &Image, b: &Image| {
            for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
                for c in 0..3 {
                    assert!(
                        (pa[c] - pb[c]).abs() <= 1e-5 * pa[c].abs().max(1e-3),
                        "{pa:?} {pb:?}"
                    );
                }
            }
        };
        close(&whole.sample_count_image(), &split.sample_count_image());
        close(&whole.variance_image(), &split.variance_image());
        // 3 samples per pixel spread over a radius-1.5 gaussian: more effective samples than 3
        let n0 = whole.sample_count_image().pixels[9 * 20 + 9][0];
        assert!(n0 > 6.0 && n0 < 40.0, "{n0}");
    }

    #[test]
    fn merge_is_deterministic() {
        let run = || {
            let mut f = film(16, Filter::mitchell(Vec2::splat(2.0), 1.0 / 3.0, 1.0 / 3.0));
            let mut rng = Lcg(3);
            for ty in 0..4 {
                let tb = Bounds2i::new(IVec2::new(0, ty * 4), IVec2::new(16, ty * 4 + 4));
                let mut t = f.tile(tb);
                for _ in 0..500 {
                    let p = Vec2::new(16.0 * rng.next(), ty as f32 * 4.0 + 4.0 * rng.next());
                    t.add_sample(p, Vec3::splat(rng.next()), 1.0);
                }
                f.merge_tile(t);
            }
            f.image()
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn max_sample_luminance_clamps() {
        let mut f = Film::new(
            IVec2::splat(2),
            [0.0, 1.0, 0.0, 1.0],
            Filter::boxed(Vec2::splat(0.5)),
            String::new(),
            2.0,
            1.0,
        )
        .unwrap();
        let mut t = f.tile(f.sample_bounds());
        t.add_sample(Vec2::new(0.5, 0.5), Vec3::new(10.0, 10.0, 10.0), 1.0);
        t.add_sample(Vec2::new(1.5, 0.5), Vec3::new(0.5, -3.0, 0.5), 1.0);
        f.merge_tile(t);
        let img = f.image();
        // Clamped to luminance 1, then scale 2.
        for v in img.get(0, 0) {
            assert!((v - 2.0).abs() < 1e-4, "{v}");
        }
        // Negative channels are clamped to 0 after normalisation.
        assert_eq!(img.get(1, 0)[1], 0.0);
        // Pixels without samples stay 0.
        assert_eq!(img.get(1, 1), [0.0; 3]);
    }

    #[test]
    fn variance_of_known_samples() {
        let mut f = film(2, Filter::boxed(Vec2::splat(0.5))).with_variance(true);
        let mut t = f.tile(f.sample_bounds());
        for v in [1.0f32, 2.0, 3.0, 4.0] {
            t.add_sample(Vec2::new(0.3, 0.7), Vec3::splat(v), 1.0);
        }
        t.add_sample(Vec2::new(1.5, 1.5), Vec3::ONE, 1.0);
        f.merge_tile(t);
        // s^2 of {1,2,3,4} is 5/3; variance of the mean is 5/12.
        let var = f.variance_image();
        assert!((var.get(0, 0)[0] - 5.0 / 12.0).abs() < 1e-6);
        assert_eq!(var.get(1, 1), [0.0; 3]);
        assert_eq!(f.sample_count_image().get(0, 0), [4.0; 3]);
        assert_eq!(f.sample_count_image().get(1, 1), [1.0; 3]);
        let off = film(2, Filter::boxed(Vec2::splat(0.5)));
        assert!(!off.has_variance());
        assert!(off.variance_image().pixels.iter().all(|p| *p == [0.0; 3]));
    }

    /// The delta-method variance the film reports for a filter-weighted pixel must match the
    /// spread of that pixel over many independent films, for a wide (gaussian) filter as for
    /// the box filter. (The variance of the unweighted mean of the samples inside the pixel,
    /// which the film once reported, is about 3x that of the filtered pixel for this gaussian.)
    #[test]
    fn variance_matches_spread_over_independent_films() {
        for filter in [
            Filter::boxed(Vec2::splat(0.5)),
            Filter::gaussian(Vec2::splat(2.0), 2.0),
            Filter::mitchell(Vec2::splat(2.0), 1.0 / 3.0, 1.0 / 3.0),
        ] {
            let runs = 400;
            let spp = 8;
            let (px, py) = (4usize, 4usize);
            let mut values = Vec::with_capacity(runs);
            let mut reported = 0.0f64;
            let mut rng = Lcg(11);
            for _ in 0..runs {
                let mut f = film(8, filter.clone()).with_variance(true);
                let sb = f.sample_bounds();
                let mut t = f.tile(sb);
                for y in sb.min.y..sb.max.y {
                    for x in sb.min.x..sb.max.x {
                        for _ in 0..spp {
                            let p = Vec2::new(x as f32 + rng.next(), y as f32 + rng.next());
                            // A radiance that varies across the pixel and is noisy
                            let l = 0.5 + p.x * 0.05 + if rng.next() < 0.3 { 2.0 } else { 0.0 };
                            t.add_sample(p, Vec3::splat(l), 1.0);
                        }
                    }
                }
                f.merge_tile(t);
                values.push(f64::from(f.image().get(px, py)[1]));
                reported += f64::from(f.variance_image().get(px, py)[1]);
            }
            let mean = values.iter().sum::<f64>() / runs as f64;
            let empirical =
                values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (runs - 1) as f64;
            let reported = reported / runs as f64;
            // The sample variance of 400 values has a relative standard error of about 7%
            let ratio = reported / empirical;
            assert!(
                (0.8..1.25).contains(&ratio),
                "{filter:?}: reported {reported:.4e}, spread {empirical:.4e}"
            );
        }
    }

    #[test]
    fn physical_extent_35mm() {
        let f = film(100, Filter::boxed(Vec2::splat(0.5)));
        let (lo, hi) = f.physical_extent();
        let d = (hi - lo).length();
        assert!((d - 0.035).abs() < 1e-6);
        assert!((f.with_diagonal(50.0).diagonal() - 0.05).abs() < 1e-7);
    }

    /// The unrolled square footprints give every pixel the same sums, bit for bit, as the
    /// general loop with the bounds computed as before (converted, then clamped), for each
    /// filter size that takes them (and two that do not), samples at pixel centres, whose
    /// footprints are a pixel wider, at the tile's edges and far off included.
    #[test]
    fn square_footprints_match_the_general_loop() {
        let filters = [
            Filter::boxed(Vec2::splat(0.5)),
            Filter::triangle(Vec2::splat(1.0)),
            Filter::triangle(Vec2::splat(1.5)),
            Filter::gaussian(Vec2::splat(2.0), 2.0),
            Filter::mitchell(Vec2::splat(2.0), 1.0 / 3.0, 1.0 / 3.0),
            Filter::gaussian(Vec2::new(2.0, 1.0), 2.0),
            Filter::sinc(Vec2::splat(4.0), 3.0),
        ];
        let mut rng = Lcg(7);
        for filter in filters {
            let f = film(64, filter);
            let bounds = Bounds2i::new(IVec2::new(16, 32), IVec2::new(32, 48));
            let (mut fast, mut general) = (f.tile(bounds), f.tile(bounds));
            let mut squares = 0;
            for k in 0..3000 {
                // Around the tile too, where footprints are cut at its edges or miss it
                let mut p = Vec2::new(8.0 + 32.0 * rng.next(), 24.0 + 32.0 * rng.next());
                if k % 10 == 0 {
                    p = p.floor() + Vec2::splat(0.5);
                }
                if k % 500 == 7 {
                    p = Vec2::new(1e30, -1e30) * (k % 2) as f32 - Vec2::new(1e30, 0.0);
                }
                let l = Vec3::new(rng.next(), 2.0 * rng.next(), 0.3);
                fast.add_sample(p, l, 1.0);
                let pd = p - Vec2::splat(0.5);
                let r = general.filter_radius;
                let p0 = (pd - r).ceil().as_ivec2().max(general.pixel_bounds.min);
                let p1 = ((pd + r).floor() + Vec2::ONE)
                    .as_ivec2()
                    .min(general.pixel_bounds.max);
                if p1.x <= p0.x || p1.y <= p0.y {
                    continue;
                }
                squares += usize::from(p1.x - p0.x == p1.y - p0.y && p1.x - p0.x <= 4);
                general.splat::<SMALL_FOOTPRINT>(p0, p1, pd, l, 1.0);
            }
            // (The wide sinc filter's footprints, 8 pixels a side, and the 4 by 2 ones of the
            // uneven gaussian take the unrolled loops only where the tile's edges cut them)
            assert!(squares > 0);
            for (a, b) in fast.pixels.iter().zip(&general.pixels) {
                assert_eq!(
                    a.sums.to_array().map(f32::to_bits),
                    b.sums.to_array().map(f32::to_bits)
                );
            }
            assert!(fast.pixels.iter().any(|p| p.sums.w != 0.0));
        }
    }
}
