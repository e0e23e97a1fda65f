//! Pixel reconstruction filters: pbrt-v3's `PixelFilter` directive.
//!
//! ```text
//! PixelFilter "gaussian" "float xwidth" [2] "float ywidth" [2] "float alpha" [2]
//! PixelFilter "box"        # default xwidth/ywidth 0.5
//! PixelFilter "triangle"   # default 2
//! PixelFilter "mitchell" "float B" [0.3333] "float C" [0.3333]   # default width 2
//! PixelFilter "sinc" "float tau" [3]                              # default width 4
//! ```
//!
//! pbrt calls the parameter "width" but it is the filter's *radius*: the filter is non-zero on
//! `[-xwidth, xwidth] x [-ywidth, ywidth]`. Each filter is evaluated in `f32` with the same
//! expression order as pbrt-v3 (`src/filters/*.h`), because the [`crate::film::Film`] tabulates
//! these values into its 16x16 filter table and the image must match pbrt-v3's.
//!
//! pbrt-v3's default filter (when the scene has no `PixelFilter`) is the box filter.

use glam::Vec2;

/// pbrt-v3's default parameters for each filter type (`Create*Filter` in `src/filters/`).
pub mod defaults {
    /// `PixelFilter "box"`: radius ("xwidth"/"ywidth") 0.5.
    pub const BOX_RADIUS: f32 = 0.5;
    /// `PixelFilter "gaussian"`: radius 2.
    pub const GAUSSIAN_RADIUS: f32 = 2.0;
    /// `PixelFilter "gaussian"`: "float alpha" 2.
    pub const GAUSSIAN_ALPHA: f32 = 2.0;
    /// `PixelFilter "triangle"`: radius 2.
    pub const TRIANGLE_RADIUS: f32 = 2.0;
    /// `PixelFilter "mitchell"`: radius 2.
    pub const MITCHELL_RADIUS: f32 = 2.0;
    /// `PixelFilter "mitchell"`: "float B" 1/3.
    pub const MITCHELL_B: f32 = 1.0 / 3.0;
    /// `PixelFilter "mitchell"`: "float C" 1/3.
    pub const MITCHELL_C: f32 = 1.0 / 3.0;
    /// `PixelFilter "sinc"`: radius 4.
    pub const SINC_RADIUS: f32 = 4.0;
    /// `PixelFilter "sinc"`: "float tau" 3.
    pub const SINC_TAU: f32 = 3.0;
    /// The filter pbrt-v3 uses when the scene has no `PixelFilter` directive.
    pub const DEFAULT_FILTER_NAME: &str = "box";
}

/// Largest filter radius [`validate_radius`] accepts, in pixels.
///
/// pbrt-v3 has no limit, but a radius this large already touches a 129x129 pixel footprint per
/// sample; larger values are almost certainly a typo and would make rendering crawl.
pub const MAX_RADIUS: f32 = 64.0;

/// Checks a filter radius ("xwidth", "ywidth") before a film is built with it.
///
/// Rejects zero, negative, NaN/infinite and absurdly large (> [`MAX_RADIUS`]) radii. pbrt-v3
/// crashes on a zero width (mmp/pbrt-v3 issue 160: the film tile divides by the radius).
pub fn validate_radius(r: Vec2) -> Result<(), String> {
    for (name, v) in [("xwidth", r.x), ("ywidth", r.y)] {
        if !v.is_finite() {
            return Err(format!(
                "filter \"{name}\" must be a finite number, got {v}"
            ));
        }
        if v <= 0.0 {
            return Err(format!("filter \"{name}\" must be positive, got {v}"));
        }
        if v > MAX_RADIUS {
            return Err(format!(
                "filter \"{name}\" {v} is too large (at most {MAX_RADIUS} pixels)"
            ));
        }
    }
    Ok(())
}

/// `PixelFilter "box"`: constant 1 over its support.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxFilter {
    pub radius: Vec2,
}

/// `PixelFilter "gaussian"`: `exp(-alpha x^2) - exp(-alpha r^2)`, clamped at 0, separable.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianFilter {
    pub radius: Vec2,
    pub alpha: f32,
    /// The Gaussian's value at the radius, subtracted so the filter reaches 0 there.
    exp_x: f32,
    exp_y: f32,
}

/// `PixelFilter "triangle"`: `max(0, r - |x|)`, separable (not normalised, as in pbrt-v3).
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleFilter {
    pub radius: Vec2,
}

