//! Peak memory of parsing a scene file: `cargo run --release -p pbrt-parser --example
//! peak_memory -- scene.pbrt`. Keeps every Shape's parameters (as a renderer would until it has
//! built its meshes) and prints the bytes of parsed arrays against the file size and the peak
//! resident set size (Linux `/proc/self/status`), before and after parsing.

use pbrt_parser::{parse_file, Loc, ParamSet, ParamValue, ParserTarget};

#[derive(Default)]
struct Keep(Vec<ParamSet>);

macro_rules! ignore {
    ($($f:ident($($a:ty),*);)*) => { $(fn $f(&mut self, $(_: $a,)* _: &Loc) {})* };
}

impl ParserTarget for Keep {
    ignore! {
        identity(); translate([f32; 3]); scale([f32; 3]); rotate(f32, [f32; 3]);
        look_at([f32; 3], [f32; 3], [f32; 3]); concat_transform([f32; 16]); transform([f32; 16]);
        coordinate_system(&str); coord_sys_transform(&str); active_transform(pbrt_parser::ActiveTransform);
        transform_times(f32, f32); reverse_orientation(); camera(&str, ParamSet); sampler(&str, ParamSet);
        film(&str, ParamSet); pixel_filter(&str, ParamSet); integrator(&str, ParamSet);
        accelerator(&str, ParamSet); make_named_medium(&str, ParamSet); medium_interface(&str, &str);
        world_begin(); world_end(); attribute_begin(); attribute_end(); transform_begin(); transform_end();
        material(&str, ParamSet); make_named_material(&str, ParamSet); named_material(&str);
        texture(&str, &str, &str, ParamSet); light_source(&str, ParamSet); area_light_source(&str, ParamSet);
        object_begin(&str); object_end(); object_instance(&str);
    }
    fn shape(&mut self, _: &str, params: ParamSet, _: &Loc) {
        self.0.push(params);
    }
}

fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?.to_string();
            line.split_whitespace().nth(1)?.parse().ok()
        })
        .unwrap_or(0)
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: peak_memory scene.pbrt");
    let file_bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let before = peak_rss_kib();
    let mut keep = Keep::default();
    if let Err(e) = parse_file(std::path::Path::new(&path), &mut keep) {
        eprintln!("{e}");
        std::process::exit(1);
    }
    let after = peak_rss_kib();
    let array_bytes: usize = keep
        .0
        .iter()
        .flat_map(|ps| ps.iter())
        .map(|p| match &p.value {
            ParamValue::Float(v)
            | ParamValue::Point2(v)
            | ParamValue::Point3(v)
            | ParamValue::Vector3(v)
            | ParamValue::Normal(v) => v.len() * 4,
            ParamValue::Integer(v) => v.len() * 4,
            _ => 0,
        })
        .sum();
    let mib = |b: f64| b / (1024.0 * 1024.0);
    println!(
        "file {:.1} MiB, parsed arrays {:.1} MiB, peak RSS growth {:.1} MiB ({:.2}x the arrays, {:.2}x arrays + file)",
        mib(file_bytes as f64),
        mib(array_bytes as f64),
        mib((after - before) as f64 * 1024.0),
        (after - before) as f64 * 1024.0 / array_bytes.max(1) as f64,
        (after - before) as f64 * 1024.0 / (array_bytes as f64 + file_bytes as f64).max(1.0),
    );
}
