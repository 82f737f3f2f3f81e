//! The binary files of a tile, the one format module that the plan (which writes the
//! samples), the tile runner (which reads the samples and writes the mesh) and the
//! streamed merge (which reads the meshes a part at a time) share, so that the layout
//! is written down once.
//!
//! - Sample file `samples/NNNNNN.bin` (also the plan's `maps/NNNNNN.kept` spool): one
//!   record per sample, position, normal, weight, radius as 8 little-endian f32 and
//!   the sample's colour field (4 bytes, [`ColorField`]), in global sample order. A tile's sample file ends with the plan's fingerprint (u64)
//!   and the CRC-32C of every byte before it (u32), checked when the tile reads it
//!   ([`read_tile_samples`]); the spool, which the plan writes and reads itself, has
//!   no trailer.
//! - Tile mesh file `meshes/NNNNNN.mesh`: magic, counts (vertices, faces, corners,
//!   undefined corners, cells; u64), flags (u64: bit 0 when the vertices are
//!   coloured), the fingerprint of the plan that made it (u64), vertex ids (u128,
//!   sorted), positions, normals (3 f32), quality (f32), colours (4 bytes, a
//!   [`ColorField`]), feature marks (1 byte: 1 where the feature marking marks the
//!   vertex's nearest lattice point, 0 otherwise or without the marking), faces (3 u32), the cell of each face (3 i32, ascending: the
//!   streamed merge interleaves the tiles' faces by cell into the in-core order), and
//!   last the CRC-32C of every byte before it (u32), all little endian. A file of
//!   another version (another magic `RFTILEn`) is refused with one line naming both
//!   versions.
//!   A restart reuses a tile only when its file [`verify_tile`]s: the size its counts
//!   give, the plan's fingerprint (not a tile of another plan left in the folder), the
//!   checksum (not cut short or damaged by a crash or a full disk); the merge verifies
//!   every tile the same way before it reads any.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::error::{bad_tile, io_err};
use super::le_bytes::{f32_at, f32s, push_f32s, u128_at, u32_at, u64_at};
use super::OutOfCoreError;
use crate::extract::VertexKey;
use crate::io::atomic::Registered;
use crate::io::checksum::{crc32c, crc32c_append};
#[cfg(test)]
use crate::mesh::TriMesh;
use crate::pipeline::tiles::TileMesh;

/// Bytes of one sample record.
pub(super) const SAMPLE_RECORD: usize = 36;

/// The version of the work folder's binary formats (sample records, tile mesh files),
/// part of every plan's fingerprint ([`super::fingerprint`]): a work folder written
/// by another version is planned again, not misread. 3: the colour field; 4: the plan
/// records the registration (the sample records and tile meshes are those of 3); 5:
/// the tile meshes carry each face's cell and each vertex's feature mark.
pub const FORMAT_VERSION: u32 = 5;

/// First bytes of a tile mesh file: `RFTILE`, the version, a newline.
pub(super) const MESH_MAGIC: &[u8; 8] = b"RFTILE5\n";
/// Bytes of a tile mesh file's header: magic, five counts, the flags and the plan's
/// fingerprint.
const HEADER: u64 = 64;
/// Bytes after the data: the checksum.
const TRAILER: u64 = 4;
/// Bytes of one vertex of a tile mesh file: key, position, normal, quality, colour,
/// feature mark.
pub(super) const TILE_VERTEX: u64 = 16 + 12 + 12 + 4 + 4 + 1;
/// Bytes of one face of a tile mesh file: three vertex indices and its cell.
const FACE: u64 = 12 + 12;
/// The header flag of a tile whose vertices are coloured.
const COLORED: u64 = 1;
/// The header flag of a tile whose reconstruction marked features (its vertices have
/// feature marks).
const MARKED: u64 = 2;

/// A sample's or a vertex's colour in 4 bytes: `[r, g, b, 1]`, or `[0, 0, 0, 0]` for
/// none. In the plan's spools of a `color intensity` run it holds the raw intensity
/// instead (an f32, NaN for none) until the plan knows the stretch
/// ([`Self::intensity`]); sample files and tile meshes hold colours only.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ColorField(pub [u8; 4]);

