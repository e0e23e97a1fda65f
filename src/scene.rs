//! The scene a render reads: primitives in a BVH, lights, materials (pbrt-v3's `Scene`), and
//! what the integrator needs besides (camera, sampler, film, Whitted settings).

use crate::bvh::{Bvh, MeshPrimitive, Primitive};
use crate::camera::Camera;
use crate::film::{Bounds2i, Film};
use crate::geometry::{Bounds3, Ray};
use crate::interaction::SurfaceInteraction;
use crate::lights::Light;
use crate::materials::Material;
use crate::samplers::Sampler;
use crate::skip::{LightReach, SceneNeeds, Skips};

/// Geometry, lights and materials.
#[derive(Debug, Default)]
pub struct Scene {
    pub bvh: Bvh,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub world_bound: Bounds3,
    /// Indices of lights whose [`Light::le`] can be non-zero (infinite lights).
    pub infinite_lights: Vec<usize>,
    /// The primitives that can block a shadow ray, when that leaves out some of `bvh` in a
    /// scene of at most [`crate::occluders::MAX_PRIMITIVES`] primitives (see
    /// [`crate::occluders`]).
    pub occluders: Option<Bvh>,
}

impl Scene {
    /// Builds the BVH of `prims` and `meshes` (and the [`Scene::occluders`] one) and lets
    /// each light see the world bounds (pbrt-v3 `Light::Preprocess`).
    #[must_use]
    pub fn new(
        prims: Vec<Primitive>,
        meshes: Vec<MeshPrimitive>,
        mut lights: Vec<Light>,
        materials: Vec<Material>,
    ) -> Scene {
        // The occluders come first: the scene's BVH gives up the meshes' positions
        let reach: Vec<LightReach> = lights.iter().map(LightReach::of).collect();
        let occluders = crate::occluders::occluders(&prims, &meshes, &reach);
        let bvh = Bvh::build_with_meshes(prims, meshes, 4);
        let world_bound = bvh.world_bound();
        for light in &mut lights {
            light.preprocess(&world_bound);
        }
        let infinite_lights = lights
            .iter()
            .enumerate()
            .filter(|(_, l)| l.flags().0 & crate::lights::LightFlags::INFINITE.0 != 0)
            .map(|(i, _)| i)
            .collect();
        Scene {
            bvh,
            lights,
            materials,
            world_bound,
            infinite_lights,
            occluders,
        }
    }

    /// The BVH shadow rays are traced against: [`Scene::occluders`] if there is one and
    /// `use_occluders`, else the whole scene's.
    #[must_use]
    #[inline]
    pub fn shadow_bvh(&self, use_occluders: bool) -> &Bvh {
        match &self.occluders {
            Some(bvh) if use_occluders => bvh,
            _ => &self.bvh,
        }
    }

    /// The closest intersection along `ray`, shortening `ray.t_max` to it.
    pub fn intersect(&self, ray: &mut Ray) -> Option<SurfaceInteraction> {
        self.bvh.intersect(ray)
    }

    /// [`Scene::intersect`]; with `lean`, triangle hits leave out `(u, v)` and `dndu`/`dndv`
    /// (see [`crate::skip`]).
    pub fn intersect_with(&self, ray: &mut Ray, lean: bool) -> Option<SurfaceInteraction> {
        self.bvh.intersect_with(ray, lean)
    }

    /// [`Scene::intersect_with`], the interaction written into `si`; whether anything was hit.
    pub fn intersect_into(&self, ray: &mut Ray, lean: bool, si: &mut SurfaceInteraction) -> bool {
        self.bvh.intersect_into(ray, lean, si)
    }

    /// Whether anything blocks `ray` before `ray.t_max`.
    #[must_use]
    pub fn intersect_p(&self, ray: &Ray) -> bool {
        self.bvh.intersect_p(ray)
    }
}

/// `Integrator "whitted" "integer maxdepth" [5] "integer pixelbounds" [x0 x1 y0 y1]`.
#[derive(Clone, Copy, Debug)]
pub struct WhittedSettings {
    pub max_depth: i32,
    pub pixel_bounds: Bounds2i,
}

/// Everything one render needs, as built from a scene file.
#[derive(Debug)]
pub struct RenderSetup {
    pub scene: Scene,
    pub camera: Camera,
    pub sampler: Sampler,
    pub film: Film,
    pub whitted: WhittedSettings,
    /// What the scene uses, found when it was built.
    pub needs: SceneNeeds,
    /// Which unused work the render skips (all by default).
    pub skips: Skips,
}
