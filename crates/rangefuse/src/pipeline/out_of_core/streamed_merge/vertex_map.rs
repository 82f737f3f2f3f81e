//! A tile's vertex map, the scratch file that links the k-way merge (pass 1, which
//! writes it) to the face passes (which read it): for each vertex of the tile, in the
//! tile's order, its welded id, quality and position (20 bytes, little endian), so
//! that a face pass needs only the tile's faces and this file.

use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::pipeline::out_of_core::error::{bad_tile, io_err};
use crate::pipeline::out_of_core::le_bytes::{f32_at, f32s, push_f32s, u32_at};
use crate::pipeline::out_of_core::tile_file::{read_faces, TileVertex};
use crate::pipeline::OutOfCoreError;

/// Bytes of one entry of a tile's vertex map: welded id, quality, position.
const MAP: usize = 20;

/// One entry of a tile's vertex map: welded id, quality, position.
pub(super) type MapEntry = (u32, f32, [f32; 3]);

/// A tile's vertex map being written: its entries are made in the tile's vertex order.
pub(super) struct MapWriter {
    path: PathBuf,
    buf: Vec<u8>,
    flush_at: usize,
}

impl MapWriter {
    /// The map `path`, appended to whenever `flush_at` bytes are buffered.
    pub(super) fn new(path: PathBuf, flush_at: usize) -> Self {
        MapWriter {
            path,
            buf: Vec::new(),
            flush_at,
        }
    }

    /// The next vertex of the tile, `w`, is welded vertex `g`.
    pub(super) fn push(&mut self, g: u32, w: &TileVertex) -> Result<(), OutOfCoreError> {
        self.buf.extend_from_slice(&g.to_le_bytes());
        push_f32s(&mut self.buf, &[w.q]);
        push_f32s(&mut self.buf, &w.p);
        if self.buf.len() >= self.flush_at {
            self.flush()?;
        }
        Ok(())
    }

    /// Appends the buffered entries to the file.
    pub(super) fn flush(&mut self) -> Result<(), OutOfCoreError> {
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

/// A tile's faces (local indices, from the tile mesh file `path`) and its vertex map
/// (`map_path`).
pub(super) fn tile_faces(
    path: &Path,
    map_path: &Path,
) -> Result<(Vec<[u32; 3]>, Vec<MapEntry>), OutOfCoreError> {
    let (layout, faces) = read_faces(path)?;
    let nv = layout.vertices;
    let m = if nv == 0 {
        Vec::new()
    } else {
        std::fs::read(map_path).map_err(io_err(map_path))?
    };
    if m.len() as u64 != nv * MAP as u64 {
        return Err(bad_tile(map_path, "vertex map does not match its tile"));
    }
    let map = m
        .chunks_exact(MAP)
        .map(|e| (u32_at(e, 0), f32_at(e, 1), f32s(&e[8..])))
        .collect();
    Ok((faces, map))
}
