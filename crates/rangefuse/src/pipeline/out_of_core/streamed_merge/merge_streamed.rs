//! [`merge_streamed`], its passes (see the module docs of
//! [`super`]) each a function, and the scratch folder they share.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use super::face_order::{rank_faces, read_ranks, Appender, FaceCursor, KEPT_FACE};
use super::ply_header::header;
use super::used::Used;
use super::vertex_cursor::Cursor;
use super::vertex_map::{tile_faces, MapEntry, MapWriter};
use crate::extract::{is_feature_key, VertexKey};
use crate::io::atomic::TemporaryFolder;
use crate::io::AtomicFile;
use crate::linalg::{cross, sub_widened, unit_f32};
use crate::mesh::{vertex_fans, Corner, ManifoldSplit, PercentileTrim};
use crate::mls::vertex_colors::NO_COLOR;
use crate::pipeline::out_of_core::error::{bad_tile, io_err};
use crate::pipeline::out_of_core::le_bytes::{f32s, push_f32s};
use crate::pipeline::out_of_core::tile_file::{ColorField, TileVertex, TILE_VERTEX};
use crate::pipeline::{MergeReport, OutOfCoreError};

/// Bytes of one welded vertex in the scratch file: position, normal, quality, colour,
/// feature mark.
const WELDED: usize = 33;
/// Read and write buffers of all tiles together, bytes.
const BUFFER_BUDGET: usize = 32 << 20;
/// The output is written in pieces of about this many bytes.
const OUTPUT_CHUNK: usize = 1 << 16;

/// Welds the tile meshes `tiles` (files written by [`crate::pipeline::run_tile`], in
/// tile order) and writes the mesh to `output` (binary PLY; positions plus `origin`, as
/// f64 when `origin` is not zero), dropping the triangles with a vertex of quality below
/// `min_quality` or below the `trim` percentile of the welded vertices' quality (the
/// rule of [`crate::mesh::trim_by_percentile`], its threshold found by
/// [`percentile_threshold`]), and splitting the non-manifold vertices
/// ([`crate::mesh::split_non_manifold`]); with `colors` each vertex's colour too (grey
/// where none reached, counted in [`MergeReport::uncoloured`]); with `features` (the
/// plan marks features) each vertex's feature mark as the property `feature` (1
/// marked, 0 not), as `rangefuse reconstruct` writes it in core. `scratch` is a folder
/// for the intermediate files (created, then removed). The output appears only when
/// complete.
#[allow(clippy::too_many_arguments)]
pub fn merge_streamed(
    tiles: &[PathBuf],
    scratch: &Path,
    origin: [f64; 3],
    min_quality: Option<f32>,
    trim: Option<f64>,
    colors: bool,
    features: bool,
    output: &Path,
) -> Result<MergeReport, OutOfCoreError> {
    let scratch = Scratch::create(scratch)?;
    let per_tile = (BUFFER_BUDGET / tiles.len().max(1)).clamp(4 << 10, 1 << 20);
    let welded = weld_vertices(tiles, &scratch, per_tile)?;
    let threshold = match (min_quality, trim) {
        (None, Some(p)) => percentile_threshold(tiles, &scratch, &welded, p)?,
        _ => None,
    };
    rank_faces(tiles, |t| scratch.ranks(t), per_tile)?;
    let faces = FacePass::run(
        tiles,
        &scratch,
        &welded,
        min_quality.or(threshold),
        per_tile,
    )?;
    let wide = origin != [0.0; 3];
    let mut out = Output {
        file: AtomicFile::create(output)?,
        buf: Vec::with_capacity(OUTPUT_CHUNK),
    };
    let vertices = faces.vertices + faces.split.counts.copies;
    // An empty mesh has no colours to write (as the in-core writer does).
    let colors = colors && vertices > 0;
    out.file
        .write_all(header(vertices, faces.faces, wide, features, colors).as_bytes())?;
    let uncoloured = write_vertices(
        &mut out,
        &scratch,
        &welded,
        &faces,
        wide.then_some(origin),
        (features, colors),
    )?;
    write_faces(&mut out, &scratch, &faces, per_tile)?;
    out.file.write_all(&out.buf)?;
    out.file.commit()?;
    let mut report = welded.report;
    report.mesh_vertices = vertices;
    report.mesh_faces = faces.faces;
    report.split = faces.split.counts;
    report.uncoloured = uncoloured;
    if min_quality.is_none() {
        report.trim = trim.map(|percent| PercentileTrim {
            percent,
            threshold: threshold.unwrap_or_default(),
            faces_removed: faces.all_faces - faces.faces,
            vertices_removed: welded.count - faces.vertices,
        });
    }
    Ok(report)
}

