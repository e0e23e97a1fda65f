//! Shared by the fuzz targets (included with `#[path]`): a `ParserTarget` method for every
//! directive but `shape`, passing it on to the `CatWriter` in field `0`.

/// The pass-through methods, inside an `impl ParserTarget` whose type holds a `CatWriter` in
/// its field `0`.
macro_rules! pass_to_cat {
    () => {
        pass_to_cat! {
            identity(); translate(d: [f32; 3]); scale(s: [f32; 3]); rotate(a: f32, x: [f32; 3]);
            look_at(e: [f32; 3], l: [f32; 3], u: [f32; 3]); concat_transform(m: [f32; 16]);
            transform(m: [f32; 16]); coordinate_system(n: &str); coord_sys_transform(n: &str);
            active_transform(w: ActiveTransform); transform_times(s: f32, e: f32);
            reverse_orientation(); camera(n: &str, p: ParamSet); sampler(n: &str, p: ParamSet);
            film(n: &str, p: ParamSet); pixel_filter(n: &str, p: ParamSet);
            integrator(n: &str, p: ParamSet); accelerator(n: &str, p: ParamSet);
            make_named_medium(n: &str, p: ParamSet); medium_interface(i: &str, o: &str);
            world_begin(); world_end(); attribute_begin(); attribute_end(); transform_begin();
            transform_end(); material(n: &str, p: ParamSet);
            make_named_material(n: &str, p: ParamSet); named_material(n: &str);
            texture(n: &str, t: &str, c: &str, p: ParamSet); light_source(n: &str, p: ParamSet);
            area_light_source(n: &str, p: ParamSet); object_begin(n: &str); object_end();
            object_instance(n: &str);
        }
    };
    ($($f:ident($($a:ident: $t:ty),*);)*) => {
        $(fn $f(&mut self, $($a: $t,)* loc: &Loc) { self.0.$f($($a,)* loc) })*
    };
}
