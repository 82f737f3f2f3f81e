//! Leica PTX: ascii, one or more gridded scans per file, each with its transform.
//!
//! Each scan is a block: a 10-line header, then `columns x rows` point lines.
//!
//! ```text
//! columns
//! rows
//! sx sy sz            scanner position (registered)
//! ax ay az            scanner axis X   (registered)
//! bx by bz            scanner axis Y
//! cx cy cz            scanner axis Z
//! r11 r12 r13 0       4x4 transform, row-vector convention:
//! r21 r22 r23 0       p_world = [p, 1] * M, so the translation is the last row
//! r31 r32 r33 0       (read here as its transpose, the column-vector matrix)
//! tx  ty  tz  1
//! x y z intensity [r g b]     one line per cell, column after column
//! ```
//!
//! Points are in the scanner's own frame and stored column-major (the first `rows`
//! lines are column 0), which gives the raster directly: cell (col, row) of the
//! `columns x rows` grid. A cell the scanner did not measure is written `0 0 0`
//! (usually with intensity 0.5) and becomes a [`Grid::HOLE`]. The intensity (0..1)
//! is kept as `intensity` and, like E57's, as `confidence`.
//!
//! A scan whose point lines have 7 numbers, `x y z intensity r g b`, is coloured
//! (`r g b` 0..255, as Leica Cyclone and the other PTX writers give them; a value
//! outside is clamped with a warning). Its first measured line decides: within one
//! scan every measured line then has 7 numbers, or none has (a mix is an error naming
//! the first line that differs). The lines of holes are not checked, their numbers
//! meaning nothing.
//! The scanner sits at the origin of the scan frame; when the matrix is the identity
//! (points already registered) the header's scanner position is used instead.
//!
//! Hand-written rather than through a crate: no maintained Rust crate reads PTX, the
//! format is ten header lines and a table of numbers, and writing it here shares the
//! ascii number parsing of the XYZ reader and gives errors that name the line.

use std::path::Path;

use super::ascii::{numbers, Lines};
use super::color::{Channel, Quantizer};
use super::error::LoadError;
use super::raw_scan::RawScan;
use crate::parallel;
use crate::scan::{Grid, Transform, Viewpoint};

/// One block's header and where its point lines are.
struct Block {
    cols: usize,
    rows: usize,
    scanner: [f64; 3],
    pose: Transform,
    matrix_line: usize,
    /// Byte offset and line number of the first point line.
    body: usize,
    body_line: usize,
    /// Byte offset just after the last point line.
    end: usize,
}

