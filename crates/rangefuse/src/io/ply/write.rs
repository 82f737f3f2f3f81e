//! PLY writer: meshes and point clouds, ascii or binary, through [`AtomicFile`].

use std::path::Path;

use super::camera::{PlyCamera, CAMERA_PROPERTIES};
use super::header::Encoding;
use crate::io::atomic::AtomicFile;
use crate::io::error::WriteError;
use crate::scan::Grid;

/// Vertex positions to write: f32 (the usual) or f64 (georeferenced data, where f32
/// world coordinates would lose precision).
#[derive(Debug, Clone, Copy)]
pub enum Positions<'a> {
    /// `#P by 3` f32 positions, written as `float`.
    F32(&'a [[f32; 3]]),
    /// `#P by 3` f64 positions, written as `double`.
    F64(&'a [[f64; 3]]),
}

impl Positions<'_> {
    /// Number of positions.
    pub fn len(&self) -> usize {
        match self {
            Positions::F32(p) => p.len(),
            Positions::F64(p) => p.len(),
        }
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Position `i` in f64 (exact for both kinds).
    pub fn get(&self, i: usize) -> [f64; 3] {
        match self {
            Positions::F32(p) => p[i].map(f64::from),
            Positions::F64(p) => p[i],
        }
    }
}

/// Everything a PLY output can hold. Unused parts stay empty / `None`.
#[derive(Debug, Clone)]
pub struct PlyOutput<'a> {
    /// Vertex positions.
    pub positions: Positions<'a>,
    /// `#P by 3` normals (`nx ny nz`).
    pub normals: Option<&'a [[f32; 3]]>,
    /// Named per-vertex float properties (for example `quality`), each `#P` long.
    pub scalars: Vec<(&'a str, &'a [f32])>,
    /// `#P by 3` colours (`red green blue`, uchar).
    pub colors: Option<&'a [[u8; 3]]>,
    /// `#F by 3` triangles.
    pub faces: &'a [[u32; 3]],
    /// A raster written as `range_grid` with `obj_info num_cols/num_rows`.
    pub grid: Option<&'a Grid>,
    /// A VCG `camera` element (the scanner, for range maps), written before the
    /// vertices.
    pub camera: Option<PlyCamera>,
    /// Further `obj_info` lines (without the keyword).
    pub obj_info: Vec<String>,
    /// `comment` lines.
    pub comments: Vec<String>,
}

impl<'a> PlyOutput<'a> {
    /// Output of bare points.
    pub fn points(positions: Positions<'a>) -> Self {
        PlyOutput {
            positions,
            normals: None,
            scalars: Vec::new(),
            colors: None,
            faces: &[],
            grid: None,
            camera: None,
            obj_info: Vec::new(),
            comments: vec!["written by rangefuse".to_string()],
        }
    }
}

/// Writes a mesh as binary little-endian PLY: positions, optional normals, a float
/// `quality` per vertex when given, optional colours, triangles.
pub fn write_mesh(
    path: &Path,
    positions: Positions<'_>,
    normals: Option<&[[f32; 3]]>,
    quality: Option<&[f32]>,
    colors: Option<&[[u8; 3]]>,
    faces: &[[u32; 3]],
) -> Result<(), WriteError> {
    let mut out = PlyOutput::points(positions);
    out.normals = normals;
    if let Some(q) = quality {
        out.scalars.push(("quality", q));
    }
    out.colors = colors;
    out.faces = faces;
    write_ply(path, &out, Encoding::BinaryLittleEndian)
}

/// Writes a point cloud as binary little-endian PLY with any number of named float
/// attributes.
pub fn write_points(
    path: &Path,
    positions: Positions<'_>,
    normals: Option<&[[f32; 3]]>,
    attributes: &[(&str, &[f32])],
) -> Result<(), WriteError> {
    let mut out = PlyOutput::points(positions);
    out.normals = normals;
    out.scalars = attributes.to_vec();
    write_ply(path, &out, Encoding::BinaryLittleEndian)
}

