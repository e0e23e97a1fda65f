//! `Integrator "whitted" "integer maxdepth" [5]`: pbrt-v3's Whitted ray tracer and the
//! `SamplerIntegrator` render loop around it: 16x16 tiles rendered in parallel, each with its
//! own sampler seeded by the tile index, merged into the film in tile order so the image does
//! not depend on the number of threads. Where the sampler allows it, a pixel's camera rays are
//! made eight at a time in SIMD lanes, the samples then shaded one by one as before.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use glam::{IVec2, Vec2};
use rayon::prelude::*;

use crate::bvh::NO_MATERIAL;
use crate::bxdf::{Bsdf, BxdfType, TransportMode};
use crate::film::{Bounds2i, Film, FilmTile};
use crate::geometry::Ray;
use crate::interaction::SurfaceInteraction;
use crate::lights::Light;
use crate::samplers::{CameraSample, Sampler, Sampling};
use crate::scene::RenderSetup;
use crate::skip::{SceneNeeds, Skips};
use crate::spectrum::{is_black, luminance, Spectrum};

/// Lobes that `BSDF::f` can make non-zero: all but the specular ones.
const NON_SPECULAR: BxdfType = BxdfType(
    BxdfType::REFLECTION.0 | BxdfType::TRANSMISSION.0 | BxdfType::DIFFUSE.0 | BxdfType::GLOSSY.0,
);
/// Non-specular lobes on the far side of the geometric normal.
const NON_SPECULAR_TRANSMISSION: BxdfType =
    BxdfType(BxdfType::TRANSMISSION.0 | BxdfType::DIFFUSE.0 | BxdfType::GLOSSY.0);

/// Stack size render threads need for `api::MAX_DEPTH` recursive specular bounces (only the
/// pages used are committed).
pub const RENDER_STACK_BYTES: usize = 256 << 20;

/// Camera samples whose rays are made together, in SIMD lanes.
const CAMERA_BATCH: usize = 8;

/// pbrt-v3's tile size.
pub const TILE_SIZE: i32 = 16;

/// Rays traced and samples rejected during a render.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    pub camera_rays: u64,
    pub shadow_rays: u64,
    pub reflection_rays: u64,
    pub transmission_rays: u64,
    /// Samples whose radiance was NaN, infinite or negative and was replaced by black.
    pub bad_samples: u64,
    /// The first pixel (in tile order) where that happened.
    pub first_bad_pixel: Option<IVec2>,
    /// Whether the render was interrupted before every tile was done.
    pub partial: bool,
}

impl RenderStats {
    fn add(&mut self, o: &RenderStats) {
        self.camera_rays += o.camera_rays;
        self.shadow_rays += o.shadow_rays;
        self.reflection_rays += o.reflection_rays;
        self.transmission_rays += o.transmission_rays;
        if self.first_bad_pixel.is_none() {
            self.first_bad_pixel = o.first_bad_pixel;
        }
        self.bad_samples += o.bad_samples;
        self.partial |= o.partial;
    }

    #[must_use]
    pub fn total_rays(&self) -> u64 {
        self.camera_rays + self.shadow_rays + self.reflection_rays + self.transmission_rays
    }
}

/// Progress shared with a reporter thread and the interrupt handler.
#[derive(Debug, Default)]
pub struct Progress {
    pub tiles_done: AtomicUsize,
    pub tiles_total: AtomicUsize,
    /// Set to stop the render early; finished tiles are still merged.
    pub cancel: AtomicBool,
}

/// The tiles covering `bounds`, in pbrt-v3's order (row by row), with their seeds.
#[must_use]
pub fn tiles(bounds: Bounds2i) -> Vec<Bounds2i> {
    let extent = bounds.max - bounds.min;
    let n = (extent + IVec2::splat(TILE_SIZE - 1)) / TILE_SIZE;
    let mut out = Vec::with_capacity((n.x.max(0) * n.y.max(0)) as usize);
    for ty in 0..n.y {
        for tx in 0..n.x {
            let min = bounds.min + IVec2::new(tx, ty) * TILE_SIZE;
            let max = (min + IVec2::splat(TILE_SIZE)).min(bounds.max);
            out.push(Bounds2i { min, max });
        }
    }
    out
}

