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

use super::header::{Element, Encoding, Header, PropertyType, Scalar};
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

/// Values read from one element: wanted scalar columns, and one wanted list property.
#[derive(Default)]
struct ElementData {
    cols: Vec<Vec<f64>>,
    list_lens: Vec<u32>,
    list_items: Vec<i64>,
}

fn read_element(
    src: &mut Source,
    el: &Element,
    count: usize,
    wanted: &[usize],
    list: Option<usize>,
    path: &Path,
) -> Result<ElementData, LoadError> {
    let mut slot = vec![usize::MAX; el.properties.len()];
    for (c, &p) in wanted.iter().enumerate() {
        slot[p] = c;
    }
    let mut out = ElementData {
        cols: vec![Vec::with_capacity(count); wanted.len()],
        ..Default::default()
    };
    if list.is_some() {
        out.list_lens.reserve(count);
    }
    // Fast path: an element that is one list of integers (faces, range_grid).
    if let ([prop], Some(0)) = (el.properties.as_slice(), list) {
        if let PropertyType::List { count: ct, item } = prop.ty {
            if item.is_integer() {
                read_index_lists(src, el, count, ct, item, path, &mut out)?;
                return Ok(out);
            }
        }
    }
    // Fast path: fixed-stride binary rows converted straight from the buffer.
    if let (Source::Binary(b), Some(stride)) = (&mut *src, el.fixed_stride()) {
        let need = count.saturating_mul(stride);
        if b.b.len() - b.pos < need {
            let rows = (b.b.len() - b.pos) / stride.max(1);
            return Err(LoadError::format(
                path,
                format!("element {} row {}", el.name, rows),
                format!("file ends after {rows} of {count} rows (truncated)"),
            ));
        }
        let mut offsets = Vec::new();
        let mut off = 0;
        for (pi, p) in el.properties.iter().enumerate() {
            if let PropertyType::Scalar(s) = p.ty {
                if slot[pi] != usize::MAX {
                    offsets.push((slot[pi], off, s));
                }
                off += s.size();
            }
        }
        let rows = &b.b[b.pos..b.pos + need];
        for &(c, o, s) in &offsets {
            let col = &mut out.cols[c];
            if b.big {
                col.extend(
                    rows.chunks_exact(stride.max(1))
                        .map(|r| scalar_be(&r[o..], s)),
                );
            } else {
                col.extend(
                    rows.chunks_exact(stride.max(1))
                        .map(|r| scalar_le(&r[o..], s)),
                );
            }
        }
        b.pos += need;
        return Ok(out);
    }
    for row in 0..count {
        for (pi, p) in el.properties.iter().enumerate() {
            let at = |src: &Source, msg: String| {
                LoadError::format(
                    path,
                    format!("{}element {} row {}", src.where_prefix(), el.name, row),
                    msg,
                )
            };
            match p.ty {
                PropertyType::Scalar(s) => {
                    let v = src.scalar(s).map_err(|m| at(src, m))?;
                    if slot[pi] != usize::MAX {
                        out.cols[slot[pi]].push(v);
                    }
                }
                PropertyType::List { count: ct, item } => {
                    let n = src.scalar(ct).map_err(|m| at(src, m))?;
                    if n < 0.0 || n.fract() != 0.0 {
                        return Err(at(src, format!("list {} has invalid length {n}", p.name)));
                    }
                    let n = n as usize;
                    let min = if src.is_ascii() { 2 } else { item.size() };
                    if n.saturating_mul(min) > src.remaining() + 1 {
                        return Err(at(
                            src,
                            format!("list {} claims {n} items, more than the file holds", p.name),
                        ));
                    }
                    let keep = list == Some(pi);
                    if keep {
                        out.list_lens.push(n as u32);
                    }
                    for _ in 0..n {
                        let v = src.scalar(item).map_err(|m| at(src, m))?;
                        if keep {
                            if v.fract() != 0.0 || v.abs() > i64::MAX as f64 {
                                return Err(at(
                                    src,
                                    format!("list {} has non-integer item {v}", p.name),
                                ));
                            }
                            out.list_items.push(v as i64);
                        }
                    }
                }
            }
        }
    }
    Ok(out)
}

