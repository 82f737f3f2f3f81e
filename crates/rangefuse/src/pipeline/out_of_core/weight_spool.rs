//! The plan's spool of per-range-map weights (`maps/NNNNNN.raw`): the weights pass
//! writes each range map's samples with their raw weights, because the final weights
//! need the median density measure of the whole set, known only once every range map
//! has been read. Each record: position, normal, geodesic weight, density measure,
//! confidence, as 9 little-endian f32, and the sample's colour field (4 bytes,
//! [`ColorField`]: RGB, or the raw intensity with `color intensity`).

use std::path::Path;

use super::error::io_err;
use super::le_bytes::{f32_at, f32s, push_f32s};
use super::tile_file::{read_all, ColorField};
use super::OutOfCoreError;

/// Bytes of one record.
const RECORD: usize = 40;

/// The spooled samples of one range map, as arrays.
#[derive(Debug, Clone, Default)]
pub(super) struct SpooledWeights {
    /// `#P by 3` positions.
    pub(super) points: Vec<[f32; 3]>,
    /// `#P by 3` normals.
    pub(super) normals: Vec<[f32; 3]>,
    /// `#P` geodesic weights.
    pub(super) geodesic: Vec<f32>,
    /// `#P` density measures (the sampling quality before normalisation).
    pub(super) density: Vec<f32>,
    /// `#P` confidence factors.
    pub(super) confidence: Vec<f32>,
    /// `#P` colour fields.
    pub(super) colors: Vec<ColorField>,
}

/// Writes the samples of `s` to `path`.
pub(super) fn write_spool(path: &Path, s: &SpooledWeights) -> Result<(), OutOfCoreError> {
    let mut buf = Vec::with_capacity(s.points.len() * RECORD);
    for k in 0..s.points.len() {
        push_f32s(&mut buf, &s.points[k]);
        push_f32s(&mut buf, &s.normals[k]);
        push_f32s(&mut buf, &[s.geodesic[k], s.density[k], s.confidence[k]]);
        buf.extend_from_slice(&s.colors[k].0);
    }
    std::fs::write(path, &buf).map_err(io_err(path))
}

/// Reads the spool `path`.
pub(super) fn read_spool(path: &Path) -> Result<SpooledWeights, OutOfCoreError> {
    let b = read_all(path)?;
    let n = b.len() / RECORD;
    let mut s = SpooledWeights {
        points: Vec::with_capacity(n),
        normals: Vec::with_capacity(n),
        geodesic: Vec::with_capacity(n),
        density: Vec::with_capacity(n),
        confidence: Vec::with_capacity(n),
        colors: Vec::with_capacity(n),
    };
    for rec in b.chunks_exact(RECORD) {
        s.points.push(f32s(rec));
        s.normals.push(f32s(&rec[12..]));
        s.geodesic.push(f32_at(rec, 6));
        s.density.push(f32_at(rec, 7));
        s.confidence.push(f32_at(rec, 8));
        s.colors
            .push(ColorField(rec[36..40].try_into().expect("4 bytes")));
    }
    Ok(s)
}
