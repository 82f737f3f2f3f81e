//! glTF 2.0 binary (`.glb`) writer: one mesh of one triangle primitive with `POSITION`
//! (f32 VEC3, with the min/max the specification requires), `NORMAL` (f32 VEC3) when
//! the mesh has normals, `COLOR_0` (normalised u8 VEC4, alpha 255) when it has colours,
//! and u32 indices; one node, one scene. Scalars are not kept.
//!
//! The JSON chunk is built and serialised by the `gltf-json` crate (the data model of
//! the `gltf` crate, gltf-rs), which this file alone uses; the container is written
//! here: the 12-byte header (`glTF`, version 2, total length), the JSON chunk padded
//! with spaces and the binary chunk padded with zeros to 4 bytes, as the specification
//! (section 4.4) asks. The binary chunk holds positions, normals, colours and indices
//! one after the other, each a multiple of 4 bytes long, so every accessor is aligned.
//!
//! glTF stores f32 positions only. For f64 positions (georeferenced data) the node is
//! translated by the centre of their bounds rounded to whole units (exact in f32 and in
//! its JSON text up to 2^24 units; beyond, no translation) and the positions are stored
//! relative to it, so that a reader applying the node's translation in f64 (trimesh
//! does) gets them back to about 1e-7 of the mesh's size rather than of its distance
//! from the origin. No axis is changed: coordinates stay in the input's frame and
//! units (glTF's convention is Y up, metres).

use std::path::Path;

use gltf_json as json;
use json::validation::{Checked::Valid, USize64};

use super::atomic::AtomicFile;
use super::error::WriteError;
use super::mesh_output::MeshOutput;
use super::ply::Positions;

/// `glTF` in little-endian.
const MAGIC: u32 = 0x4654_6C67;
/// `JSON`, the type of the first chunk.
const CHUNK_JSON: u32 = 0x4E4F_534A;
/// `BIN\0`, the type of the binary chunk.
const CHUNK_BIN: u32 = 0x004E_4942;

/// Writes `mesh` as glTF binary at `path` (complete or not at all).
///
/// # Errors
/// [`WriteError::Invalid`] when the arrays disagree or exceed the container's 4 GiB,
/// [`WriteError::Io`] when the file cannot be written.
pub fn write_glb(path: &Path, mesh: &MeshOutput<'_>) -> Result<(), WriteError> {
    mesh.validate(path)?;
    let invalid = |message: String| WriteError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    let (translation, positions) = relative_positions(&mesh.positions);
    let mut bin: Vec<u8> = Vec::new();
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(format!("rangefuse {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut nodes = Vec::new();
    if !positions.is_empty() {
        let buffer = root.push(json::Buffer {
            byte_length: USize64(0),
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
        let (min, max) = bounds(&positions);
        let mut attributes = std::collections::BTreeMap::new();
        let pos = push_accessor(
            &mut root,
            &mut bin,
            buffer,
            bytes_of(positions.iter().flatten().map(|v| v.to_le_bytes())),
            positions.len(),
            Attribute::Vec3F32 { min, max },
        );
        attributes.insert(Valid(json::mesh::Semantic::Positions), pos);
        if let Some(n) = mesh.normals {
            let a = push_accessor(
                &mut root,
                &mut bin,
                buffer,
                bytes_of(n.iter().flatten().map(|v| v.to_le_bytes())),
                n.len(),
                Attribute::Vec3F32 {
                    min: None,
                    max: None,
                },
            );
            attributes.insert(Valid(json::mesh::Semantic::Normals), a);
        }
        if let Some(c) = mesh.colors {
            let a = push_accessor(
                &mut root,
                &mut bin,
                buffer,
                bytes_of(c.iter().map(|&[r, g, b]| [r, g, b, 255])),
                c.len(),
                Attribute::Rgba8,
            );
            attributes.insert(Valid(json::mesh::Semantic::Colors(0)), a);
        }
        let (indices, mode) = if mesh.faces.is_empty() {
            (None, json::mesh::Mode::Points)
        } else {
            let a = push_accessor(
                &mut root,
                &mut bin,
                buffer,
                bytes_of(mesh.faces.iter().flatten().map(|v| v.to_le_bytes())),
                mesh.faces.len() * 3,
                Attribute::IndicesU32,
            );
            (Some(a), json::mesh::Mode::Triangles)
        };
        root.buffers[0].byte_length = USize64(bin.len() as u64);
        let m = root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices,
                material: None,
                mode: Valid(mode),
                targets: None,
            }],
            weights: None,
        });
        nodes.push(root.push(json::Node {
            mesh: Some(m),
            translation,
            ..Default::default()
        }));
    }
    // An empty mesh has no node, and then no scene (a scene's node list may not be
    // empty).
    if !nodes.is_empty() {
        let scene = root.push(json::Scene {
            extensions: None,
            extras: Default::default(),
            nodes,
        });
        root.scene = Some(scene);
    }

    let mut text = root
        .to_vec()
        .map_err(|e| invalid(format!("glTF JSON: {e}")))?;
    pad(&mut text, b' ');
    pad(&mut bin, 0);
    let total = 12 + 8 + text.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total = u32::try_from(total)
        .map_err(|_| invalid(format!("{total} bytes: a .glb holds at most 4 GiB")))?;
    let mut f = AtomicFile::create(path)?;
    for word in [MAGIC, 2, total, text.len() as u32, CHUNK_JSON] {
        f.write_all(&word.to_le_bytes())?;
    }
    f.write_all(&text)?;
    if !bin.is_empty() {
        f.write_all(&(bin.len() as u32).to_le_bytes())?;
        f.write_all(&CHUNK_BIN.to_le_bytes())?;
        f.write_all(&bin)?;
    }
    f.commit()
}