impl ColorField {
    /// The field of colour `c`.
    pub fn color(c: Option<[u8; 3]>) -> Self {
        ColorField(c.map_or([0; 4], |[r, g, b]| [r, g, b, 1]))
    }
    /// The colour of the field, `None` without one.
    pub fn get(self) -> Option<[u8; 3]> {
        let [r, g, b, f] = self.0;
        (f != 0).then_some([r, g, b])
    }
    /// The field of intensity `v` (`None`: NaN).
    pub fn of_intensity(v: Option<f32>) -> Self {
        ColorField(v.unwrap_or(f32::NAN).to_le_bytes())
    }
    /// The intensity of a field made by [`Self::of_intensity`] (`None` for NaN).
    pub fn intensity(self) -> Option<f32> {
        Some(f32::from_le_bytes(self.0)).filter(|v| !v.is_nan())
    }
}

/// The whole file `path`.
pub(super) fn read_all(path: &Path) -> Result<Vec<u8>, OutOfCoreError> {
    let mut b = Vec::new();
    File::open(path)
        .and_then(|f| BufReader::new(f).read_to_end(&mut b))
        .map_err(io_err(path))?;
    Ok(b)
}

/// `buf.len()` bytes of the open file `f` (`path`) from byte `at`.
fn read_at(path: &Path, f: &mut File, at: u64, buf: &mut [u8]) -> Result<(), OutOfCoreError> {
    f.seek(SeekFrom::Start(at))
        .and_then(|_| f.read_exact(buf))
        .map_err(io_err(path))
}

/// Appends one sample record.
pub(super) fn push_sample(
    buf: &mut Vec<u8>,
    p: &[f32; 3],
    n: &[f32; 3],
    w: f32,
    r: f32,
    c: ColorField,
) {
    push_f32s(buf, p);
    push_f32s(buf, n);
    push_f32s(buf, &[w, r]);
    buf.extend_from_slice(&c.0);
}

/// The colour field of a sample record.
pub(super) fn sample_color(record: &[u8]) -> ColorField {
    ColorField(record[32..36].try_into().expect("a whole record"))
}

/// Sets the colour field of a sample record.
pub(super) fn set_sample_color(record: &mut [u8], c: ColorField) {
    record[32..36].copy_from_slice(&c.0);
}

/// The position of a sample record.
pub(super) fn sample_point(record: &[u8]) -> [f32; 3] {
    f32s(record)
}

/// Bytes after a tile's sample records: the plan's fingerprint and the checksum.
const SAMPLE_TRAILER: usize = 12;

/// The samples of the tile sample file `path`, written by the plan of fingerprint
/// `fingerprint`: its size, fingerprint and checksum checked.
///
/// # Errors
/// [`OutOfCoreError::BadSamples`] saying which check failed.
pub(super) fn read_tile_samples(
    path: &Path,
    fingerprint: u64,
) -> Result<SampleArrays, OutOfCoreError> {
    let b = read_all(path)?;
    let bad = |message: &str| OutOfCoreError::BadSamples {
        path: path.to_path_buf(),
        message: message.to_string(),
    };
    if b.len() < SAMPLE_TRAILER || !(b.len() - SAMPLE_TRAILER).is_multiple_of(SAMPLE_RECORD) {
        return Err(bad("truncated"));
    }
    let end = b.len() - SAMPLE_TRAILER;
    if u64_at(&b[end..], 0) != fingerprint {
        return Err(bad("made by another plan"));
    }
    if crc32c(&b[..end + 8]) != u32_at(&b[end + 8..], 0) {
        return Err(bad("checksum mismatch (the file is damaged)"));
    }
    Ok(sample_arrays(&b[..end]))
}

/// Samples as arrays, `#S` each.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct SampleArrays {
    /// Positions.
    pub(super) points: Vec<[f32; 3]>,
    /// Unit normals.
    pub(super) normals: Vec<[f32; 3]>,
    /// Weights.
    pub(super) weights: Vec<f32>,
    /// Radii.
    pub(super) radii: Vec<f32>,
    /// Colour fields.
    pub(super) colors: Vec<ColorField>,
}