/// Reads `count` rows of one integer list property into `out.list_lens` / `list_items`,
/// without the per-value dispatch of the general path.
fn read_index_lists(
    src: &mut Source,
    el: &Element,
    count: usize,
    ct: Scalar,
    item: Scalar,
    path: &Path,
    out: &mut ElementData,
) -> Result<(), LoadError> {
    let name = &el.properties[0].name;
    match src {
        Source::Binary(b) => {
            let read = |bytes: &[u8], s: Scalar| {
                if b.big {
                    scalar_be(bytes, s)
                } else {
                    scalar_le(bytes, s)
                }
            };
            let (cs, is) = (ct.size(), item.size());
            let mut pos = b.pos;
            for row in 0..count {
                let at = |pos: usize, msg: String| {
                    LoadError::format(
                        path,
                        format!("byte {pos}, element {} row {row}", el.name),
                        msg,
                    )
                };
                if b.b.len() - pos < cs {
                    return Err(at(pos, "file ends early (truncated, or the header announces more rows than there are)".into()));
                }
                let n = read(&b.b[pos..], ct);
                if n < 0.0 {
                    return Err(at(pos, format!("list {name} has invalid length {n}")));
                }
                let n = n as usize;
                pos += cs;
                if (b.b.len() - pos) / is < n {
                    return Err(at(
                        pos,
                        format!("list {name} claims {n} items, more than the file holds"),
                    ));
                }
                out.list_lens.push(n as u32);
                for m in 0..n {
                    out.list_items.push(read(&b.b[pos + m * is..], item) as i64);
                }
                pos += n * is;
            }
            b.pos = pos;
        }
        Source::Ascii(a) => {
            for row in 0..count {
                let at = |a: &Ascii, msg: String| {
                    LoadError::format(
                        path,
                        format!("line {}, element {} row {row}", a.line, el.name),
                        msg,
                    )
                };
                let n = a.integer().map_err(|m| at(a, m))?;
                if n < 0 || n as usize > (a.b.len() - a.pos) / 2 + 1 {
                    return Err(at(
                        a,
                        format!("list {name} claims {n} items, more than the file holds"),
                    ));
                }
                out.list_lens.push(n as u32);
                for _ in 0..n {
                    let v = a.integer().map_err(|m| at(a, m))?;
                    out.list_items.push(v);
                }
            }
        }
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

/// The common `range_grid` layouts (one list of integers; in binary `list uchar
/// int|uint`) decoded straight into grid cells; `None` when the element has another
/// layout (then the general path reads it). Same checks and messages as [`build_grid`].
fn read_grid_binary(
    src: &mut Source,
    header: &Header,
    el: &Element,
    count: usize,
    n_vertices: usize,
    path: &Path,
) -> Result<Option<Grid>, LoadError> {
    let [prop] = el.properties.as_slice() else {
        return Ok(None);
    };
    if let Source::Ascii(a) = src {
        let PropertyType::List { item, .. } = prop.ty else {
            return Ok(None);
        };
        if !item.is_integer() || (prop.name != "vertex_indices" && prop.name != "vertex_index") {
            return Ok(None);
        }
        let empty = ElementData {
            list_lens: vec![0; count],
            ..Default::default()
        };
        let mut grid = build_grid(header, el, &empty, n_vertices, path)?;
        for (row, cell) in grid.cells.iter_mut().enumerate() {
            let at = |a: &Ascii, msg: String| {
                LoadError::format(
                    path,
                    format!("line {}, element range_grid row {row}", a.line),
                    msg,
                )
            };
            match a.integer().map_err(|m| at(a, m))? {
                0 => {}
                1 => {
                    let v = a.integer().map_err(|m| at(a, m))?;
                    if v < 0 || v as usize >= n_vertices {
                        return Err(LoadError::format(
                            path,
                            format!("element range_grid row {row}"),
                            format!("vertex index {v} out of range ({n_vertices} vertices)"),
                        ));
                    }
                    *cell = v as u32;
                }
                n if n < 0 => {
                    return Err(at(a, format!("list {} has invalid length {n}", prop.name)))
                }
                n => {
                    return Err(LoadError::format(
                        path,
                        format!("element range_grid row {row}"),
                        format!("cell lists {n} vertices, expected 0 or 1"),
                    ))
                }
            }
        }
        return Ok(Some(grid));
    }
    let Source::Binary(b) = src else {
        return Ok(None);
    };
    let PropertyType::List {
        count: Scalar::U8,
        item: item @ (Scalar::I32 | Scalar::U32),
    } = prop.ty
    else {
        return Ok(None);
    };
    if prop.name != "vertex_indices" && prop.name != "vertex_index" {
        return Ok(None);
    }
    // Dimensions first, exactly as the general path checks them.
    let empty = ElementData {
        list_lens: vec![0; count],
        ..Default::default()
    };
    let mut grid = build_grid(header, el, &empty, n_vertices, path)?;
    let bytes = b.b;
    let mut pos = b.pos;
    for (row, cell) in grid.cells.iter_mut().enumerate() {
        let at = |pos: usize, msg: String| {
            LoadError::format(
                path,
                format!("byte {pos}, element range_grid row {row}"),
                msg,
            )
        };
        let Some(&n) = bytes.get(pos) else {
            return Err(at(
                pos,
                "file ends early (truncated, or the header announces more rows than there are)"
                    .into(),
            ));
        };
        pos += 1;
        match n {
            0 => {}
            1 => {
                let Some(v) = bytes.get(pos..pos + 4) else {
                    return Err(at(
                        pos,
                        "list vertex_indices claims 1 items, more than the file holds".into(),
                    ));
                };
                let v = [v[0], v[1], v[2], v[3]];
                let v: i64 = match (item, b.big) {
                    (Scalar::I32, false) => i32::from_le_bytes(v) as i64,
                    (Scalar::I32, true) => i32::from_be_bytes(v) as i64,
                    (_, false) => u32::from_le_bytes(v) as i64,
                    (_, true) => u32::from_be_bytes(v) as i64,
                };
                if v < 0 || v as usize >= n_vertices {
                    return Err(LoadError::format(
                        path,
                        format!("element range_grid row {row}"),
                        format!("vertex index {v} out of range ({n_vertices} vertices)"),
                    ));
                }
                *cell = v as u32;
                pos += 4;
            }
            _ => {
                return Err(LoadError::format(
                    path,
                    format!("element range_grid row {row}"),
                    format!("cell lists {n} vertices, expected 0 or 1"),
                ))
            }
        }
    }
    b.pos = pos;
    Ok(Some(grid))
}

fn build_grid(
    header: &Header,
    el: &Element,
    lists: &ElementData,
    n_vertices: usize,
    path: &Path,
) -> Result<Grid, LoadError> {
    let dim = |key: &str| -> Result<usize, LoadError> {
        let v = header.obj_info_value(key).ok_or_else(|| {
            LoadError::format(
                path,
                "header",
                format!("element range_grid present but no 'obj_info {key}'"),
            )
        })?;
        v.parse::<usize>().map_err(|_| {
            LoadError::format(
                path,
                "header",
                format!("obj_info {key} '{v}' is not a non-negative integer"),
            )
        })
    };
    let (width, height) = (dim("num_cols")?, dim("num_rows")?);
    if width.checked_mul(height) != Some(lists.list_lens.len()) {
        return Err(LoadError::format(
            path,
            format!("header line {}", el.line),
            format!(
                "element range_grid has {} cells but num_cols x num_rows = {} x {}",
                lists.list_lens.len(),
                width,
                height
            ),
        ));
    }
    let mut cells = Vec::with_capacity(width * height);
    let mut at = 0usize;
    for (row, &n) in lists.list_lens.iter().enumerate() {
        match n {
            0 => cells.push(Grid::HOLE),
            1 => {
                let v = lists.list_items[at];
                if v < 0 || v as usize >= n_vertices {
                    return Err(LoadError::format(
                        path,
                        format!("element range_grid row {row}"),
                        format!("vertex index {v} out of range ({n_vertices} vertices)"),
                    ));
                }
                cells.push(v as u32);
            }
            _ => {
                return Err(LoadError::format(
                    path,
                    format!("element range_grid row {row}"),
                    format!("cell lists {n} vertices, expected 0 or 1"),
                ))
            }
        }
        at += n as usize;
    }
    Ok(Grid {
        width,
        height,
        cells,
    })
}

fn scalar_le(b: &[u8], s: Scalar) -> f64 {
    match s {
        Scalar::I8 => b[0] as i8 as f64,
        Scalar::U8 => b[0] as f64,
        Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
        Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
        Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        Scalar::F64 => f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
    }
}

fn scalar_be(b: &[u8], s: Scalar) -> f64 {
    match s {
        Scalar::I8 => b[0] as i8 as f64,
        Scalar::U8 => b[0] as f64,
        Scalar::I16 => i16::from_be_bytes([b[0], b[1]]) as f64,
        Scalar::U16 => u16::from_be_bytes([b[0], b[1]]) as f64,
        Scalar::I32 => i32::from_be_bytes([b[0], b[1], b[2], b[3]]) as f64,
        Scalar::U32 => u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as f64,
        Scalar::F32 => f32::from_be_bytes([b[0], b[1], b[2], b[3]]) as f64,
        Scalar::F64 => f64::from_be_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
    }
}

enum Source<'a> {
    Ascii(Ascii<'a>),
    Binary(Binary<'a>),
}

impl Source<'_> {
    fn scalar(&mut self, s: Scalar) -> Result<f64, String> {
        match self {
            Source::Ascii(a) => a.number(),
            Source::Binary(b) => b.scalar(s),
        }
    }
    fn remaining(&self) -> usize {
        match self {
            Source::Ascii(a) => a.b.len() - a.pos,
            Source::Binary(b) => b.b.len() - b.pos,
        }
    }
    fn is_ascii(&self) -> bool {
        matches!(self, Source::Ascii(_))
    }
    fn where_prefix(&self) -> String {
        match self {
            Source::Ascii(a) => format!("line {}, ", a.line),
            Source::Binary(b) => format!("byte {}, ", b.pos),
        }
    }
}

struct Ascii<'a> {
    b: &'a [u8],
    pos: usize,
    line: usize,
}

impl Ascii<'_> {
    fn number(&mut self) -> Result<f64, String> {
        while self.pos < self.b.len() && self.b[self.pos].is_ascii_whitespace() {
            if self.b[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        if self.pos >= self.b.len() {
            return Err(
                "file ends early (truncated, or the header announces more rows than there are)"
                    .into(),
            );
        }
        match fast_float2::parse_partial::<f64, _>(&self.b[self.pos..]) {
            Ok((v, n))
                if self.pos + n == self.b.len() || self.b[self.pos + n].is_ascii_whitespace() =>
            {
                self.pos += n;
                Ok(v)
            }
            _ => {
                let end = self.b[self.pos..]
                    .iter()
                    .position(|c| c.is_ascii_whitespace())
                    .map(|e| self.pos + e)
                    .unwrap_or(self.b.len());
                let tok =
                    String::from_utf8_lossy(&self.b[self.pos..end.min(self.pos + 40)]).into_owned();
                Err(format!("expected a number, found '{tok}'"))
            }
        }
    }
}

impl Ascii<'_> {
    /// The next whitespace-separated token as an integer.
    fn integer(&mut self) -> Result<i64, String> {
        while self.pos < self.b.len() && self.b[self.pos].is_ascii_whitespace() {
            if self.b[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        if self.pos >= self.b.len() {
            return Err(
                "file ends early (truncated, or the header announces more rows than there are)"
                    .into(),
            );
        }
        let start = self.pos;
        let neg = self.b[self.pos] == b'-';
        if neg || self.b[self.pos] == b'+' {
            self.pos += 1;
        }
        let mut v: i64 = 0;
        let digits = self.pos;
        while self.pos < self.b.len() && self.b[self.pos].is_ascii_digit() {
            v = v
                .saturating_mul(10)
                .saturating_add((self.b[self.pos] - b'0') as i64);
            self.pos += 1;
        }
        if self.pos == digits
            || (self.pos < self.b.len() && !self.b[self.pos].is_ascii_whitespace())
        {
            let end = self.b[start..]
                .iter()
                .position(|c| c.is_ascii_whitespace())
                .map(|e| start + e)
                .unwrap_or(self.b.len());
            let tok = String::from_utf8_lossy(&self.b[start..end.min(start + 40)]).into_owned();
            self.pos = start;
            return Err(format!("expected an integer, found '{tok}'"));
        }
        Ok(if neg { -v } else { v })
    }
}

struct Binary<'a> {
    b: &'a [u8],
    pos: usize,
    big: bool,
}

impl Binary<'_> {
    fn scalar(&mut self, s: Scalar) -> Result<f64, String> {
        let n = s.size();
        if self.b.len() - self.pos < n {
            return Err(
                "file ends early (truncated, or the header announces more rows than there are)"
                    .into(),
            );
        }
        let v = if self.big {
            scalar_be(&self.b[self.pos..], s)
        } else {
            scalar_le(&self.b[self.pos..], s)
        };
        self.pos += n;
        Ok(v)
    }
}
