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
use super::header::{Element, Encoding, Header, PropertyType, Scalar};
use super::range_grid::{build_grid, read_grid_binary};
use crate::io::color::{Channel, Quantizer};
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
    /// `#P` RGB colours (8 bits a channel) when the vertices have all three of
    /// `red green blue` (or `r g b`, `diffuse_red diffuse_green diffuse_blue`): see
    /// [`COLOR_NAMES`] for how each type is scaled.
    pub colors: Option<Vec<[u8; 3]>>,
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
    /// Problems of the vertex colours that did not stop the reading (values out of
    /// their type's range, an incomplete set of channels), one line each, naming the
    /// file.
    pub warnings: Vec<String>,
}

/// Per-vertex scalar properties kept as attributes.
const ATTRIBUTES: [&str; 3] = ["confidence", "quality", "intensity"];

/// The vertex colour properties recognised, each set red, green, blue: the usual
/// spelling (Stanford, VCG / MeshLab, Open3D, CloudCompare), the short one some
/// exporters write, and the material spelling of older tools. The first set present
/// in full is read. A channel's type gives its range: `uchar` (the usual) and the
/// other integer types 0..255 except `ushort`, 0..65535; `float` and `double` 0..1.
/// Values outside the range are clamped, with a warning. Alpha is not read.
pub const COLOR_NAMES: [[&str; 3]; 3] = [
    ["red", "green", "blue"],
    ["r", "g", "b"],
    ["diffuse_red", "diffuse_green", "diffuse_blue"],
];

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
    let rgb = color_properties(el, path, &mut data.warnings);
    let mut wanted: Vec<usize> = xyz.to_vec();
    if let Some(n) = nrm {
        wanted.extend(n);
    }
    wanted.extend(attrs.iter().map(|a| a.0));
    if let Some((p, _)) = rgb {
        wanted.extend(p);
    }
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
    c += attrs.len();
    if let Some((_, mut q)) = rgb {
        let (r, g, b) = (&cols[c], &cols[c + 1], &cols[c + 2]);
        data.colors = Some((0..count).map(|i| q.rgb(i, [r[i], g[i], b[i]])).collect());
        data.warnings
            .extend(q.warning(path, |i| format!("element vertex row {i}")));
    }
    Ok(())
}