/// The node translation and the f32 positions stored: none and the positions
/// themselves for f32 input; for f64 input the f32-rounded centre of the bounds and
/// the positions relative to it.
fn relative_positions(p: &Positions<'_>) -> (Option<[f32; 3]>, Vec<[f32; 3]>) {
    match p {
        Positions::F32(v) => (None, v.to_vec()),
        Positions::F64([]) => (None, Vec::new()),
        Positions::F64(v) => {
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for q in v.iter() {
                for a in 0..3 {
                    lo[a] = lo[a].min(q[a]);
                    hi[a] = hi[a].max(q[a]);
                }
            }
            // The centre rounded to whole units, an f32 whose JSON text (the shortest
            // that reads back to the same f32) is its exact value, so that a reader
            // parsing the translation in f64 adds back exactly what was subtracted.
            let c = [0, 1, 2].map(|a| (0.5 * (lo[a] + hi[a])).round() as f32);
            let exact = |x: f32| format!("{x}").parse::<f64>().ok() == Some(f64::from(x));
            if c == [0.0; 3] || !c.iter().all(|&x| exact(x)) {
                return (None, v.iter().map(|q| q.map(|x| x as f32)).collect());
            }
            let rel = v
                .iter()
                .map(|q| [0, 1, 2].map(|a| (q[a] - f64::from(c[a])) as f32))
                .collect();
            (Some(c), rel)
        }
    }
}

/// The per-axis minimum and maximum of `p` as JSON arrays (POSITION's `min`, `max`).
fn bounds(p: &[[f32; 3]]) -> (Option<json::Value>, Option<json::Value>) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for q in p {
        for a in 0..3 {
            lo[a] = lo[a].min(q[a]);
            hi[a] = hi[a].max(q[a]);
        }
    }
    let value = |v: [f32; 3]| Some(json::Value::from(v.to_vec()));
    (value(lo), value(hi))
}

