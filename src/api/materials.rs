//! Materials from `Material`/`MakeNamedMaterial` parameters, pbrt-v3's `MakeMaterial` and
//! `TextureParams` (shape parameters override material parameters; constant textures).

use super::*;

impl SceneBuilder {
    /// The material for a shape: the current one, or a copy with the shape's own parameters
    /// taking precedence when the shape carries material parameters (pbrt-v3
    /// `GetMaterialForShape`).
    pub(super) fn material_for_shape(&mut self, shape_params: &ParamSet) -> u32 {
        let current = self.gs.material.clone();
        if current.index == NO_MATERIAL || !shape_may_override_material(shape_params) {
            return current.index;
        }
        let mut diags = Vec::new();
        let m = make_material(
            &current.name,
            Some(shape_params),
            &current.params,
            &self.gs.textures,
            None,
            &mut diags,
        );
        self.add_material(m, diags)
    }

    /// Reports a new material's diagnostics and adds it to the scene; its index, or
    /// [`NO_MATERIAL`] for none.
    fn add_material(&mut self, m: Option<Material>, diags: Vec<Diagnostic>) -> u32 {
        for d in diags {
            self.report(d);
        }
        match m {
            Some(m) => {
                self.materials.push(m);
                (self.materials.len() - 1) as u32
            }
            None => NO_MATERIAL,
        }
    }

    pub(super) fn new_material(&mut self, name: &str, params: &ParamSet, loc: &Loc) -> u32 {
        let mut diags = Vec::new();
        let m = make_material(name, None, params, &self.gs.textures, Some(loc), &mut diags);
        self.add_material(m, diags)
    }
}

/// Whether shape parameters might set material parameters (pbrt-v3 checks for textures and
/// spectrum/float values other than the shape's own).
pub(super) fn shape_may_override_material(params: &ParamSet) -> bool {
    use pbrt_parser::ParamType as T;
    params.iter().any(|p| {
        matches!(
            p.value.param_type(),
            T::Texture | T::Rgb | T::Xyz | T::Blackbody | T::Spectrum
        ) || (p.value.param_type() == T::Float && !SHAPE_FLOAT_PARAMS.contains(&p.name.as_str()))
    })
}

pub(super) const SHAPE_FLOAT_PARAMS: &[&str] = &[
    "radius",
    "zmin",
    "zmax",
    "phimax",
    "height",
    "innerradius",
    "alpha",
    "shadowalpha",
    "uv",
    "st",
    "edgelength",
];

/// Converts a parsed spectrum to RGB, as pbrt-v3's `RGBSpectrum` would hold it.
#[must_use]
pub fn spectrum_to_rgb(v: &SpectrumValue) -> Spectrum {
    match v {
        SpectrumValue::Rgb(c) => Vec3::from_array(*c),
        SpectrumValue::Xyz(c) => spectrum::xyz_to_rgb(*c),
        SpectrumValue::Blackbody { temperature, scale } => {
            spectrum::blackbody_rgb(*temperature) * *scale
        }
        SpectrumValue::Samples(s) => spectrum::sampled_to_rgb(s),
    }
}

/// pbrt-v3's `TextureParams`: material parameters looked up first in the shape's parameters,
/// then the material's, through named textures where a `texture` parameter names one.
pub(super) struct MaterialParams<'a> {
    geom: Option<&'a ParamSet>,
    mat: &'a ParamSet,
    textures: &'a Textures,
    diags: &'a mut Vec<Diagnostic>,
}

