//! Turning the options block (`Camera`, `Sampler`, `Film`, `PixelFilter`, `Integrator`) into
//! the render's camera, sampler, film and Whitted settings, as pbrt-v3's `RenderOptions` do.

use super::*;
use crate::skip::{SceneNeeds, Skips};

impl SceneBuilder {
    /// Finishes the scene: builds the BVH, camera, film and sampler.
    ///
    /// # Errors
    /// A description of what is missing or wrong (the render cannot start).
    pub fn finish(mut self) -> Result<(RenderSetup, Vec<Diagnostic>), Vec<Diagnostic>> {
        let unknown = Loc::unknown();
        if !self.world_ended {
            self.warn(&unknown, "scene has no WorldEnd; rendering what was read");
        }
        if let Some(text) = self.options.sampler.take() {
            if let Some(replacement) = self.sampler_override(&text) {
                self.sampler = Some(replacement);
            }
        }
        if self.error_count() > 0 {
            return Err(self.diagnostics);
        }
        // Filter
        let (fname, fparams, floc) =
            self.filter
                .take()
                .unwrap_or(("box".into(), ParamSet::default(), unknown.clone()));
        let filter = match make_filter(&fname, &fparams) {
            Ok(Some(f)) => f,
            Ok(None) => {
                self.warn(
                    &floc,
                    format!("pixel filter \"{fname}\" unknown; using \"box\""),
                );
                Filter::boxed(Vec2::splat(crate::filters::defaults::BOX_RADIUS))
            }
            Err(msg) => {
                self.error(&floc, msg);
                return Err(self.diagnostics);
            }
        };
        self.report_unused(&fparams);
        // Film
        let (film_name, film_params, film_loc) =
            self.film
                .take()
                .unwrap_or(("image".into(), ParamSet::default(), unknown.clone()));
        if film_name != "image" {
            self.warn(
                &film_loc,
                format!("film \"{film_name}\" unknown; using \"image\""),
            );
        }
        let film = match self.make_film(&film_params, &film_loc, filter) {
            Ok(f) => f,
            Err(msg) => {
                self.error(&film_loc, msg);
                return Err(self.diagnostics);
            }
        };
        self.report_unused(&film_params);
        // Camera
        let (cam_name, cam_params, cam_loc, cam_ctm) = self.camera.take().unwrap_or((
            "perspective".into(),
            ParamSet::default(),
            unknown.clone(),
            [Transform::IDENTITY; 2],
        ));
        let mut diags = Vec::new();
        let cp =
            CameraParams::from_params(&cam_name, &cam_params, &cam_loc, &mut |d| diags.push(d));
        for d in diags {
            self.report(d);
        }
        let cp = match cp {
            Some(cp) => cp,
            None => {
                self.warn(
                    &cam_loc,
                    format!("camera \"{cam_name}\" unknown; using \"perspective\""),
                );
                CameraParams::from_params("perspective", &cam_params, &cam_loc, &mut |_| {})
                    .expect("perspective")
            }
        };
        self.report_unused(&cam_params);
        let res = film.full_resolution();
        let camera = Camera::new(
            &cp,
            cam_ctm[0].inverse(),
            Vec2::new(res.x as f32, res.y as f32),
        );
        // Sampler
        let (sname, sparams, sloc) =
            self.sampler
                .take()
                .unwrap_or(("halton".into(), ParamSet::default(), unknown.clone()));
        let sampler = self.make_sampler(&sname, &sparams, &sloc, film.sample_bounds());
        self.report_unused(&sparams);
        // Integrator
        let (iname, iparams, iloc) =
            self.integrator
                .take()
                .unwrap_or(("path".into(), ParamSet::default(), unknown.clone()));
        if iloc.is_unknown() {
            self.warn(
                &iloc,
                "no Integrator directive; pbrt-v3's default \"path\" is not supported, rendering with \"whitted\"",
            );
        } else if iname != "whitted" {
            self.warn(
                &iloc,
                format!("integrator \"{iname}\" is not supported; rendering with \"whitted\""),
            );
        }
        let whitted = self.make_whitted(&iparams, &iloc, film.sample_bounds());
        self.report_unused(&iparams);
        if self.error_count() > 0 {
            return Err(self.diagnostics);
        }
        let Geometry { prims, meshes } = std::mem::take(&mut self.primitives);
        let scene = Scene::new(
            prims,
            meshes,
            std::mem::take(&mut self.lights),
            std::mem::take(&mut self.materials),
        );
        let needs = SceneNeeds::analyze(&scene, &camera);
        Ok((
            RenderSetup {
                scene,
                camera,
                sampler,
                film,
                whitted,
                needs,
                skips: Skips::ALL,
            },
            self.diagnostics,
        ))
    }

