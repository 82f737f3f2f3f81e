//! Ascii point lists: XYZ (`.xyz`, `.txt`, `.asc`, `.csv`) and Leica PTS (`.pts`).
//!
//! One point per line, numbers separated by spaces, tabs, commas or semicolons. Lines
//! starting with `#` or `//` are comments; the first one, when it names the columns
//! (`//X Y Z R G B Nx Ny Nz`, CloudCompare's header), says what each column is.
//! Without such a header the columns are read by their number:
//!
//! | columns | meaning                                                         |
//! |---------|-----------------------------------------------------------------|
//! | 3       | `x y z`                                                         |
//! | 4       | `x y z intensity`                                               |
//! | 6       | `x y z nx ny nz` when columns 4-6 are unit vectors, else `x y z r g b` when they are colours |
//! | 7       | `x y z intensity r g b` (PTS) when columns 5-7 are colours, else `x y z intensity` |
//! | 9       | `x y z r g b nx ny nz` or `x y z nx ny nz r g b`, whichever triple is unit (the other one read as colours when it is) |
//! | other   | `x y z`, the rest ignored (with a warning)                      |
//!
//! Columns "are colours" when, on every line of the scan, all three hold integers
//! 0..255: the only colour encoding of these lists (Leica PTS, CloudCompare, Faro and
//! Trimble exports), and one that intensities (PTS: -2048..2047 or 0..1) and normals
//! (unit vectors) rarely satisfy on every line. Columns that are neither are ignored,
//! with a warning. A header line names colour columns `R G B` (or `red green blue`);
//! named colours are 0..255 too, a value outside clamped with a warning.
//!
//! A line holding a single integer is a point count (PTS): it starts a new scan of
//! exactly that many points, so a PTS file with several blocks gives several range
//! maps, each with its own columns read as above. Intensity is kept as the
//! `intensity` attribute (its scale depends on the scanner, so it is not used as a
//! confidence). Such lists know nothing of the scanner: normals not in the file are
//! estimated by PCA and oriented by propagation.

use std::path::Path;

use super::ascii::{is_blank, numbers, words, Lines};
use super::color::{Channel, Quantizer};
use super::error::LoadError;
use super::raw_scan::RawScan;

/// What the columns of a list are.
#[derive(Debug, Clone, PartialEq)]
struct Columns {
    xyz: [usize; 3],
    normal: Option<[usize; 3]>,
    intensity: Option<usize>,
    /// `r g b`, 0..255.
    color: Option<[usize; 3]>,
    /// Other named scalar columns kept as attributes (`confidence`, `quality`).
    scalars: Vec<(String, usize)>,
}

