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
//! | 6       | `x y z nx ny nz` when columns 4-6 are unit vectors, else `x y z r g b` |
//! | 7       | `x y z intensity r g b` (PTS)                                   |
//! | 9       | `x y z r g b nx ny nz` or `x y z nx ny nz r g b`, whichever triple is unit |
//! | other   | `x y z`, the rest ignored (with a warning)                      |
//!
//! A line holding a single integer is a point count (PTS): it starts a new scan of
//! exactly that many points, so a PTS file with several blocks gives several range
//! maps. Intensity is kept as the `intensity` attribute (its scale depends on the
//! scanner, so it is not used as a confidence); colours are ignored. Such lists know
//! nothing of the scanner: normals not in the file are estimated by PCA and
//! oriented by propagation.

use std::path::Path;

use super::ascii::{is_blank, numbers, words, Lines};
use super::error::LoadError;
use super::raw_scan::RawScan;

/// What the columns of a list are.
#[derive(Debug, Clone, PartialEq)]
struct Columns {
    xyz: [usize; 3],
    normal: Option<[usize; 3]>,
    intensity: Option<usize>,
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
    let scalars = ["confidence", "quality"]
        .iter()
        .filter_map(|s| find(&[s]).map(|i| (s.to_string(), i)))
        .collect();
    Some(Columns {
        xyz,
        normal,
        intensity,
        scalars,
    })
}

/// Columns of a list without a header, from the count and the first rows.
fn inferred_columns(n: usize, sample: &[Vec<f64>]) -> (Columns, Option<String>) {
    let unit = |from: usize| {
        !sample.is_empty()
            && sample.iter().all(|r| {
                let l = (r[from] * r[from] + r[from + 1] * r[from + 1] + r[from + 2] * r[from + 2])
                    .sqrt();
                (l - 1.0).abs() < 1e-2
            })
    };
    let mut c = Columns {
        xyz: [0, 1, 2],
        normal: None,
        intensity: None,
        scalars: Vec::new(),
    };
    let mut warning = None;
    match n {
        3 => {}
        4 => c.intensity = Some(3),
        6 => c.normal = unit(3).then_some([3, 4, 5]),
        7 => c.intensity = Some(3),
        9 => {
            c.normal = if unit(6) {
                Some([6, 7, 8])
            } else if unit(3) {
                Some([3, 4, 5])
            } else {
                None
            }
        }
        _ => {
            warning = Some(format!(
                "{n} columns: read as x y z, the other columns ignored (name them with a header line such as '//X Y Z Nx Ny Nz Intensity')"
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
            None => {
                let sample: Vec<Vec<f64>> =
                    b.rows.chunks(w).take(100).map(|r| r.to_vec()).collect();
                inferred_columns(w, &sample)
            }
        };
        let max_col = cols
            .xyz
            .iter()
            .chain(cols.normal.iter().flatten())
            .chain(cols.intensity.iter())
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
}
