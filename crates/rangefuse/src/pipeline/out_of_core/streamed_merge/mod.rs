//! The final pass of the out-of-core path: welds the tiles' meshes by global lattice
//! edge id and writes one binary PLY without holding the mesh in memory. The bytes are
//! those [`crate::pipeline::merge_tiles`] followed by [`crate::io::ply::write_mesh`]
//! would write (tested), so the out-of-core output equals the in-core one.
//!
//! Why it streams: a tile's vertices are sorted by id, so one k-way merge over the
//! tiles' files visits the welded vertices in id order, the order of the in-core mesh;
//! only a tile's seam vertices meet copies from other tiles, and they meet them there.
//! A tile's faces are sorted by cell and every cell is one tile's, so a k-way merge by
//! cell gives the faces in the in-core order ([`face_order`]). The passes, with the
//! mesh's data on disk in between (`scratch`, removed at the end):
//! 1. the k-way merge writes the welded vertices (32 bytes each) in order, and for each
//!    tile the welded id, position and quality of each of its vertices (20 bytes each,
//!    [`vertex_map`]);
//! 2. with the percentile trim, its threshold (a face pass marking the vertices used,
//!    two passes over the welded vertices);
//! 3. the k-way merge of the tiles' face cells: each face's output rank (8 bytes, per
//!    tile);
//! 4. the faces, tile by tile: the normals of the vertices the field gave none (the
//!    area-weighted sum of their triangles' normals, added in the output order, by
//!    rank), the quality trim, the counts, and the fans of the kept triangles around
//!    each vertex for the manifold split ([`crate::mesh::split_non_manifold`], corners
//!    ordered by rank): within the tile for a vertex of one tile, over all tiles, at the
//!    end, for a seam vertex; each tile's kept faces (rank and welded ids, 20 bytes) to
//!    its face scratch file;
//! 5. the header (the counts are known now) and the vertices, read back in order, then
//!    the copies of the split vertices;
//! 6. the kept faces in the output order (the k-way merge of the face scratch files by
//!    rank), renumbered ([`used`]), the corners of a split vertex's other fans on its
//!    copies.
//!
//! Memory: one tile's faces, ranks and vertex map, a read buffer per tile, one bit per
//! welded vertex for the seams and another when triangles are trimmed by quality (the
//! renumbering), 24 bytes per triangle corner at a seam vertex, 32 bytes per triangle
//! at a vertex without a normal from the field (rare) and per corner moved by the split
//! (rare).

mod face_order;
pub mod merge_streamed;
mod ply_header;
mod used;
mod vertex_cursor;
mod vertex_map;

pub use merge_streamed::merge_streamed;

#[cfg(test)]
mod tests;
