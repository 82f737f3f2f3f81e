//! The final pass of the out-of-core path: welds the tiles' meshes by global lattice
//! edge id and writes one binary PLY without holding the mesh in memory. The bytes are
//! those [`super::merge_tiles`] followed by [`crate::io::ply::write_mesh`] would write
//! (tested), so the out-of-core output equals the in-core one.
//!
//! Why it streams: a tile's vertices are sorted by id, so one k-way merge over the
//! tiles' files visits the welded vertices in id order, the order of the in-core mesh;
//! only a tile's seam vertices meet copies from other tiles, and they meet them there.
//! Four passes, with the mesh's data on disk in between (`scratch`, removed at the end):
//! 1. the k-way merge writes the welded vertices (28 bytes each) in order, and for each
//!    tile the welded id, position and quality of each of its vertices (20 bytes each);
//! 2. the faces, tile by tile: the normals of the vertices the field gave none (the
//!    area-weighted sum of their triangles' normals, added in the in-core order: tile
//!    after tile, triangle after triangle), the quality trim, the counts;
//! 3. the header (the counts are known now) and the vertices, read back in order;
//! 4. the faces, tile by tile again, renumbered.
//!
//! Memory: one tile's faces and vertex map, a read buffer per tile, one bit per welded
//! vertex when triangles are trimmed by quality (the renumbering), and 32 bytes per
//! vertex without a normal from the field (rare).

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fs::{File, OpenOptions};
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::out_of_core::{OutOfCoreError, MESH_MAGIC};
use super::tiles::MergeReport;
use crate::extract::VertexKey;
use crate::io::AtomicFile;
use crate::normals::{cross, normalize, sub};