/// Reads every scan of a PTX file.
pub fn read_ptx(path: &Path) -> Result<Vec<RawScan>, LoadError> {
    let bytes = std::fs::read(path).map_err(|source| LoadError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_ptx(&bytes, path)
}

/// Parses PTX bytes; `path` only names the file in messages. Blocks are parsed in
/// parallel once their extents are known.
pub fn parse_ptx(bytes: &[u8], path: &Path) -> Result<Vec<RawScan>, LoadError> {
    let blocks = split_blocks(bytes, path)?;
    if blocks.is_empty() {
        return Err(LoadError::format(
            path,
            "line 1",
            "file is empty (no PTX header)",
        ));
    }
    let many = blocks.len() > 1;
    let scans: Vec<Result<RawScan, LoadError>> =
        parallel::map_slice(&blocks, |b| parse_body(bytes, path, b));
    let mut out = Vec::with_capacity(scans.len());
    for (i, s) in scans.into_iter().enumerate() {
        let mut s = s?;
        if many {
            s.name = Some(format!("{i}"));
        }
        out.push(s);
    }
    Ok(out)
}

fn split_blocks(bytes: &[u8], path: &Path) -> Result<Vec<Block>, LoadError> {
    let mut lines = Lines::new(bytes);
    let mut blocks = Vec::new();
    let mut v = Vec::with_capacity(4);
    let err = |line: usize, m: String| LoadError::format(path, format!("line {line}"), m);
    while let Some((l1, first)) = lines.next_nonblank() {
        let mut dims = [0usize; 2];
        for (k, what) in ["number of columns", "number of rows"].iter().enumerate() {
            let (line, text) = if k == 0 {
                (l1, first)
            } else {
                lines
                    .next_nonblank()
                    .ok_or_else(|| err(lines.line() + 1, format!("file ends before the {what}")))?
            };
            let s = String::from_utf8_lossy(text);
            dims[k] = s.trim().parse::<usize>().map_err(|_| {
                err(
                    line,
                    format!("expected the {what} of a PTX scan, found '{}'", s.trim()),
                )
            })?;
        }
        let mut header = [[0.0f64; 4]; 8];
        let mut matrix_line = 0;
        for (k, row) in header.iter_mut().enumerate() {
            let want = if k < 4 { 3 } else { 4 };
            let (line, text) = lines
                .next()
                .ok_or_else(|| err(lines.line() + 1, "file ends inside a PTX header".into()))?;
            if k == 4 {
                matrix_line = line;
            }
            v.clear();
            numbers(text, &mut v).map_err(|m| err(line, format!("header: {m}")))?;
            if v.len() != want {
                return Err(err(
                    line,
                    format!("header: expected {want} numbers, found {}", v.len()),
                ));
            }
            if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                return Err(err(line, format!("header: {bad} is not a finite number")));
            }
            row[..want].copy_from_slice(&v);
        }
        let (cols, rows) = (dims[0], dims[1]);
        let cells = cols
            .checked_mul(rows)
            .filter(|&n| n < u32::MAX as usize)
            .ok_or_else(|| {
                err(
                    l1,
                    format!("{cols} x {rows} cells is more than a scan can hold"),
                )
            })?;
        // Column-vector matrix: the transpose of the stored one.
        let mut m = [[0.0; 4]; 4];
        for r in 0..4 {
            for c in 0..4 {
                m[r][c] = header[4 + c][r];
            }
        }
        let body = lines.offset();
        let body_line = lines.line() + 1;
        for k in 0..cells {
            if lines.next().is_none() {
                return Err(err(
                    lines.line() + 1,
                    format!(
                        "file ends after {k} of the {cells} point lines of the scan at line {l1} ({cols} x {rows})"
                    ),
                ));
            }
        }
        blocks.push(Block {
            cols,
            rows,
            scanner: [header[0][0], header[0][1], header[0][2]],
            pose: Transform { m },
            matrix_line,
            body,
            body_line,
            end: lines.offset(),
        });
    }
    Ok(blocks)
}

fn parse_body(bytes: &[u8], path: &Path, b: &Block) -> Result<RawScan, LoadError> {
    let cells = b.cols * b.rows;
    let mut points = Vec::with_capacity(cells);
    let mut intensity = Vec::with_capacity(cells);
    let mut grid = vec![Grid::HOLE; cells];
    let mut v = Vec::with_capacity(8);
    let mut has_intensity = true;
    // (numbers, line) of the first measured line: 7 numbers make the scan coloured.
    let mut layout: Option<(usize, usize)> = None;
    let mut colors: Vec<[u8; 3]> = Vec::new();
    let mut quantizer = Quantizer::uniform(Channel::BYTE);
    let mut lines = Lines::new(&bytes[b.body..b.end]);
    for k in 0..cells {
        let (n, text) = lines.next().unwrap_or((0, b""));
        let line = b.body_line + n - 1;
        v.clear();
        numbers(text, &mut v).map_err(|m| LoadError::format(path, format!("line {line}"), m))?;
        if v.len() < 3 {
            return Err(LoadError::format(
                path,
                format!("line {line}"),
                format!("expected x y z intensity, found {} numbers", v.len()),
            ));
        }
        if v.len() < 4 {
            has_intensity = false;
        }
        if v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0 {
            continue;
        }
        let (first, first_line) = *layout.get_or_insert((v.len(), line));
        if (v.len() == 7) != (first == 7) {
            return Err(LoadError::format(
                path,
                format!("line {line}"),
                format!(
                    "{} numbers, but the scan's first point line (line {first_line}) has {first}: the lines of a scan are all x y z intensity r g b (7 numbers) or none is",
                    v.len()
                ),
            ));
        }
        let (col, row) = (k / b.rows, k % b.rows);
        grid[row * b.cols + col] = points.len() as u32;
        points.push([v[0], v[1], v[2]]);
        intensity.push(v.get(3).copied().unwrap_or(0.0) as f32);
        if first == 7 {
            // The line, not the sample, is what a warning names.
            colors.push(quantizer.rgb(line, [v[4], v[5], v[6]]));
        }
    }
    let viewpoint = if b.pose.is_identity() {
        b.scanner
    } else {
        [0.0; 3]
    };
    let mut scan = RawScan::from_points(points);
    scan.grid = Some(Grid {
        width: b.cols,
        height: b.rows,
        cells: grid,
    });
    if has_intensity {
        scan.attributes = vec![
            ("intensity".into(), intensity.clone()),
            ("confidence".into(), intensity),
        ];
    }
    if layout.is_some_and(|(n, _)| n == 7) {
        scan.colors = Some(colors);
        scan.warnings
            .extend(quantizer.warning(path, |line| format!("line {line}")));
    }
    scan.pose = b.pose;
    scan.pose_location = format!("line {}", b.matrix_line);
    scan.viewpoint = Some(Viewpoint::Position(viewpoint));
    Ok(scan)
}