impl MaterialParams<'_> {
    pub(super) fn texture_name(&self, name: &str) -> Option<(String, Loc)> {
        let find = |ps: &ParamSet| {
            ps.find_texture(name)
                .map(|t| (t, ps.loc_of(name).cloned().unwrap_or_else(Loc::unknown)))
        };
        self.geom.and_then(find).or_else(|| find(self.mat))
    }

    pub(super) fn spectrum(&mut self, name: &str, default: Spectrum) -> Spectrum {
        if let Some((tex, loc)) = self.texture_name(name) {
            match self.textures.spectrum.get(&tex) {
                Some(Some(v)) => return *v,
                Some(None) => return default,
                None => self.diags.push(Diagnostic::error(
                    &loc,
                    format!(
                        "Couldn't find spectrum texture named \"{tex}\" for parameter \"{name}\""
                    ),
                )),
            }
        }
        let v = self
            .mat
            .find_one_spectrum(name)
            .map_or(default, |s| spectrum_to_rgb(&s));
        self.geom
            .and_then(|g| g.find_one_spectrum(name))
            .map_or(v, |s| spectrum_to_rgb(&s))
    }

    pub(super) fn float(&mut self, name: &str, default: f32) -> f32 {
        if let Some((tex, loc)) = self.texture_name(name) {
            match self.textures.float.get(&tex) {
                Some(Some(v)) => return *v,
                Some(None) => return default,
                None => self.diags.push(Diagnostic::error(
                    &loc,
                    format!("Couldn't find float texture named \"{tex}\" for parameter \"{name}\""),
                )),
            }
        }
        let v = self.mat.find_one_float(name, default);
        self.geom.map_or(v, |g| g.find_one_float(name, v))
    }
}

/// pbrt-v3 `MakeMaterial`: `None` for `""`/`"none"`/`"interface"` (no surface scattering).
///
/// `directive` is the location of the `Material`/`MakeNamedMaterial` directive: warnings about
/// the material itself (unknown type, unused parameters) are reported there. It is `None` when a
/// shape's parameters re-create an already reported material, so they are not reported twice.
pub(super) fn make_material(
    name: &str,
    geom: Option<&ParamSet>,
    mat: &ParamSet,
    textures: &Textures,
    directive: Option<&Loc>,
    diags: &mut Vec<Diagnostic>,
) -> Option<Material> {
    // Warnings about the material itself, kept only when `directive` is given.
    let mut name_diags = Vec::new();
    let directive_loc = directive.cloned().unwrap_or_else(Loc::unknown);
    let mut mp = MaterialParams {
        geom,
        mat,
        textures,
        diags,
    };
    let material = match name {
        "" | "none" | "interface" => return None,
        "matte" => Material::Matte {
            kd: mp.spectrum("Kd", Vec3::splat(0.5)),
            sigma: mp.float("sigma", 0.0),
        },
        "mirror" => Material::Mirror {
            kr: mp.spectrum("Kr", Vec3::splat(0.9)),
        },
        "glass" => {
            let kr = mp.spectrum("Kr", Vec3::ONE);
            let kt = mp.spectrum("Kt", Vec3::ONE);
            let eta = if mat.find_floats("eta").is_some()
                || geom.is_some_and(|g| g.find_floats("eta").is_some())
                || mp.texture_name("eta").is_some()
            {
                mp.float("eta", 1.5)
            } else {
                mp.float("index", 1.5)
            };
            let urough = mp.float("uroughness", 0.0);
            let vrough = mp.float("vroughness", 0.0);
            if urough != 0.0 || vrough != 0.0 {
                let loc = mat
                    .loc_of("uroughness")
                    .or_else(|| mat.loc_of("vroughness"))
                    .cloned()
                    .unwrap_or_else(Loc::unknown);
                name_diags.push(Diagnostic::warning(
                    &loc,
                    "rough glass is not supported; rendering it as smooth glass",
                ));
            }
            let _ = mp.float("roughness", 0.0);
            let _ = mat.find_one_bool("remaproughness", true);
            Material::Glass { kr, kt, eta }
        }
        "plastic" | "metal" | "uber" | "substrate" | "translucent" | "disney" | "hair"
        | "fourier" | "kdsubsurface" | "subsurface" | "mix" => {
            name_diags.push(Diagnostic::warning(
                &directive_loc,
                format!("material \"{name}\" is not supported by pbrt-rs; using \"matte\" with its \"Kd\""),
            ));
            for p in mat.iter() {
                p.mark_used();
            }
            Material::Matte {
                kd: mp.spectrum("Kd", Vec3::splat(0.5)),
                sigma: 0.0,
            }
        }
        _ => {
            name_diags.push(Diagnostic::warning(
                &directive_loc,
                format!("Material \"{name}\" unknown. Using \"matte\"."),
            ));
            Material::Matte {
                kd: mp.spectrum("Kd", Vec3::splat(0.5)),
                sigma: mp.float("sigma", 0.0),
            }
        }
    };
    let _ = mat.find_texture("bumpmap");
    if directive.is_some() {
        diags.extend(name_diags);
        diags.extend(mat.report_unused());
    }
    Some(material)
}