/// The kinds of accessor written.
enum Attribute {
    /// f32 VEC3 vertex attribute, with optional min/max.
    Vec3F32 {
        min: Option<json::Value>,
        max: Option<json::Value>,
    },
    /// Normalised u8 VEC4 vertex attribute (colours).
    Rgba8,
    /// u32 SCALAR triangle indices.
    IndicesU32,
}

/// Appends `data` (a multiple of 4 bytes long) to the binary chunk with a buffer view
/// and an accessor of `count` elements over it; returns the accessor.
fn push_accessor(
    root: &mut json::Root,
    bin: &mut Vec<u8>,
    buffer: json::Index<json::Buffer>,
    data: Vec<u8>,
    count: usize,
    kind: Attribute,
) -> json::Index<json::Accessor> {
    debug_assert_eq!(data.len() % 4, 0);
    let offset = bin.len();
    bin.extend_from_slice(&data);
    let target = match kind {
        Attribute::IndicesU32 => json::buffer::Target::ElementArrayBuffer,
        _ => json::buffer::Target::ArrayBuffer,
    };
    let view = root.push(json::buffer::View {
        buffer,
        byte_length: USize64(data.len() as u64),
        byte_offset: Some(USize64(offset as u64)),
        byte_stride: None,
        target: Some(Valid(target)),
        extensions: None,
        extras: Default::default(),
    });
    use json::accessor::{ComponentType, GenericComponentType, Type};
    let (component, type_, normalized, min, max) = match kind {
        Attribute::Vec3F32 { min, max } => (ComponentType::F32, Type::Vec3, false, min, max),
        Attribute::Rgba8 => (ComponentType::U8, Type::Vec4, true, None, None),
        Attribute::IndicesU32 => (ComponentType::U32, Type::Scalar, false, None, None),
    };
    root.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64(count as u64),
        component_type: Valid(GenericComponentType(component)),
        extensions: None,
        extras: Default::default(),
        type_: Valid(type_),
        min,
        max,
        normalized,
        sparse: None,
    })
}

/// The bytes of a sequence of fixed-size records.
fn bytes_of<const N: usize>(records: impl Iterator<Item = [u8; N]>) -> Vec<u8> {
    records.flatten().collect()
}