/// Reads an XYZ or PTS list: one scan, or one per count line.
pub fn read_xyz(path: &Path) -> Result<Vec<RawScan>, LoadError> {
    let bytes = std::fs::read(path).map_err(|source| LoadError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_xyz(&bytes, path)
}

fn is_comment(l: &[u8]) -> bool {
    let t = l.trim_ascii_start();
    t.starts_with(b"#") || t.starts_with(b"//")
}

/// Columns named by a header line, `None` when it does not name x, y and z.
fn named_columns(header: &[u8]) -> Option<Columns> {
    let names: Vec<String> = words(header)
        .into_iter()
        .map(|w| w.trim_start_matches(['#', '/']).to_ascii_lowercase())
        .filter(|w| !w.is_empty())
        .collect();
    let find = |alts: &[&str]| names.iter().position(|n| alts.contains(&n.as_str()));
    let xyz = [find(&["x"])?, find(&["y"])?, find(&["z"])?];
    let normal = match (
        find(&["nx", "normal_x", "normalx"]),
        find(&["ny", "normal_y", "normaly"]),
        find(&["nz", "normal_z", "normalz"]),
    ) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let intensity = find(&["intensity", "i", "scalar_intensity", "reflectance"]);
    let color = match (
        find(&["r", "red"]),
        find(&["g", "green"]),
        find(&["b", "blue"]),
    ) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let scalars = ["confidence", "quality"]
        .iter()
        .filter_map(|s| find(&[s]).map(|i| (s.to_string(), i)))
        .collect();
    Some(Columns {
        xyz,
        normal,
        intensity,
        color,
        scalars,
    })
}

/// Columns of a list without a header, from the count `n` and the rows (`n`
/// numbers each): normals tested on the first 100 rows, colours on all.
fn inferred_columns(n: usize, rows: &[f64]) -> (Columns, Option<String>) {
    let unit = |from: usize| {
        let sample = rows.chunks_exact(n).take(100);
        sample.len() > 0
            && sample.into_iter().all(|r| {
                let l = (r[from] * r[from] + r[from + 1] * r[from + 1] + r[from + 2] * r[from + 2])
                    .sqrt();
                (l - 1.0).abs() < 1e-2
            })
    };
    let colors = |from: usize| {
        let byte = |v: f64| (0.0..=255.0).contains(&v) && v.fract() == 0.0;
        rows.chunks_exact(n)
            .all(|r| r[from..from + 3].iter().all(|&v| byte(v)))
            .then_some([from, from + 1, from + 2])
    };
    let mut c = Columns {
        xyz: [0, 1, 2],
        normal: None,
        intensity: None,
        color: None,
        scalars: Vec::new(),
    };
    let hint = "name them with a header line such as '//X Y Z Nx Ny Nz Intensity'";
    let neither = |cols: &str| {
        Some(format!(
            "{n} columns: columns {cols} are neither unit normals nor 0..255 integer colours, and are ignored ({hint})"
        ))
    };
    let mut warning = None;
    match n {
        3 => {}
        4 => c.intensity = Some(3),
        6 => {
            if unit(3) {
                c.normal = Some([3, 4, 5]);
            } else {
                c.color = colors(3);
                if c.color.is_none() {
                    warning = neither("4-6");
                }
            }
        }
        7 => {
            c.intensity = Some(3);
            c.color = colors(4);
            if c.color.is_none() {
                warning = Some(format!(
                    "7 columns: columns 5-7 are not 0..255 integer colours, and are ignored ({hint})"
                ));
            }
        }
        9 => {
            let (normal, other) = if unit(6) {
                (Some([6, 7, 8]), 3)
            } else if unit(3) {
                (Some([3, 4, 5]), 6)
            } else {
                (None, 0)
            };
            c.normal = normal;
            if normal.is_none() {
                warning = Some(format!(
                    "9 columns: neither columns 4-6 nor 7-9 are unit normals; read as x y z, the other columns ignored ({hint})"
                ));
            } else {
                c.color = colors(other);
                if c.color.is_none() {
                    let cols = if other == 3 { "4-6" } else { "7-9" };
                    warning = neither(cols);
                }
            }
        }
        _ => {
            warning = Some(format!(
                "{n} columns: read as x y z, the other columns ignored ({hint})"
            ))
        }
    }
    (c, warning)
}

/// One block of point lines being read.
struct Block {
    rows: Vec<f64>,
    width: usize,
    first_line: usize,
    expected: Option<(usize, usize)>,
}

/// Parses XYZ / PTS bytes; `path` only names the file in messages.
pub fn parse_xyz(bytes: &[u8], path: &Path) -> Result<Vec<RawScan>, LoadError> {
    let mut lines = Lines::new(bytes);
    let mut header: Option<Columns> = None;
    let mut blocks: Vec<Block> = Vec::new();
    let mut v = Vec::with_capacity(16);
    let mut seen_data = false;
    let err = |line: usize, m: String| LoadError::format(path, format!("line {line}"), m);
    for (line, text) in &mut lines {
        if is_blank(text) {
            continue;
        }
        if is_comment(text) {
            if !seen_data && header.is_none() {
                header = named_columns(text);
            }
            continue;
        }
        v.clear();
        if let Err(m) = numbers(text, &mut v) {
            if !seen_data && header.is_none() {
                // A header line without comment marks (`x y z nx ny nz`).
                if let Some(c) = named_columns(text) {
                    header = Some(c);
                    continue;
                }
            }
            return Err(err(line, m));
        }
        seen_data = true;
        let count_line = v.len() == 1 && v[0] >= 0.0 && v[0].fract() == 0.0;
        if count_line {
            if let Some(b) = blocks.last() {
                check_count(b, line, path)?;
            }
            blocks.push(Block {
                rows: Vec::with_capacity((v[0] as usize).min(1 << 20) * 4),
                width: 0,
                first_line: line + 1,
                expected: Some((v[0] as usize, line)),
            });
            continue;
        }
        if blocks.is_empty() {
            blocks.push(Block {
                rows: Vec::new(),
                width: 0,
                first_line: line,
                expected: None,
            });
        }
        let b = blocks.last_mut().unwrap();
        if let Some((n, at)) = b.expected {
            if b.len() == n {
                return Err(err(
                    line,
                    format!("the count at line {at} announces {n} points, but more lines follow"),
                ));
            }
        }
        if b.width == 0 {
            if v.len() < 3 {
                return Err(err(
                    line,
                    format!("expected at least x y z, found {} numbers", v.len()),
                ));
            }
            b.width = v.len();
        } else if v.len() != b.width {
            return Err(err(
                line,
                format!("{} numbers, but the lines above have {}", v.len(), b.width),
            ));
        }
        b.rows.extend_from_slice(&v);
    }
    if let Some(b) = blocks.last() {
        check_count(b, lines.line() + 1, path)?;
    }
    blocks.retain(|b| b.width > 0 || b.expected.is_some_and(|(n, _)| n > 0));
    if blocks.is_empty() {
        return Err(LoadError::Empty {
            path: path.to_path_buf(),
            dropped: 0,
        });
    }
    let many = blocks.len() > 1;
    let mut out = Vec::with_capacity(blocks.len());
    for (k, b) in blocks.into_iter().enumerate() {
        let w = b.width;
        let (cols, warning) = match &header {
            Some(h) => (h.clone(), None),
            None => inferred_columns(w, &b.rows),
        };
        let max_col = cols
            .xyz
            .iter()
            .chain(cols.normal.iter().flatten())
            .chain(cols.intensity.iter())
            .chain(cols.color.iter().flatten())
            .chain(cols.scalars.iter().map(|(_, i)| i))
            .copied()
            .max()
            .unwrap_or(2);
        if max_col >= w {
            return Err(err(
                b.first_line,
                format!(
                    "the header names {} columns, but the lines have {w}",
                    max_col + 1
                ),
            ));
        }
        let rows = b.rows.chunks_exact(w);
        let points: Vec<[f64; 3]> = rows.clone().map(|r| cols.xyz.map(|i| r[i])).collect();
        let mut scan = RawScan::from_points(points);
        if let Some(n) = cols.normal {
            scan.normals = Some(rows.clone().map(|r| n.map(|i| r[i] as f32)).collect());
        }
        if let Some(i) = cols.intensity {
            scan.attributes.push((
                "intensity".into(),
                rows.clone().map(|r| r[i] as f32).collect(),
            ));
        }
        for (name, i) in &cols.scalars {
            scan.attributes
                .push((name.clone(), rows.clone().map(|r| r[*i] as f32).collect()));
        }
        if let Some(c) = cols.color {
            let mut q = Quantizer::uniform(Channel::BYTE);
            scan.colors = Some(
                rows.clone()
                    .enumerate()
                    .map(|(i, r)| q.rgb(i, c.map(|k| r[k])))
                    .collect(),
            );
            scan.warnings.extend(q.warning(path, |i| {
                format!("point {i} of the list from line {}", b.first_line)
            }));
        }
        if let Some(wm) = warning {
            scan.warnings
                .push(format!("{}: line {}: {wm}", path.display(), b.first_line));
        }
        if many {
            scan.name = Some(format!("{k}"));
        }
        out.push(scan);
    }
    Ok(out)
}

impl Block {
    fn len(&self) -> usize {
        self.rows.len().checked_div(self.width).unwrap_or(0)
    }
}

fn check_count(b: &Block, line: usize, path: &Path) -> Result<(), LoadError> {
    match b.expected {
        Some((n, at)) if b.len() != n => Err(LoadError::format(
            path,
            format!("line {line}"),
            format!(
                "the count at line {at} announces {n} points, but {} follow",
                b.len()
            ),
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<RawScan>, LoadError> {
        parse_xyz(text.as_bytes(), Path::new("p.xyz"))
    }

    #[test]
    fn columns_by_count_and_by_header() {
        let s = parse("0 0 0\n1 0 0\n").unwrap();
        assert_eq!(s[0].points, [[0.0; 3], [1.0, 0.0, 0.0]]);
        assert!(s[0].normals.is_none() && s[0].attributes.is_empty());
        let s = parse("0 0 0 0 0 1\n1,0,0,0,1,0\n").unwrap();
        assert_eq!(s[0].normals.as_ref().unwrap()[1], [0.0, 1.0, 0.0]);
        let s = parse("0 0 0 255 0 10\n").unwrap();
        assert!(s[0].normals.is_none(), "colours are not normals");
        let s = parse("0 0 0 -120\n").unwrap();
        assert_eq!(s[0].attributes[0], ("intensity".to_string(), vec![-120.0]));
        let s = parse("//X Y Z Nx Ny Nz Intensity\n1 2 3 0 0 1 7\n").unwrap();
        assert_eq!(s[0].points[0], [1.0, 2.0, 3.0]);
        assert_eq!(s[0].normals.as_ref().unwrap()[0], [0.0, 0.0, 1.0]);
        assert_eq!(s[0].attributes[0].1, [7.0]);
        let s = parse("z y x\n1 2 3\n").unwrap();
        assert_eq!(s[0].points[0], [3.0, 2.0, 1.0]);
        let s = parse("0 0 0 1 2\n").unwrap();
        assert!(
            s[0].warnings[0].contains("5 columns"),
            "{:?}",
            s[0].warnings
        );
    }

    #[test]
    fn pts_blocks_are_scans() {
        let s = parse("2\n0 0 0 1 10 20 30\n1 0 0 2 10 20 30\n1\n5 5 5 3 0 0 0\n").unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].len(), 2);
        assert_eq!(s[1].points[0], [5.0; 3]);
        assert_eq!(s[1].name.as_deref(), Some("1"));
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse("0 0 0\n1 0\n").unwrap_err().to_string();
        assert_eq!(e, "p.xyz: line 2: 2 numbers, but the lines above have 3");
        let e = parse("0 0 0\n1 0 q\n").unwrap_err().to_string();
        assert_eq!(e, "p.xyz: line 2: expected a number, found 'q'");
        let e = parse("3\n0 0 0\n1 1 1\n").unwrap_err().to_string();
        assert_eq!(
            e,
            "p.xyz: line 4: the count at line 1 announces 3 points, but 2 follow"
        );
        let e = parse("1\n0 0 0\n1 1 1\n").unwrap_err().to_string();
        assert_eq!(
            e,
            "p.xyz: line 3: the count at line 1 announces 1 points, but more lines follow"
        );
        let e = parse("# nothing\n\n").unwrap_err().to_string();
        assert!(e.contains("no valid samples"), "{e}");
        let e = parse("//X Y Z Nx Ny Nz\n1 2 3\n").unwrap_err().to_string();
        assert_eq!(
            e,
            "p.xyz: line 2: the header names 6 columns, but the lines have 3"
        );
    }

    #[test]
    fn colour_columns_by_count_and_by_header() {
        // x y z r g b
        let s = parse("0 0 0 255 0 10\n1 0 0 1 2 3\n").unwrap();
        assert_eq!(s[0].colors.as_deref(), Some(&[[255, 0, 10], [1, 2, 3]][..]));
        assert!(s[0].warnings.is_empty());
        // x y z i r g b, and x y z r g b, as PTS blocks.
        let s = parse("2\n0 0 0 -1200 10 20 30\n1 0 0 2047 40 50 60\n1\n5 5 5 7 8 9\n").unwrap();
        assert_eq!(s[0].attributes[0].1, [-1200.0, 2047.0]);
        assert_eq!(
            s[0].colors.as_deref(),
            Some(&[[10, 20, 30], [40, 50, 60]][..])
        );
        assert_eq!(s[1].colors.as_deref(), Some(&[[7, 8, 9]][..]));
        // Normals and colours, in either order.
        let s = parse("0 0 0 0 0 1 9 8 7\n").unwrap();
        assert_eq!(s[0].normals.as_deref(), Some(&[[0.0, 0.0, 1.0]][..]));
        assert_eq!(s[0].colors.as_deref(), Some(&[[9, 8, 7]][..]));
        let s = parse("0 0 0 9 8 7 0 1 0\n").unwrap();
        assert_eq!(s[0].normals.as_deref(), Some(&[[0.0, 1.0, 0.0]][..]));
        assert_eq!(s[0].colors.as_deref(), Some(&[[9, 8, 7]][..]));
        // CloudCompare's header.
        let s = parse("//X Y Z R G B Nx Ny Nz\n1 2 3 4 5 6 0 0 1\n").unwrap();
        assert_eq!(s[0].colors.as_deref(), Some(&[[4, 5, 6]][..]));
        assert_eq!(s[0].normals.as_deref(), Some(&[[0.0, 0.0, 1.0]][..]));
        let s = parse("x y z intensity red green blue\n1 2 3 0.5 0 128 255\n").unwrap();
        assert_eq!(s[0].colors.as_deref(), Some(&[[0, 128, 255]][..]));
    }

    #[test]
    fn columns_that_are_not_colours_are_ignored_with_a_warning() {
        // A fraction, a value past 255: no colour, and the columns are not guessed.
        let s = parse("0 0 0 0.5 0.2 0.1\n").unwrap();
        assert!(s[0].colors.is_none() && s[0].normals.is_none());
        assert!(
            s[0].warnings[0]
                .contains("columns 4-6 are neither unit normals nor 0..255 integer colours"),
            "{:?}",
            s[0].warnings
        );
        let s = parse("0 0 0 1 2 3\n0 0 0 1 2 300\n").unwrap();
        assert!(s[0].colors.is_none());
        let s = parse("0 0 0 7 0.1 0.2 0.3\n").unwrap();
        assert!(s[0].colors.is_none());
        assert_eq!(s[0].attributes[0].1, [7.0]);
        assert!(
            s[0].warnings[0].starts_with(
                "p.xyz: line 1: 7 columns: columns 5-7 are not 0..255 integer colours"
            ),
            "{:?}",
            s[0].warnings
        );
        // Named colours out of range are clamped, with a warning.
        let s = parse("//X Y Z R G B\n0 0 0 1 2 3\n0 0 0 256 -1 3\n").unwrap();
        assert_eq!(s[0].colors.as_deref(), Some(&[[1, 2, 3], [255, 0, 3]][..]));
        assert_eq!(
            s[0].warnings,
            ["p.xyz: point 1 of the list from line 2: 2 colour value(s) NaN or outside their range, clamped (first: red 256, range 0..255)"]
        );
    }
}
