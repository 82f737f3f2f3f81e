//! The header-driven element reader of the PLY reader: the wanted scalar columns and
//! one integer list of any element, with a fast path for fixed-stride binary rows and
//! for index lists. Every count is checked against the bytes present before allocating.

use std::path::Path;

use super::decode::{scalar_be, scalar_le, Ascii, Source};
use super::header::{Element, PropertyType, Scalar};
use crate::io::error::LoadError;

/// Values read from one element: wanted scalar columns, and one wanted list property.
#[derive(Default)]
pub(super) struct ElementData {
    pub(super) cols: Vec<Vec<f64>>,
    pub(super) list_lens: Vec<u32>,
    pub(super) list_items: Vec<i64>,
}

pub(super) fn read_element(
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
pub(super) fn read_index_lists(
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
