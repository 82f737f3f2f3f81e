//! PLY reader, written by hand.
//!
//! Why not a crate: the PLY crates available parse every value into a dynamic
//! per-element property map (one allocation per row, far below disk speed), and reject
//! the non-standard header lines found in real Stanford scans (`bye`). This reader
//! reads the file in one bulk read, converts fixed-stride binary elements straight from
//! the byte buffer, parses ASCII numbers with `fast-float2`, checks every count against
//! the bytes actually present before allocating, and reports errors with the file and
//! the line or element row.

use std::path::Path;

use super::decode::{Ascii, Binary, Source};
use super::element::{read_element, ElementData};
use super::header::{Element, Encoding, Header, PropertyType};
use super::range_grid::{build_grid, read_grid_binary};
use crate::io::error::LoadError;
use crate::scan::Grid;

/// What a PLY file holds that rangefuse uses, in the file's own frame.
#[derive(Debug, Clone, Default)]
pub struct PlyData {
    /// `#P by 3` vertex positions (read as f64 whatever their stored type).
    pub points: Vec<[f64; 3]>,
    /// `#P by 3` normals when the file has `nx ny nz`.
    pub normals: Option<Vec<[f32; 3]>>,
    /// Per-vertex `confidence`, `quality`, `intensity` when present, each `#P` long.
    pub attributes: Vec<(String, Vec<f32>)>,
    /// `#F by 3` triangles (polygons fan-triangulated).
    pub faces: Vec<[u32; 3]>,
    /// The `range_grid` raster, when present.
    pub grid: Option<Grid>,
    /// Header lines that were not PLY and were skipped.
    pub unknown_header_lines: Vec<(usize, String)>,
    /// Number of polygons with fewer than 3 vertices that were skipped.
    pub degenerate_faces: usize,
    /// The scanner's centre of projection, from a VCG `camera` element's
    /// `view_px view_py view_pz` (see [`super::camera`]), in the file's frame.
    pub viewpoint: Option<[f64; 3]>,
}

/// Per-vertex scalar properties kept as attributes.
const ATTRIBUTES: [&str; 3] = ["confidence", "quality", "intensity"];

