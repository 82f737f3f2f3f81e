//! The triangles' order of the streamed merge: the in-core order (docs/design.md
//! section 7.1), in which the triangles follow the sorted cells. Each tile's faces
//! ascend by cell and each cell is one tile's, so a k-way merge over the tiles' face
//! cells, one chunk of each tile in memory, gives every face its place in the output,
//! its rank ([`rank_faces`], written per tile next to its faces); the face pass keys
//! the split's corners and the filled normals' sums by rank, and the last pass merges
//! the tiles' kept faces by rank ([`FaceCursor`]).

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::pipeline::out_of_core::error::{bad_tile, io_err};
use crate::pipeline::out_of_core::le_bytes::{u32_at, u64_at};
use crate::pipeline::out_of_core::tile_file::{read_face_cells, TileLayout};
use crate::pipeline::OutOfCoreError;

/// Bytes of a kept face in a tile's face scratch file: its rank (u64) and its welded
/// vertex ids (3 u32).
pub(super) const KEPT_FACE: usize = 8 + 12;

/// A scratch file written in order, a buffer at a time.
pub(super) struct Appender {
    path: PathBuf,
    buf: Vec<u8>,
    flush_at: usize,
}

impl Appender {
    /// The file `path` (created empty), appended to whenever `flush_at` bytes are
    /// buffered.
    pub(super) fn create(path: PathBuf, flush_at: usize) -> Result<Self, OutOfCoreError> {
        File::create(&path).map_err(io_err(&path))?;
        Ok(Appender {
            path,
            buf: Vec::new(),
            flush_at,
        })
    }

    /// Appends `bytes`.
    pub(super) fn push(&mut self, bytes: &[u8]) -> Result<(), OutOfCoreError> {
        self.buf.extend_from_slice(bytes);
        if self.buf.len() >= self.flush_at {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes the buffered bytes to the file.
    pub(super) fn flush(&mut self) -> Result<(), OutOfCoreError> {
        if self.buf.is_empty() {
            return Ok(());
        }
        let mut f = OpenOptions::new()
            .append(true)
            .open(&self.path)
            .map_err(io_err(&self.path))?;
        f.write_all(&self.buf).map_err(io_err(&self.path))?;
        self.buf.clear();
        Ok(())
    }
}

/// A tile's face cells read in order, a chunk at a time (the file opened per chunk),
/// checking that they ascend.
struct CellCursor {
    path: PathBuf,
    layout: TileLayout,
    chunk: u64,
    loaded: u64,
    buf: Vec<[i32; 3]>,
    at: usize,
    last: Option<[i32; 3]>,
}

impl CellCursor {
    fn open(path: PathBuf, chunk: u64) -> Result<Self, OutOfCoreError> {
        Ok(CellCursor {
            layout: TileLayout::read(&path)?,
            path,
            chunk,
            loaded: 0,
            buf: Vec::new(),
            at: 0,
            last: None,
        })
    }

    fn next(&mut self) -> Result<Option<[i32; 3]>, OutOfCoreError> {
        if self.at == self.buf.len() {
            if self.loaded == self.layout.faces {
                return Ok(None);
            }
            let n = self.chunk.min(self.layout.faces - self.loaded);
            self.buf = read_face_cells(&self.path, &self.layout, self.loaded, n)?;
            self.loaded += n;
            self.at = 0;
        }
        let c = self.buf[self.at];
        self.at += 1;
        if self.last.is_some_and(|l| l > c) {
            return Err(bad_tile(&self.path, "face cells not sorted"));
        }
        self.last = Some(c);
        Ok(Some(c))
    }
}

/// Writes, for each tile of `tiles`, the output rank of each of its faces (u64, in
/// the tile's face order) to `ranks(t)`: the faces of all tiles sorted by cell, ties
/// in tile order, then in each tile's order (the order of
/// [`crate::pipeline::merge_tiles`]). Returns the faces. Memory: a chunk of cells and
/// a write buffer per tile, `per_tile` bytes together.
pub(super) fn rank_faces(
    tiles: &[PathBuf],
    ranks: impl Fn(usize) -> PathBuf,
    per_tile: usize,
) -> Result<u64, OutOfCoreError> {
    let chunk = (per_tile as u64 / 2 / 12).max(16);
    let mut cursors = Vec::with_capacity(tiles.len());
    let mut writers = Vec::with_capacity(tiles.len());
    let mut heap = BinaryHeap::with_capacity(tiles.len());
    for (t, path) in tiles.iter().enumerate() {
        let mut c = CellCursor::open(path.clone(), chunk)?;
        if let Some(cell) = c.next()? {
            heap.push(Reverse((cell, t)));
        }
        cursors.push(c);
        writers.push(Appender::create(ranks(t), per_tile / 2)?);
    }
    let mut rank = 0u64;
    while let Some(Reverse((_, t))) = heap.pop() {
        writers[t].push(&rank.to_le_bytes())?;
        rank += 1;
        if let Some(cell) = cursors[t].next()? {
            heap.push(Reverse((cell, t)));
        }
    }
    for w in &mut writers {
        w.flush()?;
    }
    Ok(rank)
}

/// The ranks of the `faces` faces of a tile, from its rank file `path`.
pub(super) fn read_ranks(path: &Path, faces: usize) -> Result<Vec<u64>, OutOfCoreError> {
    let b = std::fs::read(path).map_err(io_err(path))?;
    if b.len() != 8 * faces {
        return Err(bad_tile(path, "face ranks do not match their tile"));
    }
    Ok((0..faces).map(|i| u64_at(&b, i)).collect())
}

/// A tile's kept faces (rank, welded ids) read back in order from its face scratch
/// file, a chunk at a time (the file opened per chunk).
pub(super) struct FaceCursor {
    path: PathBuf,
    count: u64,
    chunk: u64,
    loaded: u64,
    buf: Vec<u8>,
    at: usize,
}

impl FaceCursor {
    /// The `count` kept faces of the scratch file `path`, read `chunk` at a time.
    pub(super) fn open(path: PathBuf, count: u64, chunk: u64) -> Self {
        FaceCursor {
            path,
            count,
            chunk: chunk.max(1),
            loaded: 0,
            buf: Vec::new(),
            at: 0,
        }
    }

    /// The next kept face, `None` after the last.
    pub(super) fn next(&mut self) -> Result<Option<(u64, [u32; 3])>, OutOfCoreError> {
        if self.at == self.buf.len() {
            if self.loaded == self.count {
                return Ok(None);
            }
            let n = self.chunk.min(self.count - self.loaded);
            self.buf = vec![0u8; n as usize * KEPT_FACE];
            let mut f = File::open(&self.path).map_err(io_err(&self.path))?;
            f.seek(SeekFrom::Start(self.loaded * KEPT_FACE as u64))
                .and_then(|_| f.read_exact(&mut self.buf))
                .map_err(io_err(&self.path))?;
            self.loaded += n;
            self.at = 0;
        }
        let r = &self.buf[self.at..self.at + KEPT_FACE];
        self.at += KEPT_FACE;
        let ids = [0, 1, 2].map(|k| u32_at(&r[8..], k));
        Ok(Some((u64_at(r, 0), ids)))
    }
}