/// The support value of the percentile trim: the `percent`-th percentile of the
/// quality of the welded vertices that triangles use, exactly as
/// [`crate::mesh::support_percentile`] takes it (sorted ascending by `total_cmp`,
/// `q_k` for `k = floor(percent / 100 (n - 1))`); `None` without triangles. Found
/// without holding the qualities: a pass over the faces marks the vertices used, a pass
/// over the welded vertices counts them by the top 16 bits of their order key, and a
/// second one gathers the bucket that holds rank `k` (at most that bucket's keys in
/// memory) and selects in it.
fn percentile_threshold(
    tiles: &[PathBuf],
    scratch: &Scratch,
    welded: &Welded,
    percent: f64,
) -> Result<Option<f32>, OutOfCoreError> {
    let mut used = Used::new(welded.count);
    for (t, path) in tiles.iter().enumerate() {
        let (faces, map) = tile_faces(path, &scratch.map(t))?;
        for f in &faces {
            for &i in f {
                used.set(map[i as usize].0);
            }
        }
    }
    let n = used.count();
    if n == 0 {
        return Ok(None);
    }
    // An order key that sorts as `f32::total_cmp` does.
    let key = |q: f32| {
        let b = q.to_bits();
        if b >> 31 == 1 {
            !b
        } else {
            b | 0x8000_0000
        }
    };
    let unkey = |k: u32| f32::from_bits(if k >> 31 == 1 { k & 0x7fff_ffff } else { !k });
    let used_keys = |f: &mut dyn FnMut(u32)| -> Result<(), OutOfCoreError> {
        let path = scratch.vertices();
        let mut r = BufReader::with_capacity(1 << 20, File::open(&path).map_err(io_err(&path))?);
        let mut record = [0u8; WELDED];
        for g in 0..welded.count as u32 {
            r.read_exact(&mut record).map_err(io_err(&path))?;
            if used.get(g) {
                f(key(f32s::<7>(&record)[6]));
            }
        }
        Ok(())
    };
    let k = ((percent / 100.0) * (n - 1) as f64).floor() as usize;
    let k = k.min(n - 1);
    let mut counts = vec![0usize; 1 << 16];
    used_keys(&mut |key| counts[(key >> 16) as usize] += 1)?;
    let (mut bucket, mut below) = (0usize, 0usize);
    while below + counts[bucket] <= k {
        below += counts[bucket];
        bucket += 1;
    }
    let mut keys = Vec::with_capacity(counts[bucket]);
    drop(counts);
    used_keys(&mut |key| {
        if (key >> 16) as usize == bucket {
            keys.push(key);
        }
    })?;
    let (_, kth, _) = keys.select_nth_unstable(k - below);
    Ok(Some(unkey(*kth)))
}

/// The scratch folder, emptied when made and removed when dropped (whether the merge
/// succeeded or not) or by the signal handler ([`TemporaryFolder`]).
struct Scratch {
    root: PathBuf,
    _folder: TemporaryFolder,
}

impl Scratch {
    fn create(root: &Path) -> Result<Self, OutOfCoreError> {
        if root.exists() {
            std::fs::remove_dir_all(root).map_err(io_err(root))?;
        }
        Ok(Scratch {
            _folder: TemporaryFolder::create(root).map_err(io_err(root))?,
            root: root.to_path_buf(),
        })
    }
    /// The welded vertices, in id order.
    fn vertices(&self) -> PathBuf {
        self.root.join("vertices.bin")
    }
    /// The vertex map of tile `t`.
    fn map(&self, t: usize) -> PathBuf {
        self.root.join(format!("{t:06}.map"))
    }
    /// The output ranks of tile `t`'s faces ([`rank_faces`]).
    fn ranks(&self, t: usize) -> PathBuf {
        self.root.join(format!("{t:06}.rank"))
    }
    /// Tile `t`'s kept faces, rank and welded ids ([`KEPT_FACE`] bytes each).
    fn kept(&self, t: usize) -> PathBuf {
        self.root.join(format!("{t:06}.faces"))
    }
}

/// The output file and the bytes not yet written to it.
struct Output {
    file: AtomicFile,
    buf: Vec<u8>,
}