/// `PixelFilter "mitchell"`: the Mitchell-Netravali cubic with parameters B and C.
#[derive(Clone, Debug, PartialEq)]
pub struct MitchellFilter {
    pub radius: Vec2,
    pub b: f32,
    pub c: f32,
    inv_radius: Vec2,
}

/// `PixelFilter "sinc"`: pbrt-v3's `LanczosSincFilter`, a sinc windowed by a wider sinc.
#[derive(Clone, Debug, PartialEq)]
pub struct LanczosSincFilter {
    pub radius: Vec2,
    pub tau: f32,
}

/// A pixel reconstruction filter; closed set, matched exhaustively.
#[derive(Clone, Debug, PartialEq)]
pub enum Filter {
    Box(BoxFilter),
    Gaussian(GaussianFilter),
    Triangle(TriangleFilter),
    Mitchell(MitchellFilter),
    Sinc(LanczosSincFilter),
}

impl Filter {
    /// `PixelFilter "box"` with the given radius. Named `boxed` because `box` is reserved.
    #[must_use]
    pub fn boxed(radius: Vec2) -> Filter {
        Filter::Box(BoxFilter { radius })
    }

    /// `PixelFilter "gaussian"` with the given radius and falloff `alpha`.
    #[must_use]
    pub fn gaussian(radius: Vec2, alpha: f32) -> Filter {
        Filter::Gaussian(GaussianFilter {
            radius,
            alpha,
            exp_x: (-alpha * radius.x * radius.x).exp(),
            exp_y: (-alpha * radius.y * radius.y).exp(),
        })
    }

    /// `PixelFilter "triangle"` with the given radius.
    #[must_use]
    pub fn triangle(radius: Vec2) -> Filter {
        Filter::Triangle(TriangleFilter { radius })
    }

    /// `PixelFilter "mitchell"` with the given radius and the B, C parameters.
    #[must_use]
    pub fn mitchell(radius: Vec2, b: f32, c: f32) -> Filter {
        Filter::Mitchell(MitchellFilter {
            radius,
            b,
            c,
            inv_radius: Vec2::new(1.0 / radius.x, 1.0 / radius.y),
        })
    }

    /// `PixelFilter "sinc"` with the given radius and the number of lobes `tau`.
    #[must_use]
    pub fn sinc(radius: Vec2, tau: f32) -> Filter {
        Filter::Sinc(LanczosSincFilter { radius, tau })
    }

    /// Builds a filter from its scene name with pbrt-v3's defaults for anything not given.
    ///
    /// `xwidth`/`ywidth` are the radii; `alpha` (gaussian), `b`/`c` (mitchell) and `tau` (sinc)
    /// are ignored by the other filters. Returns `Err` for unknown names or invalid radii.
    pub fn from_name(name: &str, params: &FilterParams) -> Result<Filter, String> {
        use defaults::*;
        let radius = |default: f32| {
            Vec2::new(
                params.xwidth.unwrap_or(default),
                params.ywidth.unwrap_or(default),
            )
        };
        let filter = match name {
            "box" => Filter::boxed(radius(BOX_RADIUS)),
            "gaussian" => Filter::gaussian(
                radius(GAUSSIAN_RADIUS),
                params.alpha.unwrap_or(GAUSSIAN_ALPHA),
            ),
            "triangle" => Filter::triangle(radius(TRIANGLE_RADIUS)),
            "mitchell" => Filter::mitchell(
                radius(MITCHELL_RADIUS),
                params.b.unwrap_or(MITCHELL_B),
                params.c.unwrap_or(MITCHELL_C),
            ),
            "sinc" => Filter::sinc(radius(SINC_RADIUS), params.tau.unwrap_or(SINC_TAU)),
            _ => return Err(format!("filter \"{name}\" unknown")),
        };
        validate_radius(filter.radius())?;
        Ok(filter)
    }

    /// The filter's radius in pixels (pbrt's "xwidth", "ywidth").
    #[must_use]
    pub fn radius(&self) -> Vec2 {
        match self {
            Filter::Box(f) => f.radius,
            Filter::Gaussian(f) => f.radius,
            Filter::Triangle(f) => f.radius,
            Filter::Mitchell(f) => f.radius,
            Filter::Sinc(f) => f.radius,
        }
    }