/// PTX text of one scan (for tests and examples): `points` is `cols x rows` cells in
/// column-major order, `None` for a cell without a measurement (written `0 0 0`);
/// `pose` the scan-to-world transform.
pub fn ptx_text(cols: usize, rows: usize, pose: &Transform, points: &[Option<[f64; 4]>]) -> String {
    text(cols, rows, pose, points, None)
}

/// [`ptx_text`] of a coloured scan: `x y z intensity r g b` lines, `colors` one per
/// cell (that of a hole is not written: `0 0 0 0.5 0 0 0`).
///
/// # Panics
/// When `colors` and `points` differ in length (a bug of the caller).
pub fn ptx_text_colored(
    cols: usize,
    rows: usize,
    pose: &Transform,
    points: &[Option<[f64; 4]>],
    colors: &[[u8; 3]],
) -> String {
    assert_eq!(points.len(), colors.len(), "one colour per cell");
    text(cols, rows, pose, points, Some(colors))
}

fn text(
    cols: usize,
    rows: usize,
    pose: &Transform,
    points: &[Option<[f64; 4]>],
    colors: Option<&[[u8; 3]]>,
) -> String {
    use std::fmt::Write;
    let mut s = format!("{cols}\n{rows}\n");
    let m = &pose.m;
    let _ = writeln!(s, "{} {} {}", m[0][3], m[1][3], m[2][3]);
    for c in 0..3 {
        let _ = writeln!(s, "{} {} {}", m[0][c], m[1][c], m[2][c]);
    }
    for c in 0..4 {
        let _ = writeln!(s, "{} {} {} {}", m[0][c], m[1][c], m[2][c], m[3][c]);
    }
    for (i, p) in points.iter().enumerate() {
        match p {
            Some(p) => {
                let _ = write!(s, "{} {} {} {}", p[0], p[1], p[2], p[3]);
            }
            None => s.push_str("0 0 0 0.5"),
        }
        match colors.map(|c| c[i]) {
            Some(c) if p.is_some() => {
                let _ = writeln!(s, " {} {} {}", c[0], c[1], c[2]);
            }
            Some(_) => s.push_str(" 0 0 0\n"),
            None => s.push('\n'),
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose() -> Transform {
        Transform::from_rotation_translation(
            Transform::quaternion_matrix([0.0, 0.0, 0.5f64.sqrt(), 0.5f64.sqrt()]),
            [10.0, 20.0, 30.0],
        )
    }

    #[test]
    fn grid_holes_and_transpose() {
        // 3 columns x 2 rows; the cell (col 1, row 0) is invalid.
        let pts: Vec<Option<[f64; 4]>> = (0..6)
            .map(|k| {
                let (c, r) = (k / 2, k % 2);
                (!(c == 1 && r == 0)).then_some([c as f64, r as f64, 5.0, 0.25])
            })
            .collect();
        let text = ptx_text(3, 2, &pose(), &pts);
        let scans = parse_ptx(text.as_bytes(), Path::new("t.ptx")).unwrap();
        assert_eq!(scans.len(), 1);
        let s = &scans[0];
        assert_eq!(s.len(), 5);
        let g = s.grid.as_ref().unwrap();
        assert_eq!((g.width, g.height), (3, 2));
        assert_eq!(g.at(1, 0), None);
        let i = g.at(2, 1).unwrap() as usize;
        assert_eq!(s.points[i], [2.0, 1.0, 5.0]);
        for r in 0..4 {
            for c in 0..4 {
                assert!((s.pose.m[r][c] - pose().m[r][c]).abs() < 1e-12);
            }
        }
        assert_eq!(s.pose_location, "line 7");
        assert_eq!(s.attributes[1].0, "confidence");
        assert_eq!(s.attributes[1].1[0], 0.25);
    }

    #[test]
    fn two_blocks_and_errors_name_the_line() {
        let one = ptx_text(
            1,
            2,
            &Transform::identity(),
            &[Some([1.0, 2.0, 3.0, 0.5]), Some([1.0, 2.5, 3.0, 0.5])],
        );
        let text = format!("{one}{one}");
        let scans = parse_ptx(text.as_bytes(), Path::new("t.ptx")).unwrap();
        assert_eq!(scans.len(), 2);
        assert_eq!(scans[1].name.as_deref(), Some("1"));

        let cut = &one[..one.len() - 12];
        let e = parse_ptx(cut.as_bytes(), Path::new("cut.ptx"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("cut.ptx: line 12: file ends after 1 of the 2 point lines"),
            "{e}"
        );
        let bad = one.replace("2.5", "2,5x");
        let e = parse_ptx(bad.as_bytes(), Path::new("b.ptx"))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "b.ptx: line 12: expected a number, found '5x'");
        let bad = one.replacen("0 1 0 0", "0 1 0", 1);
        let e = parse_ptx(bad.as_bytes(), Path::new("h.ptx"))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "h.ptx: line 8: header: expected 4 numbers, found 3");
        let e = parse_ptx(b"abc\n", Path::new("x.ptx"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.ptx: line 1: expected the number of columns"),
            "{e}"
        );
    }

    #[test]
    fn seven_columns_are_colours() {
        // 2 columns x 2 rows, the cell (col 0, row 1) a hole.
        let pts: Vec<Option<[f64; 4]>> = (0..4)
            .map(|k| (k != 1).then_some([k as f64, 1.0, 2.0, 0.5]))
            .collect();
        let colors = [[255, 0, 10], [9, 9, 9], [1, 2, 3], [128, 64, 32]];
        let text = ptx_text_colored(2, 2, &Transform::identity(), &pts, &colors);
        assert!(text.contains("\n0 0 0 0.5 0 0 0\n"), "{text}");
        let s = &parse_ptx(text.as_bytes(), Path::new("c.ptx")).unwrap()[0];
        assert_eq!(s.len(), 3);
        assert_eq!(
            s.colors.as_deref(),
            Some(&[[255, 0, 10], [1, 2, 3], [128, 64, 32]][..])
        );
        let g = s.grid.as_ref().unwrap();
        assert_eq!(
            s.colors.as_ref().unwrap()[g.at(1, 1).unwrap() as usize],
            [128, 64, 32]
        );
        assert_eq!(s.attributes[0].1, [0.5; 3]);
        assert!(s.warnings.is_empty());
        // Four columns: no colour.
        let plain = ptx_text(2, 2, &Transform::identity(), &pts);
        assert!(parse_ptx(plain.as_bytes(), Path::new("p.ptx")).unwrap()[0]
            .colors
            .is_none());
        // Each block decides for itself.
        let both = format!("{plain}{text}");
        let s = parse_ptx(both.as_bytes(), Path::new("b.ptx")).unwrap();
        assert!(s[0].colors.is_none() && s[1].colors.is_some());
    }

    #[test]
    fn mixed_colour_lines_are_an_error_and_bad_values_a_warning() {
        let pts: Vec<Option<[f64; 4]>> = (0..3)
            .map(|k| Some([k as f64 + 1.0, 0.0, 1.0, 0.5]))
            .collect();
        let text = ptx_text_colored(1, 3, &Transform::identity(), &pts, &[[1, 2, 3]; 3]);
        // Line 13 is the second point line.
        let four = text.replacen("2 0 1 0.5 1 2 3", "2 0 1 0.5", 1);
        let e = parse_ptx(four.as_bytes(), Path::new("m.ptx"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "m.ptx: line 12: 4 numbers, but the scan's first point line (line 11) has 7: the lines of a scan are all x y z intensity r g b (7 numbers) or none is"
        );
        let plain = ptx_text(1, 3, &Transform::identity(), &pts);
        let seven = plain.replacen("3 0 1 0.5", "3 0 1 0.5 4 5 6", 1);
        let e = parse_ptx(seven.as_bytes(), Path::new("m.ptx"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "m.ptx: line 13: 7 numbers, but the scan's first point line (line 11) has 4"
            ),
            "{e}"
        );
        let bad = text.replacen("2 0 1 0.5 1 2 3", "2 0 1 0.5 1 300 -1", 1);
        let s = &parse_ptx(bad.as_bytes(), Path::new("w.ptx")).unwrap()[0];
        assert_eq!(
            s.colors.as_deref(),
            Some(&[[1, 2, 3], [1, 255, 0], [1, 2, 3]][..])
        );
        assert_eq!(
            s.warnings,
            ["w.ptx: line 12: 2 colour value(s) NaN or outside their range, clamped (first: green 300, range 0..255)"]
        );
    }
}