impl Output {
    /// Writes the buffer out once it is nearly a chunk.
    fn flush_full(&mut self) -> Result<(), OutOfCoreError> {
        if self.buf.len() > OUTPUT_CHUNK - 256 {
            self.file.write_all(&self.buf)?;
            self.buf.clear();
        }
        Ok(())
    }
}

/// What the k-way merge found.
struct Welded {
    /// Welded vertices.
    count: usize,
    /// Welded ids of the vertices without a normal from the field, ascending.
    unnormalled: Vec<u32>,
    /// The vertices found in more than one tile.
    seams: Used,
    /// Vertices, seams and mismatches.
    report: MergeReport,
}

/// The k-way merge state: a cursor, a head and a vertex map writer per tile, and the
/// heap of the heads' ids.
struct Heads {
    cursors: Vec<Cursor>,
    maps: Vec<MapWriter>,
    heads: Vec<Option<TileVertex>>,
    heap: BinaryHeap<Reverse<(VertexKey, usize)>>,
}

impl Heads {
    /// Tile `t`'s head is welded vertex `g`, a copy of `first`: records it in the
    /// tile's vertex map and moves to the tile's next vertex.
    fn advance(&mut self, t: usize, g: u32, first: &TileVertex) -> Result<(), OutOfCoreError> {
        self.maps[t].push(g, first)?;
        let v = self.cursors[t].next()?;
        if let Some(v) = &v {
            self.heap.push(Reverse((v.key, t)));
        }
        self.heads[t] = v;
        Ok(())
    }

    /// Takes the head of tile `t`.
    fn take(&mut self, t: usize) -> TileVertex {
        self.heads[t].take().expect("a head for each heap entry")
    }
}

/// Pass (1), the k-way merge: welded vertices in id order, ties in tile order (the
/// first tile's copy is kept, as in `merge_tiles`), and each tile's vertex map.
fn weld_vertices(
    tiles: &[PathBuf],
    scratch: &Scratch,
    per_tile: usize,
) -> Result<Welded, OutOfCoreError> {
    let chunk = (per_tile as u64 / TILE_VERTEX).max(16);
    let mut h = Heads {
        cursors: Vec::with_capacity(tiles.len()),
        maps: Vec::with_capacity(tiles.len()),
        heads: Vec::with_capacity(tiles.len()),
        heap: BinaryHeap::with_capacity(tiles.len()),
    };
    for (t, path) in tiles.iter().enumerate() {
        h.cursors.push(Cursor::open(path.clone(), chunk)?);
        h.maps.push(MapWriter::new(scratch.map(t), per_tile));
    }
    let welded_path = scratch.vertices();
    let wf = File::create(&welded_path).map_err(io_err(&welded_path))?;
    let mut welded = BufWriter::with_capacity(1 << 20, wf);
    for (t, c) in h.cursors.iter_mut().enumerate() {
        let v = c.next()?;
        if let Some(v) = &v {
            h.heap.push(Reverse((v.key, t)));
        }
        h.heads.push(v);
    }
    let mut report = MergeReport::default();
    let mut unnormalled: Vec<u32> = Vec::new();
    let mut seams: Vec<u32> = Vec::new();
    let mut count: u64 = 0;
    let mut record = Vec::with_capacity(WELDED);
    while let Some(Reverse((key, t0))) = h.heap.pop() {
        if count > i32::MAX as u64 {
            return Err(bad_tile(
                &tiles[t0],
                "more than 2^31 vertices: too many for one PLY",
            ));
        }
        let g = count as u32;
        count += 1;
        let first = h.take(t0);
        record.clear();
        push_f32s(&mut record, &first.p);
        push_f32s(&mut record, &first.n);
        push_f32s(&mut record, &[first.q]);
        record.extend_from_slice(&first.c.0);
        record.push(u8::from(first.f));
        welded.write_all(&record).map_err(io_err(&welded_path))?;
        if first.n == [0.0; 3] {
            unnormalled.push(g);
        }
        h.advance(t0, g, &first)?;
        let mut copies = 1;
        while let Some(&Reverse((k, t))) = h.heap.peek() {
            if k != key {
                break;
            }
            h.heap.pop();
            if h.take(t).bits() != first.bits() {
                report.mismatched += 1;
            }
            copies += 1;
            h.advance(t, g, &first)?;
        }
        if copies > 1 {
            report.seam_vertices += 1;
            seams.push(g);
        }
        if is_feature_key(key) {
            report.features += 1;
            report.seam_features += usize::from(copies > 1);
        }
    }
    welded
        .into_inner()
        .map_err(|e| e.into_error())
        .map_err(io_err(&welded_path))?;
    for m in &mut h.maps {
        m.flush()?;
    }
    report.vertices = count as usize;
    let mut seam_bits = Used::new(count as usize);
    for g in seams {
        seam_bits.set(g);
    }
    Ok(Welded {
        count: count as usize,
        unnormalled,
        seams: seam_bits,
        report,
    })
}