    /// The filter's value at offset `p` from its centre (pbrt-v3 `Filter::Evaluate`).
    ///
    /// Like pbrt-v3, this does not check that `p` is inside the support; the film only asks for
    /// points inside it.
    #[must_use]
    pub fn evaluate(&self, p: Vec2) -> f32 {
        match self {
            Filter::Box(_) => 1.0,
            Filter::Gaussian(f) => {
                let g = |d: f32, expv: f32| 0.0f32.max((-f.alpha * d * d).exp() - expv);
                g(p.x, f.exp_x) * g(p.y, f.exp_y)
            }
            Filter::Triangle(f) => {
                0.0f32.max(f.radius.x - p.x.abs()) * 0.0f32.max(f.radius.y - p.y.abs())
            }
            Filter::Mitchell(f) => {
                f.mitchell_1d(p.x * f.inv_radius.x) * f.mitchell_1d(p.y * f.inv_radius.y)
            }
            Filter::Sinc(f) => f.windowed_sinc(p.x, f.radius.x) * f.windowed_sinc(p.y, f.radius.y),
        }
    }
}

/// Optional `PixelFilter` parameters for [`Filter::from_name`]; `None` means pbrt's default.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FilterParams {
    pub xwidth: Option<f32>,
    pub ywidth: Option<f32>,
    pub alpha: Option<f32>,
    pub b: Option<f32>,
    pub c: Option<f32>,
    pub tau: Option<f32>,
}

impl MitchellFilter {
    /// The 1D Mitchell-Netravali cubic on `[-1, 1]` (the argument is `x / radius`).
    fn mitchell_1d(&self, x: f32) -> f32 {
        let (b, c) = (self.b, self.c);
        let x = (2.0 * x).abs();
        if x > 1.0 {
            ((-b - 6.0 * c) * x * x * x
                + (6.0 * b + 30.0 * c) * x * x
                + (-12.0 * b - 48.0 * c) * x
                + (8.0 * b + 24.0 * c))
                * (1.0 / 6.0)
        } else {
            ((12.0 - 9.0 * b - 6.0 * c) * x * x * x
                + (-18.0 + 12.0 * b + 6.0 * c) * x * x
                + (6.0 - 2.0 * b))
                * (1.0 / 6.0)
        }
    }
}

impl LanczosSincFilter {
    /// The normalised sinc `sin(pi x) / (pi x)`, 1 near 0.
    fn sinc(x: f32) -> f32 {
        let x = x.abs();
        if x < 1e-5 {
            return 1.0;
        }
        (std::f32::consts::PI * x).sin() / (std::f32::consts::PI * x)
    }

