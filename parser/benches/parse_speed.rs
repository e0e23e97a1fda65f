//! Parsing throughput on a generated file of large float/int arrays
//! (a 100k-triangle inline `trianglemesh` repeated). Run with
//! `cargo bench -p pbrt-parser`; prints MB/s from memory and from a file, each the best of
//! five runs in wall time and in time on a CPU, then criterion's statistics of `parse_str` on
//! one such mesh (wall time, with its spread over the samples).

use std::time::Instant;

use criterion::{Criterion, Throughput};

use pbrt_parser::{parse_file, parse_str, Loc, ParamSet, ParserTarget};

/// Counts the numbers it receives and ignores everything else.
#[derive(Default)]
struct Count(usize);

macro_rules! ignore {
    ($($f:ident($($a:ty),*);)*) => { $(fn $f(&mut self, $(_: $a,)* _: &Loc) {})* };
}

impl ParserTarget for Count {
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
        self.0 += params.find_point3s("P").map_or(0, <[f32]>::len);
        self.0 += params.find_ints("indices").map_or(0, <[i32]>::len);
    }
}

/// A mesh of `tris` triangles with pseudo-random coordinates.
fn mesh(tris: usize) -> String {
    let mut s = String::from("WorldBegin\nShape \"trianglemesh\"\n  \"point3 P\" [\n");
    let mut x: u32 = 12345;
    for _ in 0..tris * 3 {
        for _ in 0..3 {
            x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let v = (x >> 8) as f32 / (1 << 24) as f32 * 200.0 - 100.0;
            s.push_str(&format!("{v} "));
        }
        s.push('\n');
    }
    s.push_str("]\n  \"integer indices\" [\n");
    for i in 0..tris * 3 {
        s.push_str(&format!("{i} "));
    }
    s.push_str("]\nWorldEnd\n");
    s
}

/// Time this thread has run on a CPU, in seconds (Linux `/proc/thread-self/schedstat`): on a
/// machine shared with other work, wall time also counts the time spent waiting for a core.
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}

fn main() {
    let text = mesh(100_000).repeat(4);
    let mb = text.len() as f64 / 1e6;
    let path = std::env::temp_dir().join(format!("pbrt-parse-speed-{}.pbrt", std::process::id()));
    std::fs::write(&path, &text).expect("write the bench file");
    // From memory (`parse_str`) and from the file, read through the parser's window; the best
    // wall time and the best time on a CPU of five runs each.
    let mut best = [[f64::INFINITY; 2]; 2];
    for _ in 0..5 {
        for (i, best) in best.iter_mut().enumerate() {
            let mut t = Count::default();
            let (start, cpu) = (Instant::now(), cpu_seconds());
            let res = if i == 0 {
                parse_str(&text, "bench.pbrt", &mut t)
            } else {
                parse_file(&path, &mut t)
            };
            res.expect("generated file parses");
            best[0] = best[0].min(start.elapsed().as_secs_f64());
            if let (Some(a), Some(b)) = (cpu, cpu_seconds()) {
                best[1] = best[1].min(b - a);
            }
            assert_eq!(t.0, 4 * 100_000 * 3 * 4);
        }
    }
    let _ = std::fs::remove_file(&path);
    for (what, [wall, cpu]) in ["text", "file"].iter().zip(best) {
        print!(
            "parsed {mb:.1} MB of {what} in {wall:.3} s: {:.0} MB/s",
            mb / wall
        );
        if cpu.is_finite() {
            print!(" ({:.0} MB/s of CPU time)", mb / cpu);
        }
        println!();
    }
    criterion_parse();
}

/// criterion's measurement of `parse_str` on one 100k-triangle mesh.
fn criterion_parse() {
    let text = mesh(100_000);
    let mut c = Criterion::default().sample_size(10).configure_from_args();
    let mut g = c.benchmark_group("parse");
    g.throughput(Throughput::Bytes(text.len() as u64));
    g.bench_function("trianglemesh_100k", |b| {
        b.iter(|| {
            let mut t = Count::default();
            parse_str(&text, "bench.pbrt", &mut t).expect("generated text parses");
            t.0
        })
    });
    g.finish();
    c.final_summary();
}