/// What the first face pass found.
struct FacePass {
    /// The quality trim, `None` without one.
    min_quality: Option<f32>,
    /// The normals of the vertices without one from the field, in the order of
    /// [`Welded::unnormalled`].
    filled: Vec<[f32; 3]>,
    /// The vertices kept triangles use, with the trim.
    used: Option<Used>,
    /// Vertices of the output.
    vertices: usize,
    /// Triangles of the output.
    faces: usize,
    /// Triangles of the tiles (before the trim).
    all_faces: usize,
    /// Kept triangles of each tile (in its face scratch file).
    kept: Vec<u64>,
    /// The manifold split.
    split: Split,
}

/// The manifold split of the streamed merge: the decisions of
/// [`crate::mesh::split_non_manifold`], vertex by vertex from the triangles around it.
/// A vertex in one tile only has all its triangles, and all those of its edges, in
/// that tile (a triangle of another tile on one of its edges would put it in that tile
/// too), so its fans are found with the tile's faces; the corners at seam vertices are
/// gathered over all tiles and their fans found at the end.
#[derive(Default)]
struct Split {
    /// Corners of kept triangles at seam vertices: (welded id, corner), the corner's id
    /// `3 * rank + slot` (the face's rank in the output order before the trim, which
    /// orders the corners as the output faces do).
    seam_corners: Vec<(u32, Corner)>,
    /// Vertices with more than one fan: (welded id, fans), sorted at the end.
    vertices: Vec<(u32, u32)>,
    /// Corners that move to a copy: (corner id, welded id, fan rank); after
    /// [`Self::finish`], sorted by corner id with the output index of the copy in
    /// place of the welded id.
    moved: Vec<(u64, u32, u32)>,
    /// The figures.
    counts: ManifoldSplit,
}

impl Split {
    /// The fans of each vertex of `corners` (sorted by vertex).
    fn add_fans(&mut self, corners: &[(u32, Corner)]) {
        let mut start = 0;
        let mut run: Vec<Corner> = Vec::new();
        while start < corners.len() {
            let g = corners[start].0;
            let mut end = start + 1;
            while end < corners.len() && corners[end].0 == g {
                end += 1;
            }
            run.clear();
            run.extend(corners[start..end].iter().map(|c| c.1));
            let (ranks, fans) = vertex_fans(&run);
            if fans > 1 {
                self.vertices.push((g, fans as u32));
                for (c, &r) in run.iter().zip(&ranks) {
                    if r > 0 {
                        self.moved.push((c.id, g, r));
                    }
                }
            }
            start = end;
        }
    }

    /// The seam vertices' fans, then the copies numbered from `first` (the vertices
    /// of the output before them) in the order of the vertex and the rank.
    fn finish(&mut self, first: usize) {
        let mut seam = std::mem::take(&mut self.seam_corners);
        crate::parallel::sort_unstable(&mut seam);
        self.add_fans(&seam);
        drop(seam);
        self.vertices.sort_unstable();
        let mut start = Vec::with_capacity(self.vertices.len());
        let mut next = first as u32;
        for &(_, fans) in &self.vertices {
            start.push(next);
            next += fans - 1;
        }
        for m in &mut self.moved {
            let i = self
                .vertices
                .binary_search_by_key(&m.1, |v| v.0)
                .unwrap_or_default();
            m.1 = start[i] + m.2 - 1;
        }
        self.moved.sort_unstable();
        self.counts = ManifoldSplit {
            vertices: self.vertices.len(),
            copies: (next as usize) - first,
        };
    }
}

