//! A tile's vertices read in id order, a chunk at a time: the k-way merge holds one
//! chunk per tile, so its memory is bounded by the buffer budget, not by the tiles.

use std::path::PathBuf;

use crate::extract::VertexKey;
use crate::pipeline::out_of_core::error::bad_tile;
use crate::pipeline::out_of_core::tile_file::{read_vertices, TileLayout, TileVertex};
use crate::pipeline::OutOfCoreError;

/// Reads a tile's vertices in order, a chunk at a time (the file is opened per chunk,
/// so that thousands of tiles need no more than one descriptor at a time), and checks
/// that the ids ascend.
pub(super) struct Cursor {
    path: PathBuf,
    layout: TileLayout,
    chunk: u64,
    loaded: u64,
    buf: Vec<TileVertex>,
    at: usize,
    last: Option<VertexKey>,
}

impl Cursor {
    /// The tile mesh file `path`, read `chunk` vertices at a time.
    pub(super) fn open(path: PathBuf, chunk: u64) -> Result<Self, OutOfCoreError> {
        Ok(Cursor {
            layout: TileLayout::read(&path)?,
            path,
            chunk,
            loaded: 0,
            buf: Vec::new(),
            at: 0,
            last: None,
        })
    }

    /// The next vertex, `None` after the last.
    pub(super) fn next(&mut self) -> Result<Option<TileVertex>, OutOfCoreError> {
        if self.at == self.buf.len() {
            if self.loaded == self.layout.vertices {
                return Ok(None);
            }
            let n = self.chunk.min(self.layout.vertices - self.loaded);
            self.buf = read_vertices(&self.path, &self.layout, self.loaded, n)?;
            self.loaded += n;
            self.at = 0;
        }
        let v = self.buf[self.at];
        self.at += 1;
        if self.last.is_some_and(|k| k >= v.key) {
            return Err(bad_tile(&self.path, "vertex ids not sorted"));
        }
        self.last = Some(v.key);
        Ok(Some(v))
    }
}