/// Bytes of a tile mesh file's header: magic and five counts.
const HEADER: u64 = 48;
/// Bytes of one vertex of a tile file: key, position, normal, quality.
const TILE_VERTEX: u64 = 16 + 12 + 12 + 4;
/// Bytes of one welded vertex in the scratch file: position, normal, quality.
const WELDED: usize = 28;
/// Bytes of one entry of a tile's vertex map: welded id, quality, position.
const MAP: usize = 20;
/// Read and write buffers of all tiles together, bytes.
const BUFFER_BUDGET: usize = 32 << 20;

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutOfCoreError + '_ {
    move |source| OutOfCoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn bad(path: &Path, message: &str) -> OutOfCoreError {
    OutOfCoreError::BadTile {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

fn f32s<const N: usize>(b: &[u8]) -> [f32; N] {
    std::array::from_fn(|k| f32::from_le_bytes(b[4 * k..4 * k + 4].try_into().unwrap()))
}

fn u32_at(b: &[u8], k: usize) -> u32 {
    u32::from_le_bytes(b[4 * k..4 * k + 4].try_into().unwrap())
}

/// Where the parts of a tile mesh file are (layout: `out_of_core::encode_tile`).
#[derive(Debug, Clone, Copy)]
struct Layout {
    vertices: u64,
    faces: u64,
}

impl Layout {
    fn read(path: &Path) -> Result<Layout, OutOfCoreError> {
        let mut f = File::open(path).map_err(io_err(path))?;
        let len = f.metadata().map_err(io_err(path))?.len();
        let mut h = [0u8; HEADER as usize];
        if len < HEADER {
            return Err(bad(path, "not a rangefuse tile mesh"));
        }
        f.read_exact(&mut h).map_err(io_err(path))?;
        if &h[..8] != MESH_MAGIC {
            return Err(bad(path, "not a rangefuse tile mesh"));
        }
        let u = |k: usize| u64::from_le_bytes(h[8 + 8 * k..16 + 8 * k].try_into().unwrap());
        let l = Layout {
            vertices: u(0),
            faces: u(1),
        };
        let need = l
            .vertices
            .checked_mul(TILE_VERTEX)
            .and_then(|v| l.faces.checked_mul(12).and_then(|f| v.checked_add(f)))
            .and_then(|b| b.checked_add(HEADER));
        if need != Some(len) {
            return Err(bad(path, "truncated"));
        }
        Ok(l)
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
    fn face_data(&self) -> u64 {
        self.quality() + 4 * self.vertices
    }
}

fn read_at(path: &Path, f: &mut File, at: u64, buf: &mut [u8]) -> Result<(), OutOfCoreError> {
    f.seek(SeekFrom::Start(at))
        .and_then(|_| f.read_exact(buf))
        .map_err(io_err(path))
}

/// One vertex of a tile.
#[derive(Debug, Clone, Copy)]
struct Vertex {
    key: VertexKey,
    p: [f32; 3],
    n: [f32; 3],
    q: f32,
}

impl Vertex {
    fn bits(&self) -> ([u32; 3], [u32; 3], u32) {
        (
            self.p.map(f32::to_bits),
            self.n.map(f32::to_bits),
            self.q.to_bits(),
        )
    }
}

/// Reads a tile's vertices in order, a chunk at a time (the file is opened per chunk,
/// so that thousands of tiles need no more than one descriptor at a time).
struct Cursor {
    path: PathBuf,
    layout: Layout,
    chunk: u64,
    loaded: u64,
    buf: Vec<Vertex>,
    at: usize,
    last: Option<VertexKey>,
}

impl Cursor {
    fn next(&mut self) -> Result<Option<Vertex>, OutOfCoreError> {
        if self.at == self.buf.len() {
            if self.loaded == self.layout.vertices {
                return Ok(None);
            }
            let n = self.chunk.min(self.layout.vertices - self.loaded);
            let l = &self.layout;
            let mut f = File::open(&self.path).map_err(io_err(&self.path))?;
            let mut part = |at: u64, size: u64| -> Result<Vec<u8>, OutOfCoreError> {
                let mut b = vec![0u8; (n * size) as usize];
                read_at(&self.path, &mut f, at + self.loaded * size, &mut b)?;
                Ok(b)
            };
            let (k, p, nr, q) = (
                part(l.keys(), 16)?,
                part(l.positions(), 12)?,
                part(l.normals(), 12)?,
                part(l.quality(), 4)?,
            );
            self.buf.clear();
            self.buf.extend((0..n as usize).map(|i| Vertex {
                key: u128::from_le_bytes(k[16 * i..16 * i + 16].try_into().unwrap()),
                p: f32s(&p[12 * i..]),
                n: f32s(&nr[12 * i..]),
                q: f32s::<1>(&q[4 * i..])[0],
            }));
            self.loaded += n;
            self.at = 0;
        }
        let v = self.buf[self.at];
        self.at += 1;
        if self.last.is_some_and(|k| k >= v.key) {
            return Err(bad(&self.path, "vertex ids not sorted"));
        }
        self.last = Some(v.key);
        Ok(Some(v))
    }
}

/// A tile's vertex map being written: its entries are made in the tile's vertex order.
struct MapWriter {
    path: PathBuf,
    buf: Vec<u8>,
    flush_at: usize,
}

impl MapWriter {
    fn push(&mut self, g: u32, w: &Vertex) -> Result<(), OutOfCoreError> {
        self.buf.extend_from_slice(&g.to_le_bytes());
        self.buf.extend_from_slice(&w.q.to_le_bytes());
        for x in w.p {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
        if self.buf.len() >= self.flush_at {
            self.flush()?;
        }
        Ok(())
    }
    fn flush(&mut self) -> Result<(), OutOfCoreError> {
        let mut f = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.path)
            .map_err(io_err(&self.path))?;
        f.write_all(&self.buf).map_err(io_err(&self.path))?;
        self.buf.clear();
        Ok(())
    }
}

/// One bit per welded vertex: used by a kept triangle. Answers the new index of a
/// vertex (the used ones before it).
struct Used {
    bits: Vec<u64>,
    before: Vec<u32>,
}

impl Used {
    fn new(n: usize) -> Self {
        Used {
            bits: vec![0; n.div_ceil(64)],
            before: Vec::new(),
        }
    }
    fn set(&mut self, g: u32) {
        self.bits[g as usize / 64] |= 1 << (g % 64);
    }
    fn get(&self, g: u32) -> bool {
        self.bits[g as usize / 64] & (1 << (g % 64)) != 0
    }
    fn count(&mut self) -> usize {
        let mut total = 0u32;
        self.before = self
            .bits
            .iter()
            .map(|w| {
                let b = total;
                total += w.count_ones();
                b
            })
            .collect();
        total as usize
    }
    fn rank(&self, g: u32) -> u32 {
        let w = g as usize / 64;
        self.before[w] + (self.bits[w] & ((1u64 << (g % 64)) - 1)).count_ones()
    }
}

/// One entry of a tile's vertex map: welded id, quality, position.
type MapEntry = (u32, f32, [f32; 3]);

/// A tile's faces (local indices) and its vertex map.
fn tile_faces(
    path: &Path,
    map_path: &Path,
) -> Result<(Vec<[u32; 3]>, Vec<MapEntry>), OutOfCoreError> {
    let l = Layout::read(path)?;
    let mut f = File::open(path).map_err(io_err(path))?;
    let mut b = vec![0u8; (12 * l.faces) as usize];
    read_at(path, &mut f, l.face_data(), &mut b)?;
    let nv = l.vertices;
    let mut faces = Vec::with_capacity(l.faces as usize);
    for c in b.chunks_exact(12) {
        let t = [u32_at(c, 0), u32_at(c, 1), u32_at(c, 2)];
        if t.iter().any(|&i| u64::from(i) >= nv) {
            return Err(bad(path, "face index out of range"));
        }
        faces.push(t);
    }
    let m = if nv == 0 {
        Vec::new()
    } else {
        std::fs::read(map_path).map_err(io_err(map_path))?
    };
    if m.len() as u64 != nv * MAP as u64 {
        return Err(bad(map_path, "vertex map does not match its tile"));
    }
    let map = m
        .chunks_exact(MAP)
        .map(|e| (u32_at(e, 0), f32s::<1>(&e[4..])[0], f32s(&e[8..])))
        .collect();
    Ok((faces, map))
}

/// PLY header of the mesh [`crate::io::ply::write_mesh`] writes (binary little endian,
/// position, normal, quality, triangles).
fn header(vertices: usize, faces: usize, f64_positions: bool) -> String {
    let pty = if f64_positions { "double" } else { "float" };
    let mut h = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by rangefuse\nelement vertex {vertices}\nproperty {pty} x\nproperty {pty} y\nproperty {pty} z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float quality\n"
    );
    if faces > 0 {
        h.push_str(&format!(
            "element face {faces}\nproperty list uchar int vertex_indices\n"
        ));
    }
    h.push_str("end_header\n");
    h
}

/// Welds the tile meshes `tiles` (files written by [`super::run_tile`], in tile order)
/// and writes the mesh to `output` (binary PLY; positions plus `origin`, as f64 when
/// `origin` is not zero), dropping the triangles with a vertex of quality below
/// `min_quality`. `scratch` is a folder for the intermediate files (created, then
/// removed). The output appears only when complete.
pub fn merge_streamed(
    tiles: &[PathBuf],
    scratch: &Path,
    origin: [f64; 3],
    min_quality: Option<f32>,
    output: &Path,
) -> Result<MergeReport, OutOfCoreError> {
    if scratch.exists() {
        std::fs::remove_dir_all(scratch).map_err(io_err(scratch))?;
    }
    std::fs::create_dir_all(scratch).map_err(io_err(scratch))?;
    let result = merge_in(tiles, scratch, origin, min_quality, output);
    let _ = std::fs::remove_dir_all(scratch);
    result
}

fn merge_in(
    tiles: &[PathBuf],
    scratch: &Path,
    origin: [f64; 3],
    min_quality: Option<f32>,
    output: &Path,
) -> Result<MergeReport, OutOfCoreError> {
    let per_tile = (BUFFER_BUDGET / tiles.len().max(1)).clamp(4 << 10, 1 << 20);
    let map_path = |t: usize| scratch.join(format!("{t:06}.map"));
    let mut cursors = Vec::with_capacity(tiles.len());
    let mut maps = Vec::with_capacity(tiles.len());
    for (t, path) in tiles.iter().enumerate() {
        cursors.push(Cursor {
            path: path.clone(),
            layout: Layout::read(path)?,
            chunk: (per_tile as u64 / TILE_VERTEX).max(16),
            loaded: 0,
            buf: Vec::new(),
            at: 0,
            last: None,
        });
        maps.push(MapWriter {
            path: map_path(t),
            buf: Vec::new(),
            flush_at: per_tile,
        });
    }

    // (1) The k-way merge: welded vertices in id order, ties in tile order (the first
    // tile's copy is kept, as in `merge_tiles`).
    let welded_path = scratch.join("vertices.bin");
    let wf = File::create(&welded_path).map_err(io_err(&welded_path))?;
    let mut welded = BufWriter::with_capacity(1 << 20, wf);
    let mut heap = BinaryHeap::with_capacity(tiles.len());
    let mut heads: Vec<Option<Vertex>> = Vec::with_capacity(tiles.len());
    for (t, c) in cursors.iter_mut().enumerate() {
        let v = c.next()?;
        if let Some(v) = &v {
            heap.push(Reverse((v.key, t)));
        }
        heads.push(v);
    }
    let mut report = MergeReport::default();
    // Welded ids of the vertices without a normal from the field, ascending.
    let mut unnormalled: Vec<u32> = Vec::new();
    let mut count: u64 = 0;
    let mut record = [0u8; WELDED];
    while let Some(Reverse((key, t0))) = heap.pop() {
        if count > i32::MAX as u64 {
            return Err(bad(
                &tiles[t0],
                "more than 2^31 vertices: too many for one PLY",
            ));
        }
        let g = count as u32;
        count += 1;
        let first = heads[t0].take().expect("a head for each heap entry");
        for (k, x) in first.p.iter().chain(&first.n).chain([&first.q]).enumerate() {
            record[4 * k..4 * k + 4].copy_from_slice(&x.to_le_bytes());
        }
        welded.write_all(&record).map_err(io_err(&welded_path))?;
        if first.n == [0.0; 3] {
            unnormalled.push(g);
        }
        let mut advance = |t: usize,
                           heap: &mut BinaryHeap<Reverse<(VertexKey, usize)>>,
                           heads: &mut Vec<Option<Vertex>>|
         -> Result<(), OutOfCoreError> {
            maps[t].push(g, &first)?;
            let v = cursors[t].next()?;
            if let Some(v) = &v {
                heap.push(Reverse((v.key, t)));
            }
            heads[t] = v;
            Ok(())
        };
        advance(t0, &mut heap, &mut heads)?;
        let mut copies = 1;
        while let Some(&Reverse((k, t))) = heap.peek() {
            if k != key {
                break;
            }
            heap.pop();
            let v = heads[t].take().expect("a head for each heap entry");
            if v.bits() != first.bits() {
                report.mismatched += 1;
            }
            copies += 1;
            advance(t, &mut heap, &mut heads)?;
        }
        if copies > 1 {
            report.seam_vertices += 1;
        }
    }
    drop(heads);
    welded
        .into_inner()
        .map_err(|e| e.into_error())
        .map_err(io_err(&welded_path))?;
    for m in &mut maps {
        m.flush()?;
    }
    drop(cursors);
    let n = count as usize;
    report.vertices = n;

    // (2) Faces: missing normals (before the trim, as in the in-core path), the trim.
    let mut acc = vec![[0.0f64; 3]; unnormalled.len()];
    let mut used = min_quality.map(|_| Used::new(n));
    let mut kept_faces = 0usize;
    let keeps = |t: &[u32; 3], map: &[MapEntry]| {
        min_quality.is_none_or(|q| t.iter().all(|&i| map[i as usize].1 >= q))
    };
    for (t, path) in tiles.iter().enumerate() {
        let (faces, map) = tile_faces(path, &map_path(t))?;
        for f in &faces {
            if !unnormalled.is_empty() {
                let [a, b, c] = f.map(|i| map[i as usize].2);
                let nr = cross(sub(b, a), sub(c, a));
                for &i in f {
                    if let Ok(s) = unnormalled.binary_search(&map[i as usize].0) {
                        for k in 0..3 {
                            acc[s][k] += nr[k];
                        }
                    }
                }
            }
            if keeps(f, &map) {
                kept_faces += 1;
                if let Some(u) = &mut used {
                    for &i in f {
                        u.set(map[i as usize].0);
                    }
                }
            }
        }
    }
    let filled: Vec<[f32; 3]> = acc
        .into_iter()
        .map(|v| normalize(v).unwrap_or([0.0; 3]))
        .collect();
    let out_vertices = match &mut used {
        Some(u) => u.count(),
        None => n,
    };
    report.mesh_vertices = out_vertices;
    report.mesh_faces = kept_faces;

    // (3) Header and vertices.
    let wide = origin != [0.0; 3];
    let mut out = AtomicFile::create(output)?;
    out.write_all(header(out_vertices, kept_faces, wide).as_bytes())?;
    let rf = File::open(&welded_path).map_err(io_err(&welded_path))?;
    let mut reader = BufReader::with_capacity(1 << 20, rf);
    let mut buf: Vec<u8> = Vec::with_capacity(1 << 16);
    let mut next_unnormalled = 0usize;
    for g in 0..n as u32 {
        reader
            .read_exact(&mut record)
            .map_err(io_err(&welded_path))?;
        let [x, y, z, nx, ny, nz, q] = f32s::<7>(&record);
        let mut normal = [nx, ny, nz];
        if unnormalled.get(next_unnormalled) == Some(&g) {
            normal = filled[next_unnormalled];
            next_unnormalled += 1;
        }
        if used.as_ref().is_some_and(|u| !u.get(g)) {
            continue;
        }
        if wide {
            for (a, v) in [x, y, z].into_iter().enumerate() {
                buf.extend_from_slice(&(f64::from(v) + origin[a]).to_le_bytes());
            }
        } else {
            for v in [x, y, z] {
                buf.extend_from_slice(&v.to_le_bytes());
            }
        }
        for v in normal.into_iter().chain([q]) {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        if buf.len() > (1 << 16) - 256 {
            out.write_all(&buf)?;
            buf.clear();
        }
    }
    drop(reader);

    // (4) Faces, renumbered.
    for (t, path) in tiles.iter().enumerate() {
        let (faces, map) = tile_faces(path, &map_path(t))?;
        for f in faces.iter().filter(|f| keeps(f, &map)) {
            buf.push(3);
            for &i in f {
                let g = map[i as usize].0;
                let id = used.as_ref().map_or(g, |u| u.rank(g));
                buf.extend_from_slice(&(id as i32).to_le_bytes());
            }
            if buf.len() > (1 << 16) - 256 {
                out.write_all(&buf)?;
                buf.clear();
            }
        }
    }
    out.write_all(&buf)?;
    out.commit()?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::ply::{write_mesh, Positions};
    use crate::mesh::TriMesh;
    use crate::pipeline::out_of_core::encode_tile;
    use crate::pipeline::tiles::{merge_tiles, TileMesh};
    use crate::random::Stream;

    /// Id, position, normal, quality.
    type PoolVertex = (VertexKey, [f32; 3], [f32; 3], f32);

    /// Tiles over a shared id range, so that some vertices are in several tiles
    /// (seams); some vertices have no normal and some a low quality.
    fn tiles(seed: u64, count: usize) -> Vec<TileMesh> {
        let s = Stream::new(seed, &[]);
        let mut draw = 0u64;
        let mut u = || {
            draw += 1;
            s.unit(draw)
        };
        // Every tile draws its ids from a pool, and a seam vertex has the same
        // position, normal and quality in every tile that has it.
        let pool: Vec<PoolVertex> = (0..400)
            .map(|i| {
                let p = [u() as f32, u() as f32, u() as f32];
                let n = if u() < 0.1 {
                    [0.0; 3]
                } else {
                    [0.0, (u() - 0.5) as f32, 1.0]
                };
                ((i as u128) * 7 + (1 << 90), p, n, u() as f32)
            })
            .collect();
        (0..count)
            .map(|t| {
                let mut ids: Vec<usize> = (0..pool.len())
                    .filter(|&i| (i * 31 + t * 17) % 5 < 2 || (i / 80) == t % 5)
                    .collect();
                ids.sort_unstable_by_key(|&i| pool[i].0);
                ids.dedup();
                let nv = ids.len() as u32;
                let mut faces = Vec::new();
                for k in 0..(nv as usize) {
                    let a = k as u32;
                    faces.push([a, (a + 1) % nv, (a + 7) % nv]);
                }
                let v = |f: fn(&PoolVertex) -> [f32; 3]| ids.iter().map(|&i| f(&pool[i])).collect();
                TileMesh {
                    keys: ids.iter().map(|&i| pool[i].0).collect(),
                    mesh: TriMesh {
                        vertices: v(|e| e.1),
                        normals: v(|e| e.2),
                        quality: ids.iter().map(|&i| pool[i].3).collect(),
                        faces,
                    },
                    corners: 0,
                    undefined_corners: 0,
                    cells: 0,
                }
            })
            .collect()
    }

    fn in_memory(parts: &[TileMesh], origin: [f64; 3], q: Option<f32>, path: &Path) -> MergeReport {
        let (mesh, report) = merge_tiles(parts, q);
        let world: Vec<[f64; 3]> = mesh
            .vertices
            .iter()
            .map(|v| [0, 1, 2].map(|a| f64::from(v[a]) + origin[a]))
            .collect();
        let positions = if origin == [0.0; 3] {
            Positions::F32(&mesh.vertices)
        } else {
            Positions::F64(&world)
        };
        write_mesh(
            path,
            positions,
            Some(&mesh.normals),
            Some(&mesh.quality),
            None,
            &mesh.faces,
        )
        .unwrap();
        report
    }

    #[test]
    fn streamed_merge_writes_the_bytes_of_the_in_memory_merge() {
        let dir = tempfile::tempdir().unwrap();
        for (seed, count, origin, q) in [
            (1, 5, [0.0; 3], None),
            (2, 7, [1e6, -3.0, 0.5], Some(0.3)),
            (3, 1, [0.0; 3], Some(0.5)),
            (4, 3, [2.0, 0.0, 0.0], Some(2.0)),
        ] {
            let mut parts = tiles(seed, count);
            // An empty tile, as a plan has where the halo holds no surface.
            parts.insert(count / 2, TileMesh::default());
            let paths: Vec<PathBuf> = parts
                .iter()
                .enumerate()
                .map(|(t, m)| {
                    let p = dir.path().join(format!("{seed}-{t}.mesh"));
                    std::fs::write(&p, encode_tile(m)).unwrap();
                    p
                })
                .collect();
            let (a, b) = (dir.path().join("a.ply"), dir.path().join("b.ply"));
            let ra = in_memory(&parts, origin, q, &a);
            let scratch = dir.path().join("scratch");
            let rb = merge_streamed(&paths, &scratch, origin, q, &b).unwrap();
            assert!(!scratch.exists());
            assert_eq!(
                (rb.vertices, rb.seam_vertices, rb.mismatched),
                (ra.vertices, ra.seam_vertices, ra.mismatched)
            );
            if count > 1 {
                assert!(ra.seam_vertices > 10, "{ra:?}");
            }
            assert_eq!(
                (rb.mesh_vertices, rb.mesh_faces),
                (ra.mesh_vertices, ra.mesh_faces)
            );
            if q == Some(0.3) {
                assert!(
                    ra.mesh_vertices < ra.vertices && ra.mesh_faces > 0,
                    "{ra:?}"
                );
            }
            if q == Some(2.0) {
                assert_eq!(rb.mesh_faces, 0);
            }
            assert_eq!(
                std::fs::read(&a).unwrap(),
                std::fs::read(&b).unwrap(),
                "seed {seed}"
            );
        }
    }

    #[test]
    fn damaged_tiles_are_errors_and_leave_no_output() {
        let dir = tempfile::tempdir().unwrap();
        let parts = tiles(5, 2);
        let p = dir.path().join("t.mesh");
        let mut b = encode_tile(&parts[0]);
        let out = dir.path().join("out.ply");
        let scratch = dir.path().join("scratch");
        b.pop();
        std::fs::write(&p, &b).unwrap();
        let e =
            merge_streamed(std::slice::from_ref(&p), &scratch, [0.0; 3], None, &out).unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
        // Ids out of order.
        let mut m = parts[0].clone();
        m.keys.swap(0, 1);
        std::fs::write(&p, encode_tile(&m)).unwrap();
        let e =
            merge_streamed(std::slice::from_ref(&p), &scratch, [0.0; 3], None, &out).unwrap_err();
        assert!(e.to_string().contains("not sorted"), "{e}");
        assert!(!out.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