impl FacePass {
    /// Pass (4), the faces, tile by tile: missing normals (before the trim, as in the
    /// in-core path; each triangle's part summed in the output order), the trim, the
    /// fans; each tile's kept faces, with their ranks and welded ids, to its face
    /// scratch file for pass (6).
    fn run(
        tiles: &[PathBuf],
        scratch: &Scratch,
        welded: &Welded,
        min_quality: Option<f32>,
        per_tile: usize,
    ) -> Result<FacePass, OutOfCoreError> {
        let unnormalled = &welded.unnormalled;
        // (vertex without a normal, face rank, the face's area normal).
        let mut parts: Vec<(u32, u64, [f64; 3])> = Vec::new();
        let mut pass = FacePass {
            min_quality,
            filled: Vec::new(),
            used: min_quality.map(|_| Used::new(welded.count)),
            vertices: welded.count,
            faces: 0,
            all_faces: 0,
            kept: Vec::with_capacity(tiles.len()),
            split: Split::default(),
        };
        let mut record = Vec::with_capacity(KEPT_FACE);
        let mut local: Vec<(u32, Corner)> = Vec::new();
        for (t, path) in tiles.iter().enumerate() {
            let (faces, map) = tile_faces(path, &scratch.map(t))?;
            let ranks = read_ranks(&scratch.ranks(t), faces.len())?;
            // Read once: the disk it takes is given back tile by tile.
            let _ = std::fs::remove_file(scratch.ranks(t));
            let mut kept = Appender::create(scratch.kept(t), per_tile)?;
            pass.all_faces += faces.len();
            local.clear();
            let mut tile_kept = 0u64;
            for (f, &rank) in faces.iter().zip(&ranks) {
                if !unnormalled.is_empty() {
                    let [a, b, c] = f.map(|i| map[i as usize].2);
                    let nr = cross(sub_widened(b, a), sub_widened(c, a));
                    for &i in f {
                        if let Ok(s) = unnormalled.binary_search(&map[i as usize].0) {
                            parts.push((s as u32, rank, nr));
                        }
                    }
                }
                if pass.keeps(f, &map) {
                    let g = f.map(|i| map[i as usize].0);
                    record.clear();
                    record.extend_from_slice(&rank.to_le_bytes());
                    for i in g {
                        record.extend_from_slice(&i.to_le_bytes());
                    }
                    kept.push(&record)?;
                    tile_kept += 1;
                    if g[0] != g[1] && g[1] != g[2] && g[0] != g[2] {
                        for k in 0..3 {
                            let c = Corner {
                                a: g[(k + 1) % 3],
                                b: g[(k + 2) % 3],
                                id: 3 * rank + k as u64,
                            };
                            if welded.seams.get(g[k]) {
                                pass.split.seam_corners.push((g[k], c));
                            } else {
                                local.push((g[k], c));
                            }
                        }
                    }
                    pass.faces += 1;
                    if let Some(u) = &mut pass.used {
                        for &i in f {
                            u.set(map[i as usize].0);
                        }
                    }
                }
            }
            kept.flush()?;
            pass.kept.push(tile_kept);
            crate::parallel::sort_unstable(&mut local);
            pass.split.add_fans(&local);
        }
        // Summed in the output order, as the in-core path sums them (a stable sort:
        // a triangle that uses the vertex twice adds twice, as there).
        parts.sort_by_key(|p| (p.0, p.1));
        let mut acc = vec![[0.0f64; 3]; unnormalled.len()];
        for (s, _, nr) in parts {
            for k in 0..3 {
                acc[s as usize][k] += nr[k];
            }
        }
        pass.filled = acc
            .into_iter()
            .map(|v| unit_f32(v).unwrap_or([0.0; 3]))
            .collect();
        if let Some(u) = &mut pass.used {
            pass.vertices = u.count();
        }
        // The welded ids order the corners as the output indices do (the trim's
        // renumbering keeps the order), so the fans rank as in the in-memory merge.
        pass.split.finish(pass.vertices);
        Ok(pass)
    }

    /// True when the triangle `t` (local indices into `map`) survives the trim.
    fn keeps(&self, t: &[u32; 3], map: &[MapEntry]) -> bool {
        self.min_quality
            .is_none_or(|q| t.iter().all(|&i| map[i as usize].1 >= q))
    }

    /// True when the trim drops welded vertex `g`.
    fn drops(&self, g: u32) -> bool {
        self.used.as_ref().is_some_and(|u| !u.get(g))
    }

    /// The output index of the kept welded vertex `g`.
    fn index(&self, g: u32) -> u32 {
        self.used.as_ref().map_or(g, |u| u.rank(g))
    }
}