/// The samples of the sample file `path`.
pub(super) fn read_samples(path: &Path) -> Result<SampleArrays, OutOfCoreError> {
    let b = read_all(path)?;
    if b.len() % SAMPLE_RECORD != 0 {
        return Err(bad_tile(path, "truncated sample file"));
    }
    Ok(sample_arrays(&b))
}

/// The sample records `b` as arrays.
fn sample_arrays(b: &[u8]) -> SampleArrays {
    let n = b.len() / SAMPLE_RECORD;
    let mut s = SampleArrays {
        points: Vec::with_capacity(n),
        normals: Vec::with_capacity(n),
        weights: Vec::with_capacity(n),
        radii: Vec::with_capacity(n),
        colors: Vec::with_capacity(n),
    };
    for rec in b.chunks_exact(SAMPLE_RECORD) {
        s.points.push(f32s(rec));
        s.normals.push(f32s(&rec[12..]));
        s.weights.push(f32_at(rec, 6));
        s.radii.push(f32_at(rec, 7));
        s.colors.push(sample_color(rec));
    }
    s
}

/// The sample files of a plan being written, one per tile, each created at its first
/// sample (as `NNNNNN.bin.partial`, registered for the signal handler) and renamed into
/// place by [`Self::finish`], so that a sample file is there only when complete.
pub(super) struct SampleWriters {
    paths: Vec<PathBuf>,
    writers: Vec<Option<(BufWriter<File>, Registered)>>,
    /// The CRC-32C of each file's bytes so far.
    crcs: Vec<u32>,
    /// The plan's fingerprint, written in each file's trailer.
    fingerprint: u64,
}

impl SampleWriters {
    /// Writers for the sample files `paths` of the plan of fingerprint `fingerprint`,
    /// none opened yet.
    pub(super) fn new(paths: Vec<PathBuf>, fingerprint: u64) -> Self {
        let writers = paths.iter().map(|_| None).collect();
        let crcs = vec![0; paths.len()];
        SampleWriters {
            paths,
            writers,
            crcs,
            fingerprint,
        }
    }

    fn partial(&self, i: usize) -> PathBuf {
        self.paths[i].with_extension("bin.partial")
    }

    /// Appends the sample record `record` to file `i`.
    pub(super) fn write(&mut self, i: usize, record: &[u8]) -> Result<(), OutOfCoreError> {
        let path = self.partial(i);
        let (w, _) = match &mut self.writers[i] {
            Some(w) => w,
            slot => {
                let live = Registered::new(&path);
                let f = File::create(&path).map_err(io_err(&path))?;
                slot.insert((BufWriter::with_capacity(1 << 16, f), live))
            }
        };
        self.crcs[i] = crc32c_append(self.crcs[i], record);
        w.write_all(record).map_err(io_err(&path))
    }

    /// Ends every file with its trailer, flushes it to disk and moves it into place
    /// (a file of the trailer alone for a tile without samples).
    pub(super) fn finish(self) -> Result<(), OutOfCoreError> {
        let fp = self.fingerprint.to_le_bytes();
        for (i, w) in self.writers.into_iter().enumerate() {
            let path = self.paths[i].with_extension("bin.partial");
            let crc = crc32c_append(self.crcs[i], &fp);
            let mut trailer = fp.to_vec();
            trailer.extend_from_slice(&crc.to_le_bytes());
            let live = match w {
                Some((mut w, live)) => {
                    w.write_all(&trailer).map_err(io_err(&path))?;
                    w.into_inner()
                        .map_err(|e| e.into_error())
                        .and_then(|f| f.sync_all())
                        .map_err(io_err(&path))?;
                    live
                }
                None => {
                    let live = Registered::new(&path);
                    std::fs::write(&path, &trailer).map_err(io_err(&path))?;
                    live
                }
            };
            std::fs::rename(&path, &self.paths[i]).map_err(io_err(&path))?;
            drop(live);
        }
        Ok(())
    }
}