/// At most how many sampler dimensions one camera sample of `Whitted` reads: the
/// camera's five, then at each hit two per light and, above the last depth, two each for
/// the specular reflection and transmission, each of which may follow a ray one level
/// deeper when some material is specular.
#[must_use]
pub fn whitted_dimensions(max_depth: i32, lights: usize, specular: bool) -> usize {
    let per_hit = lights.saturating_mul(2).saturating_add(4);
    let hits = if specular {
        (1usize << max_depth.clamp(1, 24)) - 1
    } else {
        1
    };
    hits.saturating_mul(per_hit).saturating_add(5)
}

/// Renders the setup's scene into its film.
pub fn render(setup: &mut RenderSetup, progress: &Progress) -> RenderStats {
    render_with_partial(setup, progress, Duration::MAX, &mut |_| {})
}

/// Renders the setup's scene into its film, calling `write` with the film at most every `every`
/// while tiles finish (pbrt-v4's `--write-partial-images`).
///
/// Tiles are merged in tile order as soon as all earlier tiles are done, so the film's sums,
/// and the image, do not depend on the number of threads.
pub fn render_with_partial(
    setup: &mut RenderSetup,
    progress: &Progress,
    every: Duration,
    write: &mut (dyn FnMut(&Film) + Send),
) -> RenderStats {
    let dims = whitted_dimensions(
        setup.whitted.max_depth,
        setup.scene.lights.len(),
        setup.needs.specular,
    );
    setup.sampler.reserve_dimensions(dims);
    let sample_bounds = setup.film.sample_bounds();
    let tiles = tiles(sample_bounds);
    progress.tiles_total.store(tiles.len(), Ordering::Relaxed);
    // Tiles are made from a copy of the film's settings; the film itself moves into the merger.
    let template = setup.film.without_pixels();
    let film = std::mem::replace(&mut setup.film, template);
    let merger = Mutex::new(Merger {
        film,
        pending: BTreeMap::new(),
        next: 0,
        stats: RenderStats::default(),
        last_write: Instant::now(),
        every,
        write,
    });
    {
        let whitted = Whitted { setup };
        tiles.par_iter().enumerate().for_each(|(i, tile)| {
            let (film_tile, stats) = whitted.render_tile(i as u64, *tile, &progress.cancel);
            progress.tiles_done.fetch_add(1, Ordering::Relaxed);
            merger
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .add(i, film_tile, stats);
        });
    }
    let merger = merger
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    debug_assert!(merger.pending.is_empty());
    setup.film = merger.film;
    merger.stats
}

/// Merges finished tiles into the film in tile order.
struct Merger<'w> {
    film: Film,
    pending: BTreeMap<usize, (FilmTile, RenderStats)>,
    next: usize,
    stats: RenderStats,
    last_write: Instant,
    every: Duration,
    write: &'w mut (dyn FnMut(&Film) + Send),
}

impl Merger<'_> {
    fn add(&mut self, index: usize, tile: FilmTile, stats: RenderStats) {
        self.pending.insert(index, (tile, stats));
        while let Some((tile, stats)) = self.pending.remove(&self.next) {
            self.film.merge_tile(tile);
            self.stats.add(&stats);
            self.next += 1;
        }
        if self.last_write.elapsed() >= self.every {
            (self.write)(&self.film);
            self.last_write = Instant::now();
        }
    }
}

/// The sampler dimensions (bit masks, 1D and 2D) this integrator never reads: Whitted draws
/// a single 1D sample per camera sample (the time), so every 1D dimension after the first;
/// with the `samples` switch also the time and lens dimensions the camera does not use, and
/// the 2D sample of each point, spot or distant light; with the `specular` switch, when no
/// material is specular, every 2D dimension after the lights' (pbrt-v3's reflection and
/// transmission samples, which nothing follows).
///
/// A camera sample's 2D dimensions are the film position (0), the lens (1), then at the
/// first hit one per light (`2 + i` for light `i`), the reflection's and the transmission's,
/// and past those the deeper hits', so dimension `2 + i` is only ever light `i`'s.
fn unread_dimensions(skips: Skips, needs: &SceneNeeds, lights: &[Light]) -> (u64, u64) {
    let mut unread_1d = !1u64;
    let mut unread_2d = 0;
    if skips.samples {
        if !needs.camera_time {
            unread_1d |= 1;
        }
        if !needs.camera_lens {
            unread_2d |= 2;
        }
        for (i, light) in lights.iter().enumerate().take(62) {
            if light.is_delta() {
                unread_2d |= 1 << (2 + i);
            }
        }
    }
    let past_lights = 2 + lights.len();
    if skips.specular && !needs.specular && past_lights < 64 {
        unread_2d |= !0u64 << past_lights;
    }
    (unread_1d, unread_2d)
}