    pub(super) fn make_film(
        &mut self,
        params: &ParamSet,
        loc: &Loc,
        filter: Filter,
    ) -> Result<Film, String> {
        let mut filename = params.find_one_string("filename", "");
        if let Some(out) = self.options.outfile.clone() {
            if !filename.is_empty() {
                self.warn(loc, format!("output filename \"{}\" from the command line overrides \"{filename}\" from the scene", out.display()));
            }
            filename = out.to_string_lossy().into_owned();
        }
        if filename.is_empty() {
            filename = "pbrt.exr".into();
        }
        let xres = params.find_one_int("xresolution", 1280);
        let yres = params.find_one_int("yresolution", 720);
        let mut crop = [0.0, 1.0, 0.0, 1.0];
        match params.find_floats("cropwindow") {
            Some(cr) if cr.len() == 4 => {
                crop = [
                    cr[0].min(cr[1]),
                    cr[0].max(cr[1]),
                    cr[2].min(cr[3]),
                    cr[2].max(cr[3]),
                ]
                .map(|v| v.clamp(0.0, 1.0));
            }
            Some(cr) => self.error(
                loc,
                format!(
                    "{} values supplied for \"cropwindow\". Expected 4.",
                    cr.len()
                ),
            ),
            None => {
                if let Some(cw) = self.options.crop_window {
                    crop = [
                        cw[0].min(cw[1]),
                        cw[0].max(cw[1]),
                        cw[2].min(cw[3]),
                        cw[2].max(cw[3]),
                    ]
                    .map(|v| v.clamp(0.0, 1.0));
                }
            }
        }
        let scale = params.find_one_float("scale", 1.0);
        let diagonal = params.find_one_float("diagonal", 35.0);
        let max_lum = params.find_one_float("maxsampleluminance", f32::INFINITY);
        let film = Film::new(
            IVec2::new(xres, yres),
            crop,
            filter,
            filename,
            scale,
            max_lum,
        )?;
        Ok(film
            .with_diagonal(diagonal)
            .with_variance(self.options.variance))
    }

