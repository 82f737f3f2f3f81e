//! A triangle mesh to write, as borrowed arrays: what every mesh writer (PLY, OBJ,
//! OFF, STL, GLB) takes, each keeping what its format can hold
//! ([`super::mesh_format::MeshFormat`] lists it).

use std::path::Path;

use super::atomic::AtomicFile;
use super::error::WriteError;
use super::ply::Positions;

/// A mesh to write. Optional parts are `None` / empty.
#[derive(Debug, Clone)]
pub struct MeshOutput<'a> {
    /// `#V by 3` vertex positions, world units (f64 for georeferenced data).
    pub positions: Positions<'a>,
    /// `#V by 3` unit vertex normals.
    pub normals: Option<&'a [[f32; 3]]>,
    /// Named per-vertex float values (`quality`, `distance`), each `#V` long; only PLY
    /// keeps them.
    pub scalars: Vec<(&'a str, &'a [f32])>,
    /// `#V by 3` vertex colours, RGB.
    pub colors: Option<&'a [[u8; 3]]>,
    /// `#F by 3` triangles, 0-based, counter-clockwise seen from outside.
    pub faces: &'a [[u32; 3]],
}

impl<'a> MeshOutput<'a> {
    /// A mesh of positions and triangles only.
    pub fn new(positions: Positions<'a>, faces: &'a [[u32; 3]]) -> Self {
        MeshOutput {
            positions,
            normals: None,
            scalars: Vec::new(),
            colors: None,
            faces,
        }
    }

    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Checks that the arrays agree (lengths, face indices, finite positions), so that
    /// a writer never indexes past them.
    ///
    /// # Errors
    /// [`WriteError::Invalid`] naming `path` and what disagrees (a bug of the caller).
    pub fn validate(&self, path: &Path) -> Result<(), WriteError> {
        let n = self.num_vertices();
        let invalid = |message: String| {
            Err(WriteError::Invalid {
                path: path.to_path_buf(),
                message,
            })
        };
        if let Some(v) = self.normals.filter(|v| v.len() != n) {
            return invalid(format!("{} normals for {n} vertices", v.len()));
        }
        if let Some(v) = self.colors.filter(|v| v.len() != n) {
            return invalid(format!("{} colours for {n} vertices", v.len()));
        }
        for (name, v) in &self.scalars {
            if v.len() != n {
                return invalid(format!("{} values of '{name}' for {n} vertices", v.len()));
            }
        }
        if let Some(f) = self.faces.iter().flatten().find(|&&i| i as usize >= n) {
            return invalid(format!("face index {f} out of range ({n} vertices)"));
        }
        if let Some(i) = (0..n).find(|&i| self.positions.get(i).iter().any(|c| !c.is_finite())) {
            return invalid(format!("vertex {i} is not finite"));
        }
        Ok(())
    }
}

/// Text output in chunks of about 64 KiB through an [`AtomicFile`], for the text mesh
/// writers (OBJ, OFF).
pub(crate) struct TextOut {
    file: AtomicFile,
    buf: String,
}

impl TextOut {
    /// Starts writing `path`.
    pub(crate) fn create(path: &Path) -> Result<Self, WriteError> {
        Ok(TextOut {
            file: AtomicFile::create(path)?,
            buf: String::with_capacity(1 << 16),
        })
    }

    /// The text being built; call [`TextOut::spill`] after each line.
    pub(crate) fn text(&mut self) -> &mut String {
        &mut self.buf
    }

    /// Hands the text to the file once it has grown past 64 KiB.
    pub(crate) fn spill(&mut self) -> Result<(), WriteError> {
        if self.buf.len() >= 1 << 16 {
            self.file.write_all(self.buf.as_bytes())?;
            self.buf.clear();
        }
        Ok(())
    }

    /// Writes what is left and renames the file into place.
    pub(crate) fn commit(mut self) -> Result<(), WriteError> {
        self.file.write_all(self.buf.as_bytes())?;
        self.file.commit()
    }
}

/// Appends position `i` of `p` as three space-separated numbers, each the shortest
/// text that reads back to the same f32 (or f64).
pub(crate) fn push_position(out: &mut String, p: &Positions<'_>, i: usize) {
    use std::fmt::Write;
    // Writing to a String cannot fail.
    let _ = match p {
        Positions::F32(v) => write!(out, "{} {} {}", v[i][0], v[i][1], v[i][2]),
        Positions::F64(v) => write!(out, "{} {} {}", v[i][0], v[i][1], v[i][2]),
    };
}