    /// The sinc windowed by the Lanczos window `sinc(x / tau)`, 0 beyond `radius`.
    fn windowed_sinc(&self, x: f32, radius: f32) -> f32 {
        let x = x.abs();
        if x > radius {
            return 0.0;
        }
        Self::sinc(x) * Self::sinc(x / self.tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() <= 1e-5 * (1.0 + b.abs())
    }

    #[test]
    fn box_is_one() {
        let f = Filter::boxed(Vec2::splat(0.5));
        assert_eq!(f.evaluate(Vec2::new(0.3, -0.2)), 1.0);
        assert_eq!(f.radius(), Vec2::splat(0.5));
    }

    #[test]
    fn gaussian_closed_form() {
        let f = Filter::gaussian(Vec2::new(2.0, 1.5), 2.0);
        let g = |d: f64, r: f64| ((-2.0 * d * d).exp() - (-2.0 * r * r).exp()).max(0.0);
        for &(x, y) in &[(0.0, 0.0), (0.5, 0.25), (1.0, -1.0), (1.9, 1.4), (2.5, 0.0)] {
            let want = (g(x, 2.0) * g(y, 1.5)) as f32;
            let got = f.evaluate(Vec2::new(x as f32, y as f32));
            assert!(close(got, want), "gaussian({x},{y}) = {got}, want {want}");
        }
        assert_eq!(f.evaluate(Vec2::new(2.0, 0.0)), 0.0);
    }

    #[test]
    fn triangle_closed_form() {
        let f = Filter::triangle(Vec2::new(2.0, 1.0));
        assert!(close(f.evaluate(Vec2::ZERO), 2.0));
        assert!(close(f.evaluate(Vec2::new(0.5, 0.5)), 1.5 * 0.5));
        assert!(close(f.evaluate(Vec2::new(-1.5, -0.25)), 0.5 * 0.75));
        assert_eq!(f.evaluate(Vec2::new(2.5, 0.0)), 0.0);
    }

    /// The Mitchell-Netravali cubic written independently, on `|x| in [0, 2]`.
    fn mitchell_ref(x: f64, b: f64, c: f64) -> f64 {
        let x = x.abs();
        if x < 1.0 {
            ((12.0 - 9.0 * b - 6.0 * c) * x.powi(3)
                + (-18.0 + 12.0 * b + 6.0 * c) * x * x
                + (6.0 - 2.0 * b))
                / 6.0
        } else if x < 2.0 {
            ((-b - 6.0 * c) * x.powi(3)
                + (6.0 * b + 30.0 * c) * x * x
                + (-12.0 * b - 48.0 * c) * x
                + (8.0 * b + 24.0 * c))
                / 6.0
        } else {
            0.0
        }
    }

    #[test]
    fn mitchell_closed_form() {
        let (b, c) = (1.0 / 3.0, 1.0 / 3.0);
        let f = Filter::mitchell(Vec2::new(2.0, 4.0), b as f32, c as f32);
        for &(x, y) in &[(0.0, 0.0), (0.3, 0.7), (1.0, 2.0), (1.6, -3.1), (-0.9, 3.9)] {
            // pbrt maps the radius to the cubic's [-2, 2] domain: t = 2 x / r.
            let want =
                (mitchell_ref(2.0 * x / 2.0, b, c) * mitchell_ref(2.0 * y / 4.0, b, c)) as f32;
            let got = f.evaluate(Vec2::new(x as f32, y as f32));
            assert!(close(got, want), "mitchell({x},{y}) = {got}, want {want}");
        }
        // Centre value is (6 - 2B)/6 squared.
        assert!(close(
            f.evaluate(Vec2::ZERO),
            ((6.0 - 2.0 / 3.0) / 6.0f32).powi(2)
        ));
        // Zero at the radius.
        assert!(f.evaluate(Vec2::new(2.0, 0.0)).abs() < 1e-6);
    }

    #[test]
    fn sinc_closed_form() {
        let f = Filter::sinc(Vec2::splat(4.0), 3.0);
        let s = |x: f64| {
            if x.abs() < 1e-9 {
                1.0
            } else {
                (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x)
            }
        };
        let w = |x: f64| {
            if x.abs() > 4.0 {
                0.0
            } else {
                s(x) * s(x / 3.0)
            }
        };
        for &(x, y) in &[(0.0, 0.0), (0.5, 0.0), (0.25, 1.5), (2.2, -3.3), (4.5, 0.0)] {
            let want = (w(x) * w(y)) as f32;
            let got = f.evaluate(Vec2::new(x as f32, y as f32));
            assert!(
                (got - want).abs() < 1e-5,
                "sinc({x},{y}) = {got}, want {want}"
            );
        }
        assert!(f.evaluate(Vec2::new(1.0, 0.0)).abs() < 1e-6);
    }

    #[test]
    fn defaults_match_pbrt_v3() {
        let p = FilterParams::default();
        assert_eq!(
            Filter::from_name("box", &p).unwrap().radius(),
            Vec2::splat(0.5)
        );
        let g = Filter::from_name("gaussian", &p).unwrap();
        assert_eq!(g, Filter::gaussian(Vec2::splat(2.0), 2.0));
        assert_eq!(
            Filter::from_name("triangle", &p).unwrap().radius(),
            Vec2::splat(2.0)
        );
        let m = Filter::from_name("mitchell", &p).unwrap();
        assert_eq!(m, Filter::mitchell(Vec2::splat(2.0), 1.0 / 3.0, 1.0 / 3.0));
        let s = Filter::from_name("sinc", &p).unwrap();
        assert_eq!(s, Filter::sinc(Vec2::splat(4.0), 3.0));
        assert!(Filter::from_name("lanczos", &p).is_err());
        let q = FilterParams {
            xwidth: Some(1.0),
            ..Default::default()
        };
        assert_eq!(
            Filter::from_name("gaussian", &q).unwrap().radius(),
            Vec2::new(1.0, 2.0)
        );
    }

    #[test]
    fn radius_validation() {
        assert!(validate_radius(Vec2::new(0.5, 2.0)).is_ok());
        assert!(validate_radius(Vec2::new(64.0, 64.0)).is_ok());
        for bad in [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, -1.0),
            Vec2::new(f32::NAN, 1.0),
            Vec2::new(1.0, f32::INFINITY),
            Vec2::new(65.0, 1.0),
        ] {
            assert!(validate_radius(bad).is_err(), "{bad:?} accepted");
        }
        let zero = FilterParams {
            xwidth: Some(0.0),
            ..Default::default()
        };
        assert!(Filter::from_name("box", &zero).is_err());
    }
}