/// The tile mesh file of `m`, made by the plan of fingerprint `fingerprint`.
pub(super) fn encode_tile(m: &TileMesh, fingerprint: u64) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(MESH_MAGIC);
    let colored = !m.colors.is_empty();
    assert!(
        !colored || m.colors.len() == m.keys.len(),
        "one colour per vertex"
    );
    for n in [
        m.keys.len(),
        m.mesh.faces.len(),
        m.corners,
        m.undefined_corners,
        m.cells,
    ] {
        b.extend_from_slice(&(n as u64).to_le_bytes());
    }
    let marked = !m.marked.is_empty();
    assert!(
        !marked || m.marked.len() == m.keys.len(),
        "one feature mark per vertex"
    );
    let flags = if colored { COLORED } else { 0 } | if marked { MARKED } else { 0 };
    b.extend_from_slice(&flags.to_le_bytes());
    b.extend_from_slice(&fingerprint.to_le_bytes());
    for k in &m.keys {
        b.extend_from_slice(&k.to_le_bytes());
    }
    for v in m.mesh.vertices.iter().chain(&m.mesh.normals) {
        push_f32s(&mut b, v);
    }
    push_f32s(&mut b, &m.mesh.quality);
    for i in 0..m.keys.len() {
        let c = m.colors.get(i).copied().flatten();
        b.extend_from_slice(&ColorField::color(c).0);
    }
    for i in 0..m.keys.len() {
        b.push(u8::from(m.marked.get(i).copied().unwrap_or(false)));
    }
    for f in &m.mesh.faces {
        for i in f {
            b.extend_from_slice(&i.to_le_bytes());
        }
    }
    assert_eq!(m.face_cells.len(), m.mesh.faces.len(), "one cell per face");
    for c in &m.face_cells {
        for i in c {
            b.extend_from_slice(&i.to_le_bytes());
        }
    }
    let crc = crc32c(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

/// One vertex of a tile mesh file.
#[derive(Debug, Clone, Copy)]
pub(super) struct TileVertex {
    /// Global lattice edge id.
    pub(super) key: VertexKey,
    /// Position.
    pub(super) p: [f32; 3],
    /// Normal (zero when the field gave none).
    pub(super) n: [f32; 3],
    /// Quality.
    pub(super) q: f32,
    /// Colour (none in a tile without colours).
    pub(super) c: ColorField,
    /// Feature mark (false in a tile without the feature marking).
    pub(super) f: bool,
}

impl TileVertex {
    /// The bits of position, normal, quality and colour (what seam copies must share).
    pub(super) fn bits(&self) -> ([u32; 3], [u32; 3], u32, [u8; 4], bool) {
        (
            self.p.map(f32::to_bits),
            self.n.map(f32::to_bits),
            self.q.to_bits(),
            self.c.0,
            self.f,
        )
    }
}

/// Where the parts of a tile mesh file are, from its header.
#[derive(Debug, Clone, Copy)]
pub(super) struct TileLayout {
    /// Vertices.
    pub(super) vertices: u64,
    /// Faces.
    pub(super) faces: u64,
    /// True when the vertices are coloured.
    pub(super) colored: bool,
    /// True when the vertices have feature marks.
    pub(super) marked: bool,
    /// Fingerprint of the plan that made the tile.
    pub(super) fingerprint: u64,
}

impl TileLayout {
    /// The layout of the file `path` of `len` bytes whose header is `h` (at least
    /// [`HEADER`] bytes when `len` is), checking that the sizes agree.
    fn of_header(path: &Path, h: &[u8], len: u64) -> Result<TileLayout, OutOfCoreError> {
        if len >= HEADER && h[..6] == MESH_MAGIC[..6] && h[..8] != MESH_MAGIC[..] {
            let v = String::from_utf8_lossy(&h[6..7]).into_owned();
            return Err(bad_tile(
                path,
                &format!(
                    "a tile mesh of format {v}, this rangefuse reads format {}",
                    FORMAT_VERSION
                ),
            ));
        }
        if len < HEADER || &h[..8] != MESH_MAGIC {
            return Err(bad_tile(path, "not a rangefuse tile mesh"));
        }
        let l = TileLayout {
            vertices: u64_at(&h[8..], 0),
            faces: u64_at(&h[8..], 1),
            colored: u64_at(&h[8..], 5) & COLORED != 0,
            marked: u64_at(&h[8..], 5) & MARKED != 0,
            fingerprint: u64_at(&h[8..], 6),
        };
        let need = l
            .vertices
            .checked_mul(TILE_VERTEX)
            .and_then(|v| l.faces.checked_mul(FACE).and_then(|f| v.checked_add(f)))
            .and_then(|b| b.checked_add(HEADER + TRAILER));
        if need != Some(len) {
            return Err(bad_tile(path, "truncated"));
        }
        Ok(l)
    }

    /// The layout of the tile mesh file `path`, reading only its header.
    pub(super) fn read(path: &Path) -> Result<TileLayout, OutOfCoreError> {
        let mut f = File::open(path).map_err(io_err(path))?;
        let len = f.metadata().map_err(io_err(path))?.len();
        let mut h = [0u8; HEADER as usize];
        if len >= HEADER {
            f.read_exact(&mut h).map_err(io_err(path))?;
        }
        Self::of_header(path, &h, len)
    }

    fn keys(&self) -> u64 {
        HEADER
    }
    fn positions(&self) -> u64 {
        HEADER + 16 * self.vertices
    }
    fn normals(&self) -> u64 {
        self.positions() + 12 * self.vertices
    }
    fn quality(&self) -> u64 {
        self.normals() + 12 * self.vertices
    }
    fn colors(&self) -> u64 {
        self.quality() + 4 * self.vertices
    }
    fn marks(&self) -> u64 {
        self.colors() + 4 * self.vertices
    }
    fn face_data(&self) -> u64 {
        self.marks() + self.vertices
    }
    /// Byte offset of the face cells.
    pub(super) fn face_cells(&self) -> u64 {
        self.face_data() + 12 * self.faces
    }

    /// The six vertex parts (ids, positions, normals, quality, colours, feature
    /// marks): byte offset and bytes per vertex.
    fn vertex_parts(&self) -> [(u64, u64); 6] {
        [
            (self.keys(), 16),
            (self.positions(), 12),
            (self.normals(), 12),
            (self.quality(), 4),
            (self.colors(), 4),
            (self.marks(), 1),
        ]
    }
}

/// Checks the tile mesh file `path` whole, reading it a part at a time: its size,
/// that the plan of fingerprint `fingerprint` made it, and its checksum. Returns its
/// layout.
///
/// # Errors
/// [`OutOfCoreError::BadTile`] saying which check failed; [`OutOfCoreError::Io`] when
/// it cannot be read.
pub(super) fn verify_tile(path: &Path, fingerprint: u64) -> Result<TileLayout, OutOfCoreError> {
    let l = TileLayout::read(path)?;
    if l.fingerprint != fingerprint {
        return Err(bad_tile(
            path,
            &format!(
                "made by another plan (fingerprint {:016x}, this plan's {fingerprint:016x})",
                l.fingerprint
            ),
        ));
    }
    let mut f = BufReader::with_capacity(1 << 20, File::open(path).map_err(io_err(path))?);
    let mut left = l.face_data() + FACE * l.faces;
    let mut crc = 0;
    let mut buf = vec![0u8; 1 << 20];
    while left > 0 {
        let n = left.min(buf.len() as u64) as usize;
        f.read_exact(&mut buf[..n]).map_err(io_err(path))?;
        crc = crc32c_append(crc, &buf[..n]);
        left -= n as u64;
    }
    let mut stored = [0u8; 4];
    f.read_exact(&mut stored).map_err(io_err(path))?;
    if u32::from_le_bytes(stored) != crc {
        return Err(bad_tile(path, "checksum mismatch (the file is damaged)"));
    }
    Ok(l)
}

/// `n` vertices from the vertex parts `parts` (ids, positions, normals, quality,
/// colours, feature marks).
fn decode_vertices(parts: [&[u8]; 6], n: usize) -> Vec<TileVertex> {
    let [k, p, nr, q, c, f] = parts;
    (0..n)
        .map(|i| TileVertex {
            key: u128_at(k, i),
            p: f32s(&p[12 * i..]),
            n: f32s(&nr[12 * i..]),
            q: f32_at(q, i),
            c: ColorField(c[4 * i..4 * i + 4].try_into().expect("4 bytes")),
            f: f[i] != 0,
        })
        .collect()
}

/// Faces from their bytes, each index checked against the `vertices` of the tile.
fn decode_faces(path: &Path, b: &[u8], vertices: u64) -> Result<Vec<[u32; 3]>, OutOfCoreError> {
    let faces: Vec<[u32; 3]> = b
        .chunks_exact(12)
        .map(|c| [u32_at(c, 0), u32_at(c, 1), u32_at(c, 2)])
        .collect();
    if faces.iter().flatten().any(|&i| u64::from(i) >= vertices) {
        return Err(bad_tile(path, "face index out of range"));
    }
    Ok(faces)
}

/// Face cells from their bytes (3 i32 each).
fn decode_cells(b: &[u8]) -> Vec<[i32; 3]> {
    b.chunks_exact(12)
        .map(|c| [0, 1, 2].map(|k| u32_at(c, k) as i32))
        .collect()
}

/// The cells of `n` faces from face `first` of the tile mesh file `path` (opened for
/// this read only, as [`read_vertices`]).
pub(super) fn read_face_cells(
    path: &Path,
    layout: &TileLayout,
    first: u64,
    n: u64,
) -> Result<Vec<[i32; 3]>, OutOfCoreError> {
    let mut f = File::open(path).map_err(io_err(path))?;
    let mut b = vec![0u8; (12 * n) as usize];
    read_at(path, &mut f, layout.face_cells() + 12 * first, &mut b)?;
    Ok(decode_cells(&b))
}

/// `n` vertices from vertex `first` of the tile mesh file `path` (opened for this read
/// only, so that a merge of thousands of tiles holds one descriptor at a time).
pub(super) fn read_vertices(
    path: &Path,
    layout: &TileLayout,
    first: u64,
    n: u64,
) -> Result<Vec<TileVertex>, OutOfCoreError> {
    let mut f = File::open(path).map_err(io_err(path))?;
    let mut parts: [Vec<u8>; 6] = Default::default();
    for (part, (at, size)) in parts.iter_mut().zip(layout.vertex_parts()) {
        *part = vec![0u8; (n * size) as usize];
        read_at(path, &mut f, at + first * size, part)?;
    }
    Ok(decode_vertices(
        parts.each_ref().map(Vec::as_slice),
        n as usize,
    ))
}

/// The layout and the faces (local indices) of the tile mesh file `path`.
pub(super) fn read_faces(path: &Path) -> Result<(TileLayout, Vec<[u32; 3]>), OutOfCoreError> {
    let l = TileLayout::read(path)?;
    let mut f = File::open(path).map_err(io_err(path))?;
    let mut b = vec![0u8; (12 * l.faces) as usize];
    read_at(path, &mut f, l.face_data(), &mut b)?;
    Ok((l, decode_faces(path, &b, l.vertices)?))
}

/// The tile mesh of the file `path`, whole (its checksum checked).
#[cfg(test)]
pub(super) fn decode_tile(path: &Path) -> Result<TileMesh, OutOfCoreError> {
    let b = read_all(path)?;
    let l = TileLayout::of_header(path, &b, b.len() as u64)?;
    let end = b.len() - TRAILER as usize;
    if crc32c(&b[..end]) != u32_at(&b[end..], 0) {
        return Err(bad_tile(path, "checksum mismatch (the file is damaged)"));
    }
    let nv = l.vertices as usize;
    let parts = l
        .vertex_parts()
        .map(|(at, size)| &b[at as usize..(at + size * l.vertices) as usize]);
    let vertices = decode_vertices(parts, nv);
    let faces = decode_faces(
        path,
        &b[l.face_data() as usize..l.face_cells() as usize],
        l.vertices,
    )?;
    let face_cells = decode_cells(&b[l.face_cells() as usize..end]);
    let count = |k: usize| u64_at(&b[8..], k) as usize;
    Ok(TileMesh {
        keys: vertices.iter().map(|v| v.key).collect(),
        mesh: TriMesh {
            vertices: vertices.iter().map(|v| v.p).collect(),
            faces,
            normals: vertices.iter().map(|v| v.n).collect(),
            quality: vertices.iter().map(|v| v.q).collect(),
            colors: Vec::new(),
        },
        face_cells,
        marked: if l.marked {
            vertices.iter().map(|v| v.f).collect()
        } else {
            Vec::new()
        },
        colors: if l.colored {
            vertices.iter().map(|v| v.c.get()).collect()
        } else {
            Vec::new()
        },
        corners: count(2),
        undefined_corners: count(3),
        cells: count(4),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_mesh_round_trips_and_truncation_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let m = TileMesh {
            keys: vec![3, 1 << 100, u128::MAX],
            mesh: TriMesh {
                vertices: vec![[0.5, -1.0, 2.0], [f32::MIN_POSITIVE, 0.0, -0.0], [1.0; 3]],
                faces: vec![[0, 1, 2]],
                normals: vec![[0.0, 0.0, 1.0]; 3],
                quality: vec![1.5, 2.5, 0.0],
                colors: Vec::new(),
            },
            colors: vec![Some([1, 2, 3]), None, Some([255, 0, 9])],
            face_cells: vec![[-1, 2, i32::MAX]],
            marked: vec![false, true, false],
            corners: 27,
            undefined_corners: 2,
            cells: 8,
        };
        let path = dir.path().join("t.mesh");
        let fp = 0x0123_4567_89ab_cdef;
        std::fs::write(&path, encode_tile(&m, fp)).unwrap();
        assert_eq!(decode_tile(&path).unwrap(), m);
        let l = TileLayout::read(&path).unwrap();
        assert_eq!(
            (l.vertices, l.faces, l.colored, l.fingerprint),
            (3, 1, true, fp)
        );
        assert_eq!(verify_tile(&path, fp).unwrap().faces, 1);
        let v = read_vertices(&path, &l, 1, 2).unwrap();
        assert_eq!(v.iter().map(|v| v.key).collect::<Vec<_>>(), m.keys[1..]);
        assert_eq!(
            v.iter().map(|v| v.c.get()).collect::<Vec<_>>(),
            m.colors[1..]
        );
        assert_eq!(v.iter().map(|v| v.f).collect::<Vec<_>>(), m.marked[1..]);
        // Without colours: none stored, none read back.
        let plain = TileMesh {
            colors: Vec::new(),
            ..m.clone()
        };
        std::fs::write(&path, encode_tile(&plain, fp)).unwrap();
        assert_eq!(decode_tile(&path).unwrap(), plain);
        assert!(!TileLayout::read(&path).unwrap().colored);
        assert_eq!(read_faces(&path).unwrap().1, m.mesh.faces);
        let b = encode_tile(&m, fp);
        std::fs::write(&path, &b[..b.len() - 1]).unwrap();
        let e = decode_tile(&path).unwrap_err().to_string();
        assert!(e.contains("truncated") && e.contains("t.mesh"), "{e}");
        let e = verify_tile(&path, fp).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
        std::fs::write(&path, &b[..20]).unwrap();
        let e = TileLayout::read(&path).unwrap_err().to_string();
        assert!(e.contains("not a rangefuse tile mesh"), "{e}");
        assert_eq!(
            read_face_cells(&path_of(&dir, &m, fp), &l, 0, 1).unwrap(),
            m.face_cells
        );
        // A tile of the version before (no face cells) is refused in one line.
        let mut old = encode_tile(&m, fp);
        old[6] = b'4';
        std::fs::write(&path, &old).unwrap();
        let e = verify_tile(&path, fp).unwrap_err().to_string();
        assert!(
            e.contains(
                "a tile mesh of format 4, this rangefuse reads format 5; delete it and run the tile again"
            ) && !e.contains('\n'),
            "{e}"
        );
    }

    /// `m` written to a file of `dir` (`u.mesh`).
    fn path_of(dir: &tempfile::TempDir, m: &TileMesh, fp: u64) -> PathBuf {
        let p = dir.path().join("u.mesh");
        std::fs::write(&p, encode_tile(m, fp)).unwrap();
        p
    }

    #[test]
    fn a_damaged_or_foreign_tile_file_does_not_verify() {
        let dir = tempfile::tempdir().unwrap();
        let m = TileMesh {
            keys: (0..40).collect(),
            mesh: TriMesh {
                vertices: (0..40).map(|i| [i as f32, 0.5, -1.0]).collect(),
                faces: (0..38).map(|i| [i, i + 1, i + 2]).collect(),
                normals: vec![[0.0, 0.0, 1.0]; 40],
                quality: vec![1.0; 40],
                colors: Vec::new(),
            },
            colors: (0..40).map(|i| Some([i as u8, 7, 200])).collect(),
            face_cells: (0..38).map(|i| [i / 4, -2, 7]).collect(),
            marked: Vec::new(),
            corners: 100,
            undefined_corners: 3,
            cells: 20,
        };
        let path = dir.path().join("t.mesh");
        let b = encode_tile(&m, 7);
        // Every single-bit flip anywhere in the file is found (a CRC finds every
        // error of fewer than 32 bits); the size, header and fingerprint checks
        // find those of the header before the checksum is read.
        for at in (0..b.len()).step_by(13).chain([b.len() - 1]) {
            let mut d = b.clone();
            d[at] ^= 0x10;
            std::fs::write(&path, &d).unwrap();
            assert!(
                verify_tile(&path, 7).is_err(),
                "flip at byte {at} not found"
            );
        }
        std::fs::write(&path, &b).unwrap();
        let e = verify_tile(&path, 8).unwrap_err().to_string();
        assert!(
            e.contains(
                "made by another plan (fingerprint 0000000000000007, this plan's 0000000000000008)"
            ),
            "{e}"
        );
        let mut d = b.clone();
        let end = d.len() - 4;
        d[end - 20] ^= 1; // a position bit
        std::fs::write(&path, &d).unwrap();
        let e = verify_tile(&path, 7).unwrap_err().to_string();
        assert!(
            e.contains("checksum mismatch") && e.contains("t.mesh"),
            "{e}"
        );
    }

    #[test]
    fn sample_files_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let paths = vec![dir.path().join("0.bin"), dir.path().join("1.bin")];
        let mut w = SampleWriters::new(paths.clone(), 42);
        let mut rec = Vec::new();
        let red = ColorField::color(Some([200, 10, 20]));
        push_sample(
            &mut rec,
            &[1.0, -2.0, 3.5],
            &[0.0, 1.0, 0.0],
            0.25,
            0.125,
            red,
        );
        assert_eq!(sample_point(&rec), [1.0, -2.0, 3.5]);
        assert_eq!(sample_color(&rec).get(), Some([200, 10, 20]));
        w.write(0, &rec).unwrap();
        set_sample_color(&mut rec, ColorField::color(None));
        w.write(0, &rec).unwrap();
        w.finish().unwrap();
        let s = read_tile_samples(&paths[0], 42).unwrap();
        assert_eq!(s.points, vec![[1.0, -2.0, 3.5]; 2]);
        assert_eq!(
            (s.normals[1], s.weights[1], s.radii[1]),
            ([0.0, 1.0, 0.0], 0.25, 0.125)
        );
        assert_eq!(
            s.colors.iter().map(|c| c.get()).collect::<Vec<_>>(),
            vec![Some([200, 10, 20]), None]
        );
        assert!(read_tile_samples(&paths[1], 42).unwrap().points.is_empty());
        // The spools' intensity field.
        for v in [Some(0.25f32), Some(-3e9), None] {
            assert_eq!(ColorField::of_intensity(v).intensity(), v);
        }
        // Another plan's, cut short, damaged.
        let e = read_tile_samples(&paths[0], 43).unwrap_err().to_string();
        assert!(
            e.contains("made by another plan; make the plan again"),
            "{e}"
        );
        let b = std::fs::read(&paths[0]).unwrap();
        std::fs::write(&paths[1], &b[..b.len() - 1]).unwrap();
        let e = read_tile_samples(&paths[1], 42).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
        let mut d = b.clone();
        d[5] ^= 2;
        std::fs::write(&paths[1], &d).unwrap();
        let e = read_tile_samples(&paths[1], 42).unwrap_err().to_string();
        assert!(e.contains("checksum mismatch"), "{e}");
        // The plan's spool has no trailer.
        std::fs::write(&paths[1], &rec[..SAMPLE_RECORD - 1]).unwrap();
        let e = read_samples(&paths[1]).unwrap_err().to_string();
        assert!(e.contains("truncated sample file"), "{e}");
    }
}