/// Pads `v` with `byte` to a multiple of 4 bytes.
fn pad(v: &mut Vec<u8>, byte: u8) {
    while !v.len().is_multiple_of(4) {
        v.push(byte);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use json::validation::Validate;

    /// The JSON and binary chunks of a .glb, checking the container's layout.
    fn chunks(bytes: &[u8]) -> (json::Root, Vec<u8>) {
        let word = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        assert_eq!(
            (word(0), word(4), word(8) as usize),
            (MAGIC, 2, bytes.len())
        );
        let n = word(12) as usize;
        assert_eq!((n % 4, word(16)), (0, CHUNK_JSON));
        let root = json::Root::from_slice(&bytes[20..20 + n]).unwrap();
        let mut errors = Vec::new();
        root.validate(
            &root,
            json::Path::new,
            &mut |p: &dyn Fn() -> json::Path, e| errors.push(format!("{}: {e}", p())),
        );
        assert!(errors.is_empty(), "{errors:?}");
        let rest = &bytes[20 + n..];
        if rest.is_empty() {
            return (root, Vec::new());
        }
        let m = word(20 + n) as usize;
        assert_eq!((m % 4, word(24 + n), rest.len()), (0, CHUNK_BIN, 8 + m));
        (root, rest[8..].to_vec())
    }

    /// The f32 (or u32, u8) contents of accessor `i`.
    fn accessor(root: &json::Root, bin: &[u8], i: usize) -> Vec<u8> {
        let a = &root.accessors[i];
        let v = &root.buffer_views[a.buffer_view.unwrap().value()];
        let o = v.byte_offset.unwrap().0 as usize;
        assert_eq!(o % 4, 0);
        bin[o..o + v.byte_length.0 as usize].to_vec()
    }

    fn f32s(b: &[u8]) -> Vec<f32> {
        b.chunks(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    #[test]
    fn a_valid_container_with_every_attribute() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("m.GLB");
        let p = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, -2.0]];
        let normals = [[0.0f32, 0.0, 1.0]; 3];
        let colors = [[255u8, 0, 0], [0, 255, 0], [0, 0, 255]];
        let faces = [[0, 1, 2]];
        let mut m = MeshOutput::new(Positions::F32(&p), &faces);
        m.normals = Some(&normals);
        m.colors = Some(&colors);
        write_glb(&path, &m).unwrap();
        let (root, bin) = chunks(&std::fs::read(&path).unwrap());
        let prim = &root.meshes[0].primitives[0];
        let pos = prim.attributes[&Valid(json::mesh::Semantic::Positions)].value();
        assert_eq!(
            root.accessors[pos].min,
            Some(json::Value::from(vec![0.0f32, 0.0, -2.0]))
        );
        assert_eq!(
            root.accessors[pos].max,
            Some(json::Value::from(vec![1.0f32, 1.0, 0.0]))
        );
        assert_eq!(f32s(&accessor(&root, &bin, pos)), p.concat());
        let nor = prim.attributes[&Valid(json::mesh::Semantic::Normals)].value();
        assert_eq!(f32s(&accessor(&root, &bin, nor)), normals.concat());
        let col = prim.attributes[&Valid(json::mesh::Semantic::Colors(0))].value();
        assert!(root.accessors[col].normalized);
        assert_eq!(
            accessor(&root, &bin, col),
            [255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255]
        );
        let idx = accessor(&root, &bin, prim.indices.unwrap().value());
        assert_eq!(idx, [0u32, 1, 2].map(u32::to_le_bytes).concat());
        assert_eq!(root.nodes[0].translation, None);
    }

    #[test]
    fn georeferenced_positions_are_stored_relative_to_a_translation() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("geo.glb");
        let w = [
            [6.0e5 + 0.125, 5.1e6, 300.0],
            [6.0e5 + 1.0, 5.1e6 + 2.0, 301.0],
            [6.0e5, 5.1e6 + 1.0, 302.5],
        ];
        write_glb(&path, &MeshOutput::new(Positions::F64(&w), &[[0, 1, 2]])).unwrap();
        let (root, bin) = chunks(&std::fs::read(&path).unwrap());
        let t = root.nodes[0].translation.unwrap();
        assert_eq!(t, [600_001.0, 5_100_001.0, 301.0]);
        // Its JSON text is exact, for readers that parse it in f64.
        let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned();
        assert!(
            text.contains(r#""translation":[600001.0,5100001.0,301.0]"#),
            "{text}"
        );
        let stored = f32s(&accessor(&root, &bin, 0));
        for (k, q) in w.iter().enumerate() {
            for a in 0..3 {
                let back = f64::from(t[a]) + f64::from(stored[3 * k + a]);
                assert!((back - q[a]).abs() < 1e-6, "{back} {}", q[a]);
            }
        }
        // No normals or colours given: only POSITION.
        assert_eq!(root.meshes[0].primitives[0].attributes.len(), 1);
    }

    #[test]
    fn empty_mesh_and_point_cloud() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("e.glb");
        write_glb(&path, &MeshOutput::new(Positions::F32(&[]), &[])).unwrap();
        let (root, bin) = chunks(&std::fs::read(&path).unwrap());
        assert!(root.meshes.is_empty() && root.scenes.is_empty() && bin.is_empty());
        write_glb(
            &path,
            &MeshOutput::new(Positions::F32(&[[1.0, 2.0, 3.0]]), &[]),
        )
        .unwrap();
        let (root, _) = chunks(&std::fs::read(&path).unwrap());
        let prim = &root.meshes[0].primitives[0];
        assert!(prim.indices.is_none() && prim.mode == Valid(json::mesh::Mode::Points));
    }
}
