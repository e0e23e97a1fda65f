//! Writes a scene with one inline `trianglemesh` for the peak-memory measurements:
//! `cargo run --release -p pbrt-parser --example gen_mesh -- TRIANGLES OUT.pbrt`.
//! It has TRIANGLES/2 vertices with pseudo-random coordinates of about 6 significant digits
//! and 3*TRIANGLES pseudo-random indices below the vertex count.

use std::io::Write;

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(tris), Some(out)) = (
        args.next().and_then(|n| n.parse::<usize>().ok()),
        args.next(),
    ) else {
        eprintln!("usage: gen_mesh TRIANGLES OUT.pbrt");
        std::process::exit(2);
    };
    let verts = (tris / 2).max(3);
    let mut f = std::io::BufWriter::new(std::fs::File::create(&out).expect("create output"));
    // xorshift64: reproducible without a dependency
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let mut w = || -> std::io::Result<()> {
        writeln!(f, "WorldBegin\nShape \"trianglemesh\"\n  \"point3 P\" [")?;
        for _ in 0..verts {
            for _ in 0..3 {
                // 4 decimals in [-100, 100): about 6 significant digits
                let v = (next() % 2_000_000) as f64 / 10_000.0 - 100.0;
                write!(f, "{v:.4} ")?;
            }
            writeln!(f)?;
        }
        writeln!(f, "]\n  \"integer indices\" [")?;
        for i in 0..tris * 3 {
            write!(f, "{} ", next() % verts as u64)?;
            if i % 12 == 11 {
                writeln!(f)?;
            }
        }
        writeln!(f, "]\nWorldEnd")?;
        f.flush()
    };
    w().expect("write output");
}
