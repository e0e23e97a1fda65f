//! Triangle-mesh file loaders: PLY as pbrt-v3's `plymesh` shape reads it, and Wavefront OBJ.
//!
//! ```text
//! Shape "plymesh" "string filename" "dragon.ply"
//! Shape "objmesh" "string filename" "teapot.obj"   # pbrt-rs extension
//! ```
//!
//! [`read_ply`] follows pbrt-v3's `src/shapes/plymesh.cpp`: positions come from the vertex
//! properties `x y z`, normals from `nx ny nz` when all three are present, and texture
//! coordinates from the first complete pair among `u v`, `s t`, `texture_u texture_v` and
//! `texture_s texture_t`. Faces come from the list property `vertex_indices` (or
//! `vertex_index`); triangles are kept, a quad `(0 1 2 3)` becomes the triangles `(0 1 2)` and
//! `(3 0 2)`, and polygons of any other size are skipped and counted in
//! [`MeshData::warnings`]. Other properties (`confidence`, `flags`, `face_indices`, ...) and
//! other elements are read past and ignored.
//!
//! Where pbrt-v3 is lax this module is strict, so a bad file fails with a message instead of
//! rendering garbage: out-of-range or negative vertex indices, negative list counts,
//! non-finite positions, normals or texture coordinates, and truncated bodies are errors. A
//! header's element counts are checked against the bytes that follow it before anything is
//! allocated, so a hostile header cannot make the loader reserve memory the file cannot fill.
//!
//! [`read_obj`] uses the `tobj` crate (triangulated, single index) and merges all models into
//! one [`MeshData`].

use std::fmt;
use std::path::{Path, PathBuf};

mod obj;
mod ply;

pub use obj::{read_obj, read_obj_bytes};
pub use ply::{read_ply, read_ply_bytes};

/// Reads a whole mesh file, refusing anything but a regular file (`/dev/zero` or a FIFO would
/// be read forever).
fn read_regular_file(path: &Path) -> std::io::Result<Vec<u8>> {
    if !std::fs::metadata(path)?.is_file() {
        return Err(std::io::Error::other("not a regular file"));
    }
    std::fs::read(path)
}

/// An indexed triangle mesh as read from a file, in the file's own coordinate system.
///
/// Invariants upheld by every loader here: `indices.len()` is a multiple of 3, every index is
/// `< positions.len()`, `normals` and `uvs` (when present) have one entry per position, and all
/// coordinates are finite.
#[derive(Clone, Debug, Default)]
pub struct MeshData {
    /// Vertex positions.
    pub positions: Vec<glam::Vec3>,
    /// Per-vertex shading normals, when the file has them (not normalized here).
    pub normals: Option<Vec<glam::Vec3>>,
    /// Per-vertex texture coordinates, when the file has them.
    pub uvs: Option<Vec<glam::Vec2>>,
    /// Triangle vertex indices, three per triangle.
    pub indices: Vec<u32>,
    /// Problems that did not stop loading, in the words pbrt-v3 would print as warnings
    /// (e.g. faces with other than 3 or 4 vertices that were skipped). Empty for a clean file.
    pub warnings: Vec<String>,
}

impl MeshData {
    /// The number of triangles, `indices.len() / 3`.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
}

/// A mesh file that could not be read, with the file it came from.
///
/// Displays as `path: message`. For text files the message starts with `line N:` and for
/// binary PLY bodies with `byte offset N:` when the place is known.
#[derive(Debug)]
pub struct MeshError {
    /// The file being read (or the name given to [`read_ply_bytes`]).
    pub path: PathBuf,
    /// What went wrong, and where in the file when known.
    pub message: String,
}

impl MeshError {
    fn new(path: &Path, message: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for MeshError {}
