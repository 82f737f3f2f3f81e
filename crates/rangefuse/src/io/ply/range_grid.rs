//! The `range_grid` element of Stanford range scans (one list of vertex indices per
//! grid cell, with the grid's size in `obj_info num_cols` / `num_rows`), turned into a
//! [`Grid`]. Apart from the general element reader because the common binary layouts are
//! decoded straight into cells.

use std::path::Path;

use super::decode::{Ascii, Source};
use super::element::ElementData;
use super::header::{Element, Header, PropertyType, Scalar};
use crate::io::error::LoadError;
use crate::scan::Grid;

/// The common `range_grid` layouts (one list of integers; in binary `list uchar
/// int|uint`) decoded straight into grid cells; `None` when the element has another
/// layout (then the general path reads it). Same checks and messages as [`build_grid`].
pub(super) fn read_grid_binary(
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

pub(super) fn build_grid(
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
