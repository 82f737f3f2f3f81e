//! The format of a mesh output, decided from the output path's extension before any
//! work is done: `.ply` (binary, or ASCII on request), `.obj`, `.stl` (binary), `.off`,
//! `.glb` (glTF binary).

use std::path::Path;

use super::error::WriteError;

/// The mesh output formats, by lowercase extension, in the order error messages list
/// them.
pub const MESH_OUTPUT_EXTENSIONS: [&str; 5] = ["ply", "obj", "stl", "off", "glb"];

/// A mesh output format and, for PLY, its encoding.
///
/// What each keeps of a [`super::mesh_output::MeshOutput`]:
/// - PLY: everything (positions f32 or f64, normals, named float scalars such as
///   `quality` or `distance`, colours, triangles);
/// - OBJ: `v` (with the widespread `v x y z r g b` colour extension when the mesh has
///   colours), `vn`, `f v//vn` (text, positions at full precision);
/// - OFF: positions and triangles, `COFF` with per-vertex RGBA colours when the mesh
///   has colours (text, positions at full precision);
/// - STL: binary facets with their normals computed from the triangles (no shared
///   vertices, no per-vertex attribute; positions are f32 by the format);
/// - GLB: one triangle primitive with `POSITION` (f32, with min/max), `NORMAL`,
///   `COLOR_0` (normalised u8 RGBA) and u32 indices.
///
/// Scalars (quality, distance) are kept by PLY only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// Stanford PLY, binary little-endian or ASCII.
    Ply {
        /// ASCII instead of binary.
        ascii: bool,
    },
    /// Wavefront OBJ (text).
    Obj,
    /// Binary STL.
    Stl,
    /// Geomview OFF (text).
    Off,
    /// glTF 2.0 binary container.
    Glb,
}

impl MeshFormat {
    /// The format of `path` from its extension (any case). `ascii` asks for ASCII PLY
    /// and is only accepted with `.ply`: OBJ and OFF are always text, STL and GLB are
    /// written binary, and an option that changes nothing is refused rather than
    /// ignored.
    ///
    /// # Errors
    /// [`WriteError::UnsupportedMesh`] for another extension (or none),
    /// [`WriteError::AsciiNotPly`] for `ascii` with another format.
    pub fn from_path(path: &Path, ascii: bool) -> Result<MeshFormat, WriteError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let format = match ext.as_str() {
            "ply" => return Ok(MeshFormat::Ply { ascii }),
            "obj" => MeshFormat::Obj,
            "stl" => MeshFormat::Stl,
            "off" => MeshFormat::Off,
            "glb" => MeshFormat::Glb,
            _ => {
                return Err(WriteError::UnsupportedMesh {
                    path: path.to_path_buf(),
                })
            }
        };
        if ascii {
            return Err(WriteError::AsciiNotPly {
                path: path.to_path_buf(),
                format: format.name(),
            });
        }
        Ok(format)
    }

    /// The format's short name (`"PLY"`, `"OBJ"`, ...).
    pub fn name(&self) -> &'static str {
        match self {
            MeshFormat::Ply { .. } => "PLY",
            MeshFormat::Obj => "OBJ",
            MeshFormat::Stl => "STL",
            MeshFormat::Off => "OFF",
            MeshFormat::Glb => "GLB",
        }
    }
}

impl Default for MeshFormat {
    /// Binary PLY.
    fn default() -> Self {
        MeshFormat::Ply { ascii: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn by_extension_any_case() {
        let f = |p: &str, ascii| MeshFormat::from_path(Path::new(p), ascii);
        assert_eq!(
            f("a/m.ply", false).unwrap(),
            MeshFormat::Ply { ascii: false }
        );
        assert_eq!(f("m.PLY", true).unwrap(), MeshFormat::Ply { ascii: true });
        assert_eq!(f("m.Obj", false).unwrap(), MeshFormat::Obj);
        assert_eq!(f("m.stl", false).unwrap(), MeshFormat::Stl);
        assert_eq!(f("m.OFF", false).unwrap(), MeshFormat::Off);
        assert_eq!(f("m.glb", false).unwrap(), MeshFormat::Glb);
    }

    #[test]
    fn unknown_extension_and_ascii_elsewhere_are_refused() {
        for p in ["m.gltf", "m", "m.ply.gz", "dir.ply/m.vrml"] {
            let e = MeshFormat::from_path(Path::new(p), false)
                .unwrap_err()
                .to_string();
            assert_eq!(
                e,
                format!("{p}: unsupported mesh output (expected .ply, .obj, .stl, .off or .glb)")
            );
        }
        let e = MeshFormat::from_path(Path::new("m.stl"), true)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "m.stl: ascii applies to .ply outputs only (this one is STL)"
        );
    }
}