    pub(super) fn make_sampler(
        &mut self,
        name: &str,
        params: &ParamSet,
        loc: &Loc,
        bounds: Bounds2i,
    ) -> Sampler {
        use crate::samplers as d;
        let seed = self.options.seed;
        let spp_override = self.options.spp;
        let spp = |def: u32| -> u32 {
            spp_override
                .unwrap_or_else(|| params.find_one_int("pixelsamples", def as i32).max(1) as u32)
        };
        // Pixel samplers precompute `spp * dimensions` samples for every pixel: refuse counts
        // that cannot be held rather than abort on allocation.
        let int = |n: &str, def: u32| i64::from(params.find_one_int(n, def as i32).max(1));
        let precomputed = match name {
            "stratified" => Some((
                spp_override.map_or_else(
                    || {
                        int("xsamples", d::STRATIFIED_DEFAULT_X_SAMPLES)
                            * int("ysamples", d::STRATIFIED_DEFAULT_Y_SAMPLES)
                    },
                    i64::from,
                ),
                int("dimensions", d::STRATIFIED_DEFAULT_DIMENSIONS),
            )),
            "lowdiscrepancy" | "02sequence" => Some((
                i64::from(spp(d::ZERO_TWO_DEFAULT_PIXEL_SAMPLES)),
                int("dimensions", d::ZERO_TWO_DEFAULT_DIMENSIONS),
            )),
            "maxmindist" => Some((
                i64::from(spp(d::MAX_MIN_DIST_DEFAULT_PIXEL_SAMPLES)),
                int("dimensions", d::MAX_MIN_DIST_DEFAULT_DIMENSIONS),
            )),
            _ => None,
        };
        if let Some((n, dims)) = precomputed {
            // (Rounding up to a power of two at most doubles the count.)
            if n.saturating_mul(dims) > MAX_PRECOMPUTED_SAMPLES {
                self.error(
                    loc,
                    format!(
                        "sampler \"{name}\" with {n} samples per pixel in {dims} dimensions needs more memory than pbrt-rs allows (at most {MAX_PRECOMPUTED_SAMPLES} samples times dimensions); use \"halton\", \"sobol\" or \"random\" for very high sample counts"
                    ),
                );
                return Sampler::random(1, seed);
            }
        }
        let (sampler, warning) = match name {
            "halton" => {
                let center = params
                    .find_one_bool("samplepixelcenter", d::HALTON_DEFAULT_SAMPLE_PIXEL_CENTER);
                Sampler::halton(
                    spp(d::HALTON_DEFAULT_PIXEL_SAMPLES),
                    bounds.min,
                    bounds.max,
                    center,
                    seed,
                )
            }
            "sobol" => Sampler::sobol(
                spp(d::SOBOL_DEFAULT_PIXEL_SAMPLES),
                bounds.min,
                bounds.max,
                seed,
            ),
            "random" => (
                Sampler::random(spp(d::RANDOM_DEFAULT_PIXEL_SAMPLES), seed),
                None,
            ),
            "lowdiscrepancy" | "02sequence" => {
                let dims = params
                    .find_one_int("dimensions", d::ZERO_TWO_DEFAULT_DIMENSIONS as i32)
                    .max(1) as u32;
                Sampler::zero_two(spp(d::ZERO_TWO_DEFAULT_PIXEL_SAMPLES), dims, seed)
            }
            "maxmindist" => {
                let dims = params
                    .find_one_int("dimensions", d::MAX_MIN_DIST_DEFAULT_DIMENSIONS as i32)
                    .max(1) as u32;
                Sampler::max_min_dist(spp(d::MAX_MIN_DIST_DEFAULT_PIXEL_SAMPLES), dims, seed)
            }
            "stratified" => {
                let jitter = params.find_one_bool("jitter", d::STRATIFIED_DEFAULT_JITTER);
                let mut xs = params
                    .find_one_int("xsamples", d::STRATIFIED_DEFAULT_X_SAMPLES as i32)
                    .max(1) as u32;
                let mut ys = params
                    .find_one_int("ysamples", d::STRATIFIED_DEFAULT_Y_SAMPLES as i32)
                    .max(1) as u32;
                let dims = params
                    .find_one_int("dimensions", d::STRATIFIED_DEFAULT_DIMENSIONS as i32)
                    .max(1) as u32;
                let mut warning = None;
                if let Some(n) = spp_override {
                    (xs, ys) = stratified_grid(n);
                    if u64::from(xs) * u64::from(ys) != u64::from(n) {
                        warning = Some(format!(
                            "--spp {n} has no grid of near-square sides; the stratified sampler takes {xs}x{ys}"
                        ));
                    }
                }
                (Sampler::stratified(xs, ys, jitter, dims, seed), warning)
            }
            _ => {
                self.warn(loc, format!("sampler \"{name}\" unknown; using \"halton\""));
                Sampler::halton(
                    spp(d::HALTON_DEFAULT_PIXEL_SAMPLES),
                    bounds.min,
                    bounds.max,
                    false,
                    seed,
                )
            }
        };
        if let Some(w) = warning {
            self.warn(loc, w);
        }
        sampler
    }