/// Reads a PLY file (one bulk read, then [`parse_ply`]).
pub fn read_ply(path: &Path) -> Result<PlyData, LoadError> {
    let bytes = std::fs::read(path).map_err(|source| LoadError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_ply(&bytes, path)
}

/// Parses PLY bytes; `path` only names the file in errors.
pub fn parse_ply(bytes: &[u8], path: &Path) -> Result<PlyData, LoadError> {
    parse_ply_with(bytes, path, &[])
}

/// Reads a PLY file keeping, besides `confidence`, `quality` and `intensity`, the
/// scalar vertex properties named in `extra` (those present) in
/// [`PlyData::attributes`] (for pictures of any attribute, such as the weights).
pub fn read_ply_with(path: &Path, extra: &[&str]) -> Result<PlyData, LoadError> {
    let bytes = std::fs::read(path).map_err(|source| LoadError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_ply_with(&bytes, path, extra)
}

/// [`parse_ply`] keeping the scalar vertex properties named in `extra` too.
pub fn parse_ply_with(bytes: &[u8], path: &Path, extra: &[&str]) -> Result<PlyData, LoadError> {
    let header = Header::parse(bytes, path)?;
    let body = &bytes[header.body_offset..];
    let mut src = match header.encoding {
        Encoding::Ascii => Source::Ascii(Ascii {
            b: body,
            pos: 0,
            line: header.lines + 1,
        }),
        Encoding::BinaryLittleEndian => Source::Binary(Binary {
            b: body,
            pos: 0,
            big: false,
        }),
        Encoding::BinaryBigEndian => Source::Binary(Binary {
            b: body,
            pos: 0,
            big: true,
        }),
    };
    let mut data = PlyData {
        unknown_header_lines: header.unknown_lines.clone(),
        ..Default::default()
    };
    let mut saw_vertex = false;
    let mut n_vertices = 0usize;
    for el in &header.elements {
        let min = el.min_row_bytes(header.encoding) as u64;
        let room = src.remaining() as u64 + 1;
        if el.count > 0 && el.count.saturating_mul(min) > room {
            return Err(LoadError::format(
                path,
                format!("header line {}", el.line),
                format!(
                    "element {} announces {} rows but only {} bytes of data follow (truncated file or wrong count)",
                    el.name, el.count, room - 1
                ),
            ));
        }
        let count = el.count as usize;
        match el.name.as_str() {
            "vertex" if !saw_vertex => {
                saw_vertex = true;
                n_vertices = count;
                read_vertices(&mut src, el, count, path, extra, &mut data)?;
            }
            "face" => {
                let li = el
                    .find("vertex_indices")
                    .or_else(|| el.find("vertex_index"));
                let lists = read_element(&mut src, el, count, &[], li, path)?;
                let Some(li) = li else { continue };
                check_integer_list(el, li, path)?;
                data.faces = triangulate(&lists, n_vertices, el, path, &mut data.degenerate_faces)?;
            }
            "range_grid" => {
                let li = el
                    .find("vertex_indices")
                    .or_else(|| el.find("vertex_index"));
                if let Some(g) = read_grid_binary(&mut src, &header, el, count, n_vertices, path)? {
                    data.grid = Some(g);
                    continue;
                }
                let lists = read_element(&mut src, el, count, &[], li, path)?;
                let Some(li) = li else { continue };
                check_integer_list(el, li, path)?;
                data.grid = Some(build_grid(&header, el, &lists, n_vertices, path)?);
            }
            "camera" => {
                data.viewpoint = read_camera(&mut src, el, count, path)?;
            }
            _ => {
                read_element(&mut src, el, count, &[], None, path)?;
            }
        }
    }
    if !saw_vertex {
        return Err(LoadError::format(path, "header", "no vertex element"));
    }
    Ok(data)
}

/// The centre of projection of a VCG `camera` element (its first row): `view_p`, when
/// present and finite and when the camera's axes, if given, are orthonormal (a
/// placeholder camera with zero axes is ignored).
fn read_camera(
    src: &mut Source,
    el: &Element,
    count: usize,
    path: &Path,
) -> Result<Option<[f64; 3]>, LoadError> {
    let names = super::camera::CAMERA_PROPERTIES;
    let found: Vec<Option<usize>> = names[..12]
        .iter()
        .map(|n| {
            el.find(n)
                .filter(|&i| matches!(el.properties[i].ty, PropertyType::Scalar(_)))
        })
        .collect();
    let wanted: Vec<usize> = found.iter().flatten().copied().collect();
    let cols = read_element(src, el, count, &wanted, None, path)?.cols;
    if count == 0 || found[..3].iter().any(|f| f.is_none()) {
        return Ok(None);
    }
    let value = |k: usize| -> Option<f64> {
        let slot = found[..k].iter().flatten().count();
        found[k].map(|_| cols[slot][0])
    };
    let p = [value(0), value(1), value(2)].map(|v| v.unwrap_or(f64::NAN));
    if !p.iter().all(|v| v.is_finite()) {
        return Ok(None);
    }
    if found[3..12].iter().all(|f| f.is_some()) {
        let axes: Vec<[f64; 3]> = (0..3)
            .map(|r| [0, 1, 2].map(|c| value(3 + 3 * r + c).unwrap_or(0.0)))
            .collect();
        for a in 0..3 {
            for b in 0..3 {
                let dot: f64 = (0..3).map(|k| axes[a][k] * axes[b][k]).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                if (dot - want).abs() > 1e-3 {
                    return Ok(None);
                }
            }
        }
    }
    Ok(Some(p))
}

fn check_integer_list(el: &Element, li: usize, path: &Path) -> Result<(), LoadError> {
    match el.properties[li].ty {
        PropertyType::List { item, .. } if item.is_integer() => Ok(()),
        _ => Err(LoadError::format(
            path,
            format!("header line {}", el.line),
            format!(
                "element {}: property {} must be a list of integers",
                el.name, el.properties[li].name
            ),
        )),
    }
}

fn read_vertices(
    src: &mut Source,
    el: &Element,
    count: usize,
    path: &Path,
    extra: &[&str],
    data: &mut PlyData,
) -> Result<(), LoadError> {
    let need = |name: &str| {
        el.find(name).ok_or_else(|| {
            LoadError::format(
                path,
                format!("header line {}", el.line),
                format!("element vertex has no property {name}"),
            )
        })
    };
    let xyz = [need("x")?, need("y")?, need("z")?];
    for &p in &xyz {
        if !matches!(el.properties[p].ty, PropertyType::Scalar(_)) {
            return Err(LoadError::format(
                path,
                format!("header line {}", el.line),
                format!("vertex property {} is a list", el.properties[p].name),
            ));
        }
    }
    let nrm = match (el.find("nx"), el.find("ny"), el.find("nz")) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let attrs: Vec<(usize, &str)> = ATTRIBUTES
        .iter()
        .chain(extra.iter().filter(|e| !ATTRIBUTES.contains(e)))
        .filter_map(|a| el.find(a).map(|i| (i, *a)))
        .filter(|(i, _)| matches!(el.properties[*i].ty, PropertyType::Scalar(_)))
        .collect();
    let mut wanted: Vec<usize> = xyz.to_vec();
    if let Some(n) = nrm {
        wanted.extend(n);
    }
    wanted.extend(attrs.iter().map(|a| a.0));
    let cols = read_element(src, el, count, &wanted, None, path)?.cols;
    data.points = (0..count)
        .map(|i| [cols[0][i], cols[1][i], cols[2][i]])
        .collect();
    let mut c = 3;
    if nrm.is_some() {
        data.normals = Some(
            (0..count)
                .map(|i| [cols[3][i] as f32, cols[4][i] as f32, cols[5][i] as f32])
                .collect(),
        );
        c = 6;
    }
    for (k, (_, name)) in attrs.iter().enumerate() {
        data.attributes.push((
            name.to_string(),
            cols[c + k].iter().map(|&v| v as f32).collect(),
        ));
    }
    Ok(())
}

fn triangulate(
    lists: &ElementData,
    n_vertices: usize,
    el: &Element,
    path: &Path,
    degenerate: &mut usize,
) -> Result<Vec<[u32; 3]>, LoadError> {
    let mut faces = Vec::with_capacity(lists.list_lens.len());
    let mut at = 0usize;
    for (row, &n) in lists.list_lens.iter().enumerate() {
        let poly = &lists.list_items[at..at + n as usize];
        at += n as usize;
        for &v in poly {
            if v < 0 || v as usize >= n_vertices {
                return Err(LoadError::format(
                    path,
                    format!("element {} row {row}", el.name),
                    format!("vertex index {v} out of range ({n_vertices} vertices)"),
                ));
            }
        }
        if poly.len() < 3 {
            *degenerate += 1;
            continue;
        }
        for k in 1..poly.len() - 1 {
            faces.push([poly[0] as u32, poly[k] as u32, poly[k + 1] as u32]);
        }
    }
    Ok(faces)
}
