//! Writes the bumpy-grid scene of the README's scaling table: a binary PLY of about
//! TRIANGLES triangles, with per-vertex normals when `--normals` is given, and a scene that
//! renders it at 256x256 with 4 Halton samples and one point light:
//! `cargo run --release --example gen_grid -- TRIANGLES OUT_DIR [--normals] [--uv]`
//! writes `OUT_DIR/grid.ply` and `OUT_DIR/grid.pbrt` (`--uv` adds per-vertex uvs).

use std::io::Write;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let normals = args.iter().any(|a| a == "--normals");
    let uv = args.iter().any(|a| a == "--uv");
    let mut plain = args.iter().filter(|a| !a.starts_with("--"));
    let (Some(tris), Some(out)) = (
        plain.next().and_then(|n| n.parse::<u64>().ok()),
        plain.next(),
    ) else {
        eprintln!("usage: gen_grid TRIANGLES OUT_DIR [--normals] [--uv]");
        std::process::exit(2);
    };
    let out = Path::new(out);
    if let Err(e) = write_scene(tris, out, normals, uv) {
        eprintln!("gen_grid: {}: {e}", out.display());
        std::process::exit(1);
    }
}

/// The height of the grid at `(x, z)` in [0, 1]^2, and its normal.
fn surface(x: f32, z: f32) -> (f32, [f32; 3]) {
    let (f, a) = (12.0 * std::f32::consts::PI, 0.02);
    let y = a * (f * x).sin() * (f * z).cos();
    let dx = a * f * (f * x).cos() * (f * z).cos();
    let dz = -a * f * (f * x).sin() * (f * z).sin();
    let len = (dx * dx + 1.0 + dz * dz).sqrt();
    (y, [-dx / len, 1.0 / len, -dz / len])
}

fn write_scene(tris: u64, out: &Path, normals: bool, uv: bool) -> std::io::Result<()> {
    std::fs::create_dir_all(out)?;
    // An n x n grid of cells, two triangles each
    let n = ((tris as f64 / 2.0).sqrt().ceil() as u64).max(1);
    let verts = (n + 1) * (n + 1);
    let mut f = std::io::BufWriter::new(std::fs::File::create(out.join("grid.ply"))?);
    writeln!(
        f,
        "ply\nformat binary_little_endian 1.0\nelement vertex {verts}"
    )?;
    writeln!(f, "property float x\nproperty float y\nproperty float z")?;
    if normals {
        writeln!(f, "property float nx\nproperty float ny\nproperty float nz")?;
    }
    if uv {
        writeln!(f, "property float u\nproperty float v")?;
    }
    writeln!(f, "element face {}", 2 * n * n)?;
    writeln!(f, "property list uchar int vertex_indices\nend_header")?;
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (i as f32 / n as f32, j as f32 / n as f32);
            let (y, nrm) = surface(x, z);
            for v in [x - 0.5, y, z - 0.5] {
                f.write_all(&v.to_le_bytes())?;
            }
            if normals {
                for v in nrm {
                    f.write_all(&v.to_le_bytes())?;
                }
            }
            if uv {
                f.write_all(&x.to_le_bytes())?;
                f.write_all(&z.to_le_bytes())?;
            }
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = (j * (n + 1) + i) as i32;
            let (b, c, d) = (a + 1, a + (n + 1) as i32, a + (n + 2) as i32);
            for tri in [[a, b, d], [a, d, c]] {
                f.write_all(&[3])?;
                for v in tri {
                    f.write_all(&v.to_le_bytes())?;
                }
            }
        }
    }
    f.flush()?;
    std::fs::write(
        out.join("grid.pbrt"),
        "LookAt 0 0.9 -0.9  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" [45]\n\
         Film \"image\" \"integer xresolution\" [256] \"integer yresolution\" [256]\n\
         \"string filename\" \"grid.exr\"\n\
         Sampler \"halton\" \"integer pixelsamples\" [4]\nIntegrator \"whitted\"\n\
         WorldBegin\nLightSource \"point\" \"point from\" [0.3 1 -0.4] \"rgb I\" [2 2 2]\n\
         Material \"matte\" \"rgb Kd\" [0.6 0.6 0.6]\nShape \"plymesh\" \"string filename\" \"grid.ply\"\n\
         WorldEnd\n",
    )
}