/// Writes `out` in the given encoding. The file appears at `path` only when complete.
pub fn write_ply(path: &Path, out: &PlyOutput<'_>, enc: Encoding) -> Result<(), WriteError> {
    let n = out.positions.len();
    let invalid = |message: String| WriteError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    if out.normals.is_some_and(|v| v.len() != n) {
        return Err(invalid(format!(
            "{} normals for {n} vertices",
            out.normals.unwrap().len()
        )));
    }
    if out.colors.is_some_and(|v| v.len() != n) {
        return Err(invalid(format!(
            "{} colours for {n} vertices",
            out.colors.unwrap().len()
        )));
    }
    for (name, v) in &out.scalars {
        if v.len() != n {
            return Err(invalid(format!(
                "{} values of '{name}' for {n} vertices",
                v.len()
            )));
        }
        if name.is_empty() || name.contains(char::is_whitespace) {
            return Err(invalid(format!(
                "property name '{name}' is empty or has spaces"
            )));
        }
    }
    if let Some(f) = out.faces.iter().flatten().find(|&&i| i as usize >= n) {
        return Err(invalid(format!(
            "face index {f} out of range ({n} vertices)"
        )));
    }
    if let Some(g) = out.grid {
        if g.cells.len() != g.width * g.height {
            return Err(invalid("grid size does not match its cells".into()));
        }
        if let Some(c) = g
            .cells
            .iter()
            .find(|&&c| c != Grid::HOLE && c as usize >= n)
        {
            return Err(invalid(format!(
                "grid index {c} out of range ({n} vertices)"
            )));
        }
    }

    let mut h = String::new();
    h.push_str(&format!("ply\nformat {} 1.0\n", enc.keyword()));
    for c in &out.comments {
        h.push_str(&format!("comment {}\n", c.replace('\n', " ")));
    }
    for line in &out.obj_info {
        h.push_str(&format!("obj_info {}\n", line.replace('\n', " ")));
    }
    if let Some(g) = out.grid {
        h.push_str(&format!(
            "obj_info num_cols {}\nobj_info num_rows {}\n",
            g.width, g.height
        ));
    }
    if out.camera.is_some() {
        h.push_str("element camera 1\n");
        for name in CAMERA_PROPERTIES {
            h.push_str(&format!(
                "property {} {name}\n",
                PlyCamera::property_type(name)
            ));
        }
    }
    let pty = match out.positions {
        Positions::F32(_) => "float",
        Positions::F64(_) => "double",
    };
    h.push_str(&format!(
        "element vertex {n}\nproperty {pty} x\nproperty {pty} y\nproperty {pty} z\n"
    ));
    if out.normals.is_some() {
        h.push_str("property float nx\nproperty float ny\nproperty float nz\n");
    }
    for (name, _) in &out.scalars {
        h.push_str(&format!("property float {name}\n"));
    }
    if out.colors.is_some() {
        h.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    if !out.faces.is_empty() {
        h.push_str(&format!(
            "element face {}\nproperty list uchar int vertex_indices\n",
            out.faces.len()
        ));
    }
    if let Some(g) = out.grid {
        h.push_str(&format!(
            "element range_grid {}\nproperty list uchar int vertex_indices\n",
            g.cells.len()
        ));
    }
    h.push_str("end_header\n");

    let mut f = AtomicFile::create(path)?;
    f.write_all(h.as_bytes())?;
    let mut buf: Vec<u8> = Vec::with_capacity(1 << 16);
    let mut w = Writer { enc, buf: &mut buf };
    if let Some(cam) = &out.camera {
        for (name, v) in CAMERA_PROPERTIES.iter().zip(cam.values()) {
            if PlyCamera::property_type(name) == "int" {
                w.i32(v as i32);
            } else {
                w.f32(v as f32);
            }
        }
        w.end_row();
    }
    for i in 0..n {
        match out.positions {
            Positions::F32(p) => p[i].iter().for_each(|&v| w.f32(v)),
            Positions::F64(p) => p[i].iter().for_each(|&v| w.f64(v)),
        }
        if let Some(nr) = out.normals {
            nr[i].iter().for_each(|&v| w.f32(v));
        }
        for (_, v) in &out.scalars {
            w.f32(v[i]);
        }
        if let Some(c) = out.colors {
            c[i].iter().for_each(|&v| w.u8(v));
        }
        w.end_row();
        if w.buf.len() > (1 << 16) - 256 {
            f.write_all(w.buf)?;
            w.buf.clear();
        }
    }
    for tri in out.faces {
        w.u8(3);
        tri.iter().for_each(|&v| w.i32(v as i32));
        w.end_row();
        if w.buf.len() > (1 << 16) - 256 {
            f.write_all(w.buf)?;
            w.buf.clear();
        }
    }
    if let Some(g) = out.grid {
        for &c in &g.cells {
            if c == Grid::HOLE {
                w.u8(0);
            } else {
                w.u8(1);
                w.i32(c as i32);
            }
            w.end_row();
            if w.buf.len() > (1 << 16) - 256 {
                f.write_all(w.buf)?;
                w.buf.clear();
            }
        }
    }
    f.write_all(w.buf)?;
    f.commit()
}

struct Writer<'b> {
    enc: Encoding,
    buf: &'b mut Vec<u8>,
}

impl Writer<'_> {
    fn sep(&mut self) {
        if self.enc == Encoding::Ascii && !self.buf.is_empty() && *self.buf.last().unwrap() != b'\n'
        {
            self.buf.push(b' ');
        }
    }
    /// One value: its text in ascii (`{}` prints a float's shortest representation
    /// that reads back exactly), else its bytes in the encoding's order.
    fn value<const N: usize>(&mut self, text: impl std::fmt::Display, le: [u8; N], be: [u8; N]) {
        match self.enc {
            Encoding::Ascii => {
                self.sep();
                self.buf.extend_from_slice(text.to_string().as_bytes());
            }
            Encoding::BinaryLittleEndian => self.buf.extend_from_slice(&le),
            Encoding::BinaryBigEndian => self.buf.extend_from_slice(&be),
        }
    }
    fn f32(&mut self, v: f32) {
        self.value(v, v.to_le_bytes(), v.to_be_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.value(v, v.to_le_bytes(), v.to_be_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.value(v, v.to_le_bytes(), v.to_be_bytes());
    }
    fn u8(&mut self, v: u8) {
        self.value(v, [v], [v]);
    }
    fn end_row(&mut self) {
        if self.enc == Encoding::Ascii {
            self.buf.push(b'\n');
        }
    }
}