    pub(super) fn make_whitted(
        &mut self,
        params: &ParamSet,
        loc: &Loc,
        sample_bounds: Bounds2i,
    ) -> WhittedSettings {
        let mut max_depth = params.find_one_int("maxdepth", 5);
        if max_depth > MAX_DEPTH {
            self.warn(
                loc,
                format!(
                    "\"maxdepth\" {max_depth} is more than pbrt-rs supports; using {MAX_DEPTH}"
                ),
            );
            max_depth = MAX_DEPTH;
        }
        let mut pixel_bounds = sample_bounds;
        if let Some(pb) = params.find_ints("pixelbounds") {
            if pb.len() == 4 {
                pixel_bounds = pixel_bounds.intersect(&Bounds2i {
                    min: IVec2::new(pb[0], pb[2]),
                    max: IVec2::new(pb[1], pb[3]),
                });
                if pixel_bounds.area() <= 0 {
                    self.error(loc, "Degenerate \"pixelbounds\" specified.");
                }
            } else {
                self.error(
                    loc,
                    format!(
                        "Expected four values for \"pixelbounds\" parameter. Got {}.",
                        pb.len()
                    ),
                );
            }
        }
        WhittedSettings {
            max_depth,
            pixel_bounds,
        }
    }
}

/// pbrt-v3's filter creation: `Ok(None)` for an unknown name, `Err` for unusable widths.
pub(super) fn make_filter(name: &str, params: &ParamSet) -> Result<Option<Filter>, String> {
    use crate::filters::defaults as d;
    let radius = |def: f32| {
        Vec2::new(
            params.find_one_float("xwidth", def),
            params.find_one_float("ywidth", def),
        )
    };
    let filter = match name {
        "box" => Filter::boxed(radius(d::BOX_RADIUS)),
        "gaussian" => Filter::gaussian(
            radius(d::GAUSSIAN_RADIUS),
            params.find_one_float("alpha", d::GAUSSIAN_ALPHA),
        ),
        "triangle" => Filter::triangle(radius(d::TRIANGLE_RADIUS)),
        "mitchell" => Filter::mitchell(
            radius(d::MITCHELL_RADIUS),
            params.find_one_float("B", d::MITCHELL_B),
            params.find_one_float("C", d::MITCHELL_C),
        ),
        "sinc" => Filter::sinc(
            radius(d::SINC_RADIUS),
            params.find_one_float("tau", d::SINC_TAU),
        ),
        _ => return Ok(None),
    };
    crate::filters::validate_radius(filter.radius())
        .map_err(|e| format!("PixelFilter \"{name}\": {e}"))?;
    Ok(Some(filter))
}

/// The stratified sampler's grid for `--spp n`: a near-square grid of exactly `n` samples
/// ([`crate::samplers::balanced_grid`]), otherwise the square nearest `n`.
fn stratified_grid(n: u32) -> (u32, u32) {
    if let Some(grid) = crate::samplers::balanced_grid(n.max(1)) {
        return grid;
    }
    let k = f64::from(n).sqrt() as u32;
    let (below, above) = (
        u64::from(k) * u64::from(k),
        u64::from(k + 1) * u64::from(k + 1),
    );
    let nearest = if u64::from(n) - below <= above - u64::from(n) {
        k
    } else {
        k + 1
    };
    (nearest, nearest)
}

#[cfg(test)]
mod tests {
    use super::stratified_grid;

    #[test]
    fn stratified_grid_takes_near_square_counts_exactly() {
        assert_eq!(stratified_grid(16), (4, 4));
        assert_eq!(stratified_grid(20), (5, 4));
        assert_eq!(stratified_grid(18), (6, 3));
        assert_eq!(stratified_grid(1), (1, 1));
        assert_eq!(stratified_grid(0), (1, 1));
        assert_eq!(stratified_grid(2), (2, 1));
        // Others round to the nearest square.
        assert_eq!(stratified_grid(17), (4, 4));
        assert_eq!(stratified_grid(23), (5, 5));
        assert_eq!(stratified_grid(u32::MAX - 1), (65536, 65536));
        assert_eq!(stratified_grid(u32::MAX), (65537, 65535));
    }
}