/// Pass (5): the vertices, read back in order, with the filled normals, without the
/// trimmed ones, then the copies of the split ones; positions plus `origin` as f64
/// when there is one, the feature mark (as an f32) when `features`, the colour when
/// `colors`. Returns the vertices written (copies included) that no coloured sample
/// reaches (0 without `colors`).
fn write_vertices(
    out: &mut Output,
    scratch: &Scratch,
    welded: &Welded,
    faces: &FacePass,
    origin: Option<[f64; 3]>,
    (features, colors): (bool, bool),
) -> Result<usize, OutOfCoreError> {
    let mut uncoloured = 0;
    let welded_path = scratch.vertices();
    let rf = File::open(&welded_path).map_err(io_err(&welded_path))?;
    let mut reader = BufReader::with_capacity(1 << 20, rf);
    let mut record = [0u8; WELDED];
    let mut next_unnormalled = 0usize;
    // The copies of the split vertices, written after the others.
    let split = &faces.split.vertices;
    let mut next_split = 0usize;
    let mut copies: Vec<u8> = Vec::new();
    for g in 0..welded.count as u32 {
        reader
            .read_exact(&mut record)
            .map_err(io_err(&welded_path))?;
        let [x, y, z, nx, ny, nz, q] = f32s::<7>(&record);
        let color = ColorField(record[28..32].try_into().expect("4 bytes")).get();
        let mut normal = [nx, ny, nz];
        if welded.unnormalled.get(next_unnormalled) == Some(&g) {
            normal = faces.filled[next_unnormalled];
            next_unnormalled += 1;
        }
        if faces.drops(g) {
            continue;
        }
        let at = out.buf.len();
        match origin {
            Some(origin) => {
                for (a, v) in [x, y, z].into_iter().enumerate() {
                    out.buf
                        .extend_from_slice(&(f64::from(v) + origin[a]).to_le_bytes());
                }
            }
            None => push_f32s(&mut out.buf, &[x, y, z]),
        }
        push_f32s(&mut out.buf, &normal);
        push_f32s(&mut out.buf, &[q]);
        if features {
            push_f32s(&mut out.buf, &[if record[32] != 0 { 1.0 } else { 0.0 }]);
        }
        let mut copied = 1;
        if colors {
            out.buf.extend_from_slice(&color.unwrap_or(NO_COLOR));
        }
        if split.get(next_split).is_some_and(|s| s.0 == g) {
            let written = &out.buf[at..];
            copied = split[next_split].1 as usize;
            for _ in 1..copied {
                copies.extend_from_slice(written);
            }
            next_split += 1;
        }
        if colors && color.is_none() {
            uncoloured += copied;
        }
        out.flush_full()?;
    }
    out.buf.extend_from_slice(&copies);
    out.flush_full()?;
    Ok(uncoloured)
}

/// Pass (6): the kept faces in the output order (a k-way merge of the tiles' face
/// scratch files by rank, one chunk of each in memory), renumbered, the corners of the
/// split vertices' other fans on their copies.
fn write_faces(
    out: &mut Output,
    scratch: &Scratch,
    pass: &FacePass,
    per_tile: usize,
) -> Result<(), OutOfCoreError> {
    let moved = &pass.split.moved;
    let mut next_moved = 0usize;
    let chunk = (per_tile / KEPT_FACE) as u64;
    let mut cursors: Vec<FaceCursor> = Vec::with_capacity(pass.kept.len());
    let mut heads: Vec<[u32; 3]> = Vec::with_capacity(pass.kept.len());
    let mut heap = BinaryHeap::with_capacity(pass.kept.len());
    for (t, &n) in pass.kept.iter().enumerate() {
        let mut c = FaceCursor::open(scratch.kept(t), n, chunk);
        let head = c.next()?;
        if let Some((rank, _)) = head {
            heap.push(Reverse((rank, t)));
        }
        heads.push(head.map_or([0; 3], |h| h.1));
        cursors.push(c);
    }
    while let Some(Reverse((rank, t))) = heap.pop() {
        out.buf.push(3);
        for (k, g) in heads[t].into_iter().enumerate() {
            let corner = 3 * rank + k as u64;
            let mut id = pass.index(g);
            if moved.get(next_moved).is_some_and(|m| m.0 == corner) {
                id = moved[next_moved].1;
                next_moved += 1;
            }
            out.buf.extend_from_slice(&(id as i32).to_le_bytes());
        }
        out.flush_full()?;
        if let Some((rank, ids)) = cursors[t].next()? {
            heads[t] = ids;
            heap.push(Reverse((rank, t)));
        }
    }
    Ok(())
}
