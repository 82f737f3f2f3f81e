//! The PLY format: header, reader, writer.

pub mod camera;
mod decode;
mod element;
pub mod header;
mod range_grid;
pub mod read;
pub mod write;

pub use camera::PlyCamera;
pub use header::{Encoding, Header};
pub use read::{parse_ply, parse_ply_with, read_ply, read_ply_with, PlyData};
pub use write::{write_mesh, write_ply, write_points, PlyOutput, Positions};