/// The vertex colour properties of `el` (the first set of [`COLOR_NAMES`] present in
/// full, scalars) and the quantizer of their types; `None`, with a warning when only
/// some channels are there or one is a list.
fn color_properties(
    el: &Element,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Option<([usize; 3], Quantizer)> {
    for names in COLOR_NAMES {
        let found = names.map(|n| el.find(n));
        let present: Vec<&str> = (0..3)
            .filter(|&k| found[k].is_some())
            .map(|k| names[k])
            .collect();
        if present.is_empty() {
            continue;
        }
        let why = if present.len() < 3 {
            format!(
                "has {} but not all of {}",
                present.join(" "),
                names.join(" ")
            )
        } else {
            let p = found.map(|f| f.unwrap_or(0));
            let types = p.map(|i| el.properties[i].ty);
            match types {
                [PropertyType::Scalar(r), PropertyType::Scalar(g), PropertyType::Scalar(b)] => {
                    return Some((p, Quantizer::new([r, g, b].map(channel_of))));
                }
                _ => format!("{} is a list", names.join(" / ")),
            }
        };
        warnings.push(format!(
            "{}: header line {}: element vertex {why}; colours not read",
            path.display(),
            el.line
        ));
        return None;
    }
    None
}

/// The range of a colour channel stored as `s` (see [`COLOR_NAMES`]).
fn channel_of(s: Scalar) -> Channel {
    match s {
        Scalar::U16 => Channel::WORD,
        Scalar::F32 | Scalar::F64 => Channel::UNIT,
        _ => Channel::BYTE,
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::ply::write::{write_ply, PlyOutput, Positions};

    fn ascii(props: &str, rows: &[&str]) -> Result<PlyData, LoadError> {
        let mut text = format!(
            "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n{props}end_header\n",
            rows.len()
        );
        for r in rows {
            text.push_str(r);
            text.push('\n');
        }
        parse_ply(text.as_bytes(), Path::new("c.ply"))
    }

    #[test]
    fn uchar_colours_and_their_aliases_read_exactly() {
        let rgb =
            "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
        let d = ascii(rgb, &["0 0 0 255 0 7 9", "1 0 0 12 128 254 0"]).unwrap();
        assert_eq!(d.colors.unwrap(), [[255, 0, 7], [12, 128, 254]]);
        assert!(d.warnings.is_empty());
        let short = "property uchar r\nproperty uchar g\nproperty uchar b\n";
        let d = ascii(short, &["0 0 0 1 2 3"]).unwrap();
        assert_eq!(d.colors.unwrap(), [[1, 2, 3]]);
        let diffuse =
            "property uchar diffuse_red\nproperty uchar diffuse_green\nproperty uchar diffuse_blue\n";
        let d = ascii(diffuse, &["0 0 0 40 50 60"]).unwrap();
        assert_eq!(d.colors.unwrap(), [[40, 50, 60]]);
        let d = ascii("", &["0 0 0"]).unwrap();
        assert!(d.colors.is_none() && d.warnings.is_empty());
    }

    #[test]
    fn wider_channels_are_scaled_to_8_bits() {
        let ushort = "property ushort red\nproperty ushort green\nproperty ushort blue\n";
        let d = ascii(ushort, &["0 0 0 65535 0 25700", "0 0 0 128 129 257"]).unwrap();
        assert_eq!(d.colors.unwrap(), [[255, 0, 100], [0, 1, 1]]);
        let float = "property float red\nproperty float green\nproperty float blue\n";
        let d = ascii(float, &["0 0 0 1 0 0.5", "0 0 0 0.2 0.998 0.001"]).unwrap();
        assert_eq!(d.colors.unwrap(), [[255, 0, 128], [51, 254, 0]]);
        let double = "property double red\nproperty double green\nproperty double blue\n";
        let d = ascii(double, &["0 0 0 0.25 0.75 1"]).unwrap();
        assert_eq!(d.colors.unwrap(), [[64, 191, 255]]);
        let int = "property int red\nproperty int green\nproperty int blue\n";
        let d = ascii(int, &["0 0 0 3 200 255"]).unwrap();
        assert_eq!(d.colors.unwrap(), [[3, 200, 255]]);
    }

    #[test]
    fn binary_colours_round_trip_through_the_writer() {
        let dir = tempfile::tempdir().unwrap();
        let pts: Vec<[f32; 3]> = (0..300).map(|i| [i as f32, 0.0, 1.0]).collect();
        let colors: Vec<[u8; 3]> = (0..300)
            .map(|i| [(i % 256) as u8, (i * 7 % 256) as u8, 255 - (i % 256) as u8])
            .collect();
        let mut out = PlyOutput::points(Positions::F32(&pts));
        out.colors = Some(&colors);
        for enc in [
            Encoding::BinaryLittleEndian,
            Encoding::BinaryBigEndian,
            Encoding::Ascii,
        ] {
            let p = dir.path().join(format!("{}.ply", enc.keyword()));
            write_ply(&p, &out, enc).unwrap();
            let d = read_ply(&p).unwrap();
            assert_eq!(d.colors.as_deref(), Some(&colors[..]), "{enc:?}");
        }
    }

    #[test]
    fn bad_colour_values_and_partial_channels_are_warnings() {
        let float = "property float red\nproperty float green\nproperty float blue\n";
        let d = ascii(float, &["0 0 0 0 0 0", "0 0 0 1.5 nan -2"]).unwrap();
        assert_eq!(d.colors.unwrap(), [[0, 0, 0], [255, 0, 0]]);
        assert_eq!(
            d.warnings,
            ["c.ply: element vertex row 1: 3 colour value(s) NaN or outside their range, clamped (first: red 1.5, range 0..1)"]
        );
        let uchar_as_int = "property int red\nproperty int green\nproperty int blue\n";
        let d = ascii(uchar_as_int, &["0 0 0 300 0 0"]).unwrap();
        assert_eq!(d.colors.unwrap(), [[255, 0, 0]]);
        assert_eq!(d.warnings.len(), 1);
        let partial = "property uchar red\nproperty uchar green\n";
        let d = ascii(partial, &["0 0 0 1 2"]).unwrap();
        assert!(d.colors.is_none());
        assert_eq!(
            d.warnings,
            ["c.ply: header line 3: element vertex has red green but not all of red green blue; colours not read"]
        );
        let list = "property uchar red\nproperty uchar green\nproperty list uchar uchar blue\n";
        let d = ascii(list, &["0 0 0 1 2 1 3"]).unwrap();
        assert!(d.colors.is_none());
        assert!(d.warnings[0].ends_with("red / green / blue is a list; colours not read"));
    }
}