struct Whitted<'a> {
    setup: &'a RenderSetup,
}

impl Whitted<'_> {
    fn render_tile(
        &self,
        seed: u64,
        bounds: Bounds2i,
        cancel: &AtomicBool,
    ) -> (FilmTile, RenderStats) {
        let setup = self.setup;
        let mut sampler: Sampler = setup.sampler.clone_seeded(seed);
        if setup.skips.tables {
            let (unread_1d, unread_2d) =
                unread_dimensions(setup.skips, &setup.needs, &setup.scene.lights);
            sampler.set_unread_dimensions(unread_1d, unread_2d);
        }
        match &mut sampler {
            Sampler::Random(s) => self.render_tile_with(s, bounds, cancel),
            Sampler::Stratified(s) => self.render_tile_with(s, bounds, cancel),
            Sampler::Halton(s) => self.render_tile_with(s, bounds, cancel),
            Sampler::Sobol(s) => self.render_tile_with(s, bounds, cancel),
            Sampler::ZeroTwo(s) => self.render_tile_with(s, bounds, cancel),
            Sampler::MaxMinDist(s) => self.render_tile_with(s, bounds, cancel),
        }
    }

    /// [`Whitted::render_tile`] with the tile's sampler, compiled for each kind of sampler.
    fn render_tile_with<S: Sampling>(
        &self,
        sampler: &mut S,
        bounds: Bounds2i,
        cancel: &AtomicBool,
    ) -> (FilmTile, RenderStats) {
        let setup = self.setup;
        let mut film_tile = setup.film.tile(bounds);
        let mut stats = RenderStats::default();
        if cancel.load(Ordering::Relaxed) {
            stats.partial = true;
            return (film_tile, stats);
        }
        let pixel_bounds = setup.whitted.pixel_bounds;
        let read_ahead = sampler.camera_samples_read_ahead();
        let spp = sampler.samples_per_pixel();
        for y in bounds.min.y..bounds.max.y {
            for x in bounds.min.x..bounds.max.x {
                // A cancelled render keeps the pixels finished so far
                if cancel.load(Ordering::Relaxed) {
                    stats.partial = true;
                    return (film_tile, stats);
                }
                let pixel = IVec2::new(x, y);
                sampler.start_pixel(pixel);
                if x < pixel_bounds.min.x
                    || x >= pixel_bounds.max.x
                    || y < pixel_bounds.min.y
                    || y >= pixel_bounds.max.y
                {
                    continue;
                }
                if !read_ahead {
                    loop {
                        let camera_sample = self.camera_sample(sampler, pixel);
                        let (ray, weight) = setup.camera.generate_ray(&camera_sample);
                        self.shade(
                            pixel,
                            &camera_sample,
                            ray,
                            weight,
                            sampler,
                            &mut film_tile,
                            &mut stats,
                        );
                        if !sampler.start_next_sample() {
                            break;
                        }
                    }
                    continue;
                }
                // The pixel's samples in batches: the camera samples read ahead, their rays
                // made together, then each sample shaded from its first dimension past them
                let mut first = 0;
                while first < spp {
                    let n = (spp - first).min(CAMERA_BATCH as u64) as usize;
                    let mut camera_samples = [CameraSample::default(); CAMERA_BATCH];
                    for (k, camera_sample) in camera_samples[..n].iter_mut().enumerate() {
                        sampler.set_sample_number(first + k as u64);
                        *camera_sample = self.camera_sample(sampler, pixel);
                    }
                    // (Their weights are all 1, as `generate_ray`'s)
                    let rays = setup.camera.generate_rays(&camera_samples);
                    for k in 0..n {
                        sampler.set_sample_number(first + k as u64);
                        sampler.skip_camera_sample();
                        self.shade(
                            pixel,
                            &camera_samples[k],
                            rays[k],
                            1.0,
                            sampler,
                            &mut film_tile,
                            &mut stats,
                        );
                    }
                    first += n as u64;
                }
            }
        }
        (film_tile, stats)
    }

    /// The next camera sample of `pixel`, leaving out what the camera does not read.
    fn camera_sample(&self, sampler: &mut impl Sampling, pixel: IVec2) -> CameraSample {
        let setup = self.setup;
        if setup.skips.samples {
            sampler.get_camera_sample_for(pixel, setup.needs.camera_time, setup.needs.camera_lens)
        } else {
            sampler.get_camera_sample(pixel)
        }
    }

    /// Traces a camera ray and adds its radiance to the film, with the sampler at the
    /// sample's first dimension past its camera sample.
    #[allow(clippy::too_many_arguments)]
    fn shade(
        &self,
        pixel: IVec2,
        camera_sample: &CameraSample,
        ray: Ray,
        weight: f32,
        sampler: &mut impl Sampling,
        film_tile: &mut FilmTile,
        stats: &mut RenderStats,
    ) {
        stats.camera_rays += 1;
        let mut l = Spectrum::ZERO;
        if weight > 0.0 {
            l = self.li(ray, sampler, 0, stats);
        }
        // Replace unusable radiance by black, as pbrt-v3's render loop does
        let y_lum = luminance(l);
        if l.is_nan() || y_lum < -1e-5 || y_lum.is_infinite() {
            stats.bad_samples += 1;
            stats.first_bad_pixel.get_or_insert(pixel);
            l = Spectrum::ZERO;
        }
        film_tile.add_sample(camera_sample.p_film, l, weight);
    }

    /// Whitted's incident radiance along `ray`.
    fn li(
        &self,
        mut ray: Ray,
        sampler: &mut impl Sampling,
        depth: i32,
        stats: &mut RenderStats,
    ) -> Spectrum {
        let scene = &self.setup.scene;
        let skips = self.setup.skips;
        let lean = skips.surface && !self.setup.needs.surface_uv;
        let mut l = Spectrum::ZERO;
        // Pass through surfaces without a material (bounded, unlike pbrt-v3, to avoid loops).
        // The BVH writes the interaction into `si` in place: built anywhere else it would be
        // copied, in wide loads that wait for its narrow stores. The ray is not copied either:
        // a copy's wide load of the ray just stored would wait for the stores.
        let mut passes = 0;
        let mut si = SurfaceInteraction::default();
        let mut hit = scene.intersect_into(&mut ray, lean, &mut si);
        while hit && si.material == NO_MATERIAL {
            ray = si.spawn_ray(ray.d);
            passes += 1;
            hit = passes < 64 && scene.intersect_into(&mut ray, lean, &mut si);
        }
        if !hit {
            for &i in &scene.infinite_lights {
                l += scene.lights[i].le(&ray);
            }
            return l;
        }
        let si = &si;
        let material = &scene.materials[si.material as usize];
        let bsdf = material.compute_bsdf(si, TransportMode::Radiance);
        let wo = si.it.wo;
        let n = si.shading.n;
        // Compute emitted light if the ray hit an area light source
        if let Some(a) = scene.bvh.area_light(si.prim) {
            if let Light::DiffuseArea(area) = &scene.lights[a as usize] {
                l += area.l(&si.it, wo);
            }
        }
        // Add the contribution of each light source. Lights that surely add nothing here
        // are skipped, their sample consumed (see `crate::skip`).
        let scatters = bsdf.num_components(NON_SPECULAR) > 0;
        let reflect_only = bsdf.num_components(NON_SPECULAR_TRANSMISSION) == 0;
        for (light, reach) in scene.lights.iter().zip(&self.setup.needs.light_reach) {
            if skips.lights
                && (!scatters || reach.unreachable(si.it.p, bsdf.ng.into(), wo, reflect_only))
            {
                sampler.skip_2d();
                continue;
            }
            let u = if skips.samples && light.is_delta() {
                // Point, spot and distant lights do not read the sample
                sampler.skip_2d();
                Vec2::ZERO
            } else {
                sampler.get_2d()
            };
            let Some(ls) = light.sample_li(&si.it, u) else {
                continue;
            };
            if is_black(ls.li) || ls.pdf == 0.0 {
                continue;
            }
            let f = bsdf.f(wo, ls.wi, BxdfType::ALL);
            if !is_black(f) {
                stats.shadow_rays += 1;
                if ls.vis.unoccluded(scene.shadow_bvh(skips.occluders)) {
                    l += f * ls.li * ls.wi.dot(n).abs() / ls.pdf;
                }
            }
        }
        if depth + 1 < self.setup.whitted.max_depth {
            if skips.specular && !self.setup.needs.specular {
                // No material is specular: the reflection's and transmission's samples that
                // pbrt-v3 draws are consumed
                sampler.skip_2d_n(2);
                return l;
            }
            for kind in [BxdfType::REFLECTION, BxdfType::TRANSMISSION] {
                if skips.specular && bsdf.num_components(kind | BxdfType::SPECULAR) == 0 {
                    // Nothing to follow; the sample pbrt-v3 draws is consumed
                    sampler.skip_2d();
                    continue;
                }
                l += self.specular(si, &bsdf, kind, sampler, depth, stats);
            }
        }
        l
    }

    /// pbrt-v3's `SpecularReflect`/`SpecularTransmit`: follows the specular lobe of kind `kind`.
    fn specular(
        &self,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        kind: BxdfType,
        sampler: &mut impl Sampling,
        depth: i32,
        stats: &mut RenderStats,
    ) -> Spectrum {
        let flags = kind | BxdfType::SPECULAR;
        // The sample is drawn even when unused so the sample stream matches pbrt-v3's. With
        // at most one matching lobe, a delta lobe, BSDF::sample_f does not read it.
        let u = if self.setup.skips.samples && bsdf.num_components(flags) <= 1 {
            sampler.skip_2d();
            Vec2::ZERO
        } else {
            sampler.get_2d()
        };
        if bsdf.num_components(flags) == 0 {
            return Spectrum::ZERO;
        }
        let wo = si.it.wo;
        let ns = si.shading.n;
        let Some(bs) = bsdf.sample_f(wo, u, flags) else {
            return Spectrum::ZERO;
        };
        let cos = bs.wi.dot(ns).abs();
        if bs.pdf > 0.0 && !is_black(bs.f) && cos != 0.0 {
            let ray = si.spawn_ray(bs.wi);
            if kind == BxdfType::REFLECTION {
                stats.reflection_rays += 1;
            } else {
                stats.transmission_rays += 1;
            }
            return bs.f * self.li(ray, sampler, depth + 1, stats) * cos / bs.pdf;
        }
        Spectrum::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_bounds_in_row_order() {
        let b = Bounds2i {
            min: IVec2::new(-2, -2),
            max: IVec2::new(258, 100),
        };
        let t = tiles(b);
        assert_eq!(t.len(), 17 * 7);
        assert_eq!(t[0].min, IVec2::new(-2, -2));
        assert_eq!(t[1].min, IVec2::new(14, -2));
        assert_eq!(t[16].max, IVec2::new(258, 14));
        let area: i64 = t.iter().map(|b| b.area()).sum();
        assert_eq!(area, b.area());
    }

    fn needs_of(scene: &str) -> RenderSetup {
        let options = crate::api::Options {
            outfile: Some("unused.exr".into()),
            ..Default::default()
        };
        crate::api::load_scene_str(scene, "unread.pbrt", options)
            .unwrap_or_else(|d| panic!("{}", d[0]))
            .0
    }

    const LIGHTS: &str = r#"LightSource "point" "rgb I" [1 1 1]
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [1 1 1]
  Shape "sphere" "float radius" [0.1]
AttributeEnd
LightSource "spot" "rgb I" [1 1 1]
"#;

    #[test]
    fn unread_dimensions_are_the_cameras_the_delta_lights_and_past_the_lights() {
        // Matte only: the point (2) and spot (4) lights' samples and all after the lights
        let matte = needs_of(&format!(
            "WorldBegin\n{LIGHTS}Material \"matte\"\nShape \"sphere\"\nWorldEnd"
        ));
        let lights = &matte.scene.lights;
        assert_eq!(lights.len(), 3);
        let (u1, u2) = unread_dimensions(Skips::ALL, &matte.needs, lights);
        assert_eq!(u1, !0);
        assert_eq!(u2, 0b10110 | !0 << 5);
        // The lens and the point and spot lights' samples need the `samples` switch
        let no_samples = Skips::ALL.with("samples", false).unwrap();
        assert_eq!(
            unread_dimensions(no_samples, &matte.needs, lights),
            (!1, !0 << 5)
        );
        let no_specular = Skips::ALL.with("specular", false).unwrap();
        assert_eq!(
            unread_dimensions(no_specular, &matte.needs, lights),
            (!0, 0b10110)
        );

        // A mirror follows reflections: the dimensions after the lights are read
        let mirror = needs_of(&format!(
            "WorldBegin\n{LIGHTS}Material \"mirror\"\nShape \"sphere\"\nWorldEnd"
        ));
        let (_, u2) = unread_dimensions(Skips::ALL, &mirror.needs, &mirror.scene.lights);
        assert_eq!(u2, 0b10110);
    }
}
