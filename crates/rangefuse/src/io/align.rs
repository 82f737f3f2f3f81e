//! Alignment files: Stanford `.conf`, MeshLab `.aln`, per-scan `.xf`.

use std::path::{Path, PathBuf};

use crate::io::error::LoadError;
use crate::scan::Transform;

/// One scan named by an alignment file, with its scan-to-world transform.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignedScan {
    /// The scan file, resolved against the alignment file's folder.
    pub path: PathBuf,
    /// Its scan-to-world transform.
    pub transform: Transform,
    /// Line of the alignment file that names it (1-based).
    pub line: usize,
    /// A per-mesh weight (`.aln` `# W: <weight>` lines), when given.
    pub weight: Option<f64>,
}

/// The content of an alignment file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Alignment {
    /// Scans in file order.
    pub scans: Vec<AlignedScan>,
    /// The `.conf` `camera` pose (a viewer's camera, not a scanner), when given.
    pub camera: Option<Transform>,
    /// Lines that were understood but not used, one message each.
    pub warnings: Vec<String>,
}

pub(crate) fn read_text(path: &Path) -> Result<String, LoadError> {
    let bytes = std::fs::read(path).map_err(|source| LoadError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    String::from_utf8(bytes).map_err(|e| {
        LoadError::format(
            path,
            format!("byte {}", e.utf8_error().valid_up_to()),
            "not a text file (invalid UTF-8)",
        )
    })
}

pub(crate) fn resolve(list: &Path, name: &str) -> PathBuf {
    let p = Path::new(name);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        list.parent().unwrap_or(Path::new(".")).join(p)
    }
}

fn numbers(
    path: &Path,
    line: usize,
    words: &[&str],
    want: usize,
    what: &str,
) -> Result<Vec<f64>, LoadError> {
    if words.len() != want {
        return Err(LoadError::format(
            path,
            format!("line {line}"),
            format!("{what}: expected {want} numbers, found {}", words.len()),
        ));
    }
    words
        .iter()
        .map(|w| match w.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(LoadError::format(
                path,
                format!("line {line}"),
                format!("{what}: '{w}' is not a finite number"),
            )),
        })
        .collect()
}

/// The transform of a `.conf` pose `tx ty tz qx qy qz qw`, checking the quaternion.
fn conf_pose(
    path: &Path,
    line: usize,
    v: &[f64],
    warnings: &mut Vec<String>,
) -> Result<Transform, LoadError> {
    let q = [v[3], v[4], v[5], v[6]];
    let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm < 1e-12 {
        return Err(LoadError::Transform {
            path: path.to_path_buf(),
            location: format!("line {line}"),
            message: "quaternion is zero (no rotation can be made from it)".into(),
        });
    }
    if (norm - 1.0).abs() > 1e-3 {
        warnings.push(format!(
            "{}: line {line}: quaternion has norm {norm:.6}, normalised",
            path.display()
        ));
    }
    Ok(Transform::from_conf([v[0], v[1], v[2]], q))
}

/// Parses a Stanford `.conf`: `camera tx ty tz qx qy qz qw` and
/// `bmesh <file> tx ty tz qx qy qz qw` lines (see [`Transform::from_conf`] for the
/// convention). `mesh` lines (non-range meshes) are skipped with a warning.
pub fn read_conf(path: &Path) -> Result<Alignment, LoadError> {
    parse_conf(&read_text(path)?, path)
}

/// [`read_conf`] of text already in memory (`path` names it in errors and resolves
/// relative file names).
pub fn parse_conf(text: &str, path: &Path) -> Result<Alignment, LoadError> {
    let mut out = Alignment::default();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let words: Vec<&str> = raw.split_whitespace().collect();
        match words.first().copied() {
            None => {}
            Some(w) if w.starts_with('#') => {}
            Some("camera") => {
                let v = numbers(path, line, &words[1..], 7, "camera")?;
                out.camera = Some(conf_pose(path, line, &v, &mut out.warnings)?);
            }
            Some("bmesh") => {
                let name = words.get(1).ok_or_else(|| {
                    LoadError::format(path, format!("line {line}"), "bmesh without a file name")
                })?;
                let v = numbers(path, line, &words[2..], 7, "bmesh pose")?;
                let transform = conf_pose(path, line, &v, &mut out.warnings)?;
                out.scans.push(AlignedScan {
                    path: resolve(path, name),
                    transform,
                    line,
                    weight: None,
                });
            }
            Some("mesh") => out.warnings.push(format!(
                "{}: line {line}: 'mesh {}' is not a range map; skipped",
                path.display(),
                words.get(1).unwrap_or(&"")
            )),
            Some(other) => {
                return Err(LoadError::format(
                    path,
                    format!("line {line}"),
                    format!("unknown keyword '{other}' (expected camera, bmesh or mesh)"),
                ))
            }
        }
    }
    if out.scans.is_empty() {
        return Err(LoadError::format(
            path,
            "file",
            "no bmesh lines: the file names no scan",
        ));
    }
    Ok(out)
}

/// Parses a MeshLab `.aln`: the number of meshes; per mesh its file name, `#` lines
/// (one may carry `W: <weight>`) and a row-major 4x4 matrix; a final `0`.
pub fn read_aln(path: &Path) -> Result<Alignment, LoadError> {
    parse_aln(&read_text(path)?, path)
}

/// [`read_aln`] of text already in memory (`path` names it in errors and resolves
/// relative file names).
pub fn parse_aln(text: &str, path: &Path) -> Result<Alignment, LoadError> {
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty())
        .collect();
    let mut it = lines.into_iter().peekable();
    let (cl, count_s) = it
        .next()
        .ok_or_else(|| LoadError::format(path, "line 1", "file is empty"))?;
    let count: usize = count_s.parse().map_err(|_| {
        LoadError::format(
            path,
            format!("line {cl}"),
            format!("expected the number of meshes, found '{count_s}'"),
        )
    })?;
    let mut out = Alignment::default();
    for m in 0..count {
        let (line, name) = it.next().ok_or_else(|| {
            LoadError::format(
                path,
                "end of file",
                format!("file announces {count} meshes but ends after {m}"),
            )
        })?;
        if name.starts_with('#') {
            return Err(LoadError::format(
                path,
                format!("line {line}"),
                "expected a mesh file name, found a '#' line",
            ));
        }
        let mut weight = None;
        while let Some((wl, l)) = it.peek().copied() {
            if !l.starts_with('#') {
                break;
            }
            it.next();
            if let Some(w) = l.trim_start_matches('#').trim().strip_prefix("W:") {
                weight = Some(w.trim().parse::<f64>().map_err(|_| {
                    LoadError::format(
                        path,
                        format!("line {wl}"),
                        format!("weight '{}' is not a number", w.trim()),
                    )
                })?);
            }
        }
        let mut vals = Vec::with_capacity(16);
        while vals.len() < 16 {
            let (ml, l) = it.next().ok_or_else(|| {
                LoadError::format(
                    path,
                    "end of file",
                    format!(
                        "matrix of {name} is incomplete ({} of 16 numbers)",
                        vals.len()
                    ),
                )
            })?;
            for w in l.split_whitespace() {
                match w.parse::<f64>() {
                    Ok(v) if v.is_finite() => vals.push(v),
                    _ => {
                        return Err(LoadError::format(
                            path,
                            format!("line {ml}"),
                            format!("matrix of {name}: '{w}' is not a finite number"),
                        ))
                    }
                }
            }
            if vals.len() > 16 {
                return Err(LoadError::format(
                    path,
                    format!("line {ml}"),
                    format!("matrix of {name} has more than 16 numbers"),
                ));
            }
        }
        let transform = Transform::from_row_major(vals.as_slice().try_into().expect("16 numbers"));
        out.scans.push(AlignedScan {
            path: resolve(path, name),
            transform,
            line,
            weight,
        });
    }
    if let Some((l, rest)) = it.next() {
        if rest != "0" {
            out.warnings.push(format!(
                "{}: line {l}: text after the last mesh ignored",
                path.display()
            ));
        }
    }
    if out.scans.is_empty() {
        return Err(LoadError::format(
            path,
            format!("line {cl}"),
            "the file names no mesh",
        ));
    }
    Ok(out)
}

/// Parses an `.xf` file: a row-major 4x4 matrix.
pub fn read_xf(path: &Path) -> Result<Transform, LoadError> {
    parse_xf(&read_text(path)?, path)
}

/// [`read_xf`] of text already in memory (`path` names it in errors and resolves
/// relative file names).
pub fn parse_xf(text: &str, path: &Path) -> Result<Transform, LoadError> {
    let mut vals = Vec::with_capacity(16);
    for (i, l) in text.lines().enumerate() {
        for w in l.split_whitespace() {
            match w.parse::<f64>() {
                Ok(v) if v.is_finite() => vals.push(v),
                _ => {
                    return Err(LoadError::format(
                        path,
                        format!("line {}", i + 1),
                        format!("'{w}' is not a finite number"),
                    ))
                }
            }
        }
    }
    let arr: [f64; 16] = vals.as_slice().try_into().map_err(|_| {
        LoadError::format(
            path,
            "file",
            format!("expected 16 numbers (a 4x4 matrix), found {}", vals.len()),
        )
    })?;
    Ok(Transform::from_row_major(&arr))
}

/// The text of a Stanford `.conf` with one `bmesh <name> tx ty tz qx qy qz qw` line per
/// scan, such that [`read_conf`] gives back each transform (see
/// [`Transform::to_conf`]). Numbers are written in full precision.
pub fn conf_text(scans: &[(String, Transform)]) -> String {
    let mut s = String::new();
    for (name, t) in scans {
        let (p, q) = t.to_conf();
        s.push_str(&format!(
            "bmesh {name} {:?} {:?} {:?} {:?} {:?} {:?} {:?}\n",
            p[0], p[1], p[2], q[0], q[1], q[2], q[3]
        ));
    }
    s
}

/// Writes a MeshLab `.aln` for the given scans (file names relative to the `.aln`'s
/// folder when possible).
pub fn aln_text(scans: &[(String, Transform)]) -> String {
    let mut s = format!("{}\n", scans.len());
    for (name, t) in scans {
        s.push_str(&format!("{name}\n#\n"));
        for row in t.m {
            s.push_str(&format!("{} {} {} {}\n", row[0], row[1], row[2], row[3]));
        }
    }
    s.push_str("0\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn conf_lines_and_mesh_lines() {
        let d = tempfile::tempdir().unwrap();
        let p = write(
            d.path(),
            "a.conf",
            "camera 0 0 1 0 0 0 1\nmesh cyl 0 0 0 0 0 0 1\n\nbmesh s1.ply 1 2 3 0 0 0 1\nbmesh sub/s2.ply 0 0 0 0 0 0.7071068 0.7071068\n",
        );
        let a = read_conf(&p).unwrap();
        assert_eq!(a.scans.len(), 2);
        assert_eq!(a.scans[0].path, d.path().join("s1.ply"));
        assert_eq!(a.scans[0].line, 4);
        assert_eq!(a.scans[0].transform.translation(), [1.0, 2.0, 3.0]);
        assert_eq!(a.warnings.len(), 1);
        assert!(a.camera.is_some());
        let q = a.scans[1].transform.apply_point([1.0, 0.0, 0.0]);
        assert!((q[1] + 1.0).abs() < 1e-6, "{q:?}");
    }

    #[test]
    fn conf_errors_name_the_line() {
        let d = tempfile::tempdir().unwrap();
        let p = write(d.path(), "b.conf", "bmesh s1.ply 1 2 3 0 0 0\n");
        let e = read_conf(&p).unwrap_err().to_string();
        assert!(
            e.contains("b.conf: line 1: bmesh pose: expected 7 numbers, found 6"),
            "{e}"
        );
        let p = write(d.path(), "c.conf", "bmesh s1.ply 1 2 3 0 0 0 0\n");
        let e = read_conf(&p).unwrap_err().to_string();
        assert!(e.contains("c.conf: line 1: quaternion is zero"), "{e}");
        let p = write(d.path(), "d.conf", "bmesh s1.ply 1 2 nan 0 0 0 1\n");
        assert!(read_conf(&p)
            .unwrap_err()
            .to_string()
            .contains("'nan' is not a finite number"));
        let p = write(d.path(), "e.conf", "camera 0 0 0 0 0 0 1\n");
        assert!(read_conf(&p)
            .unwrap_err()
            .to_string()
            .contains("no bmesh lines"));
    }

    #[test]
    fn aln_round_trip_with_weight() {
        let d = tempfile::tempdir().unwrap();
        let t = Transform::from_conf([0.5, -1.0, 2.0], [0.1, 0.2, 0.3, 0.9]);
        let text = aln_text(&[("a.ply".into(), Transform::identity()), ("b.ply".into(), t)]);
        let text = text.replacen("b.ply\n#\n", "b.ply\n# W: 2.5\n", 1);
        let p = write(d.path(), "x.aln", &text);
        let a = read_aln(&p).unwrap();
        assert_eq!(a.scans.len(), 2);
        assert_eq!(a.scans[1].weight, Some(2.5));
        for (x, y) in a.scans[1]
            .transform
            .to_row_major()
            .iter()
            .zip(t.to_row_major())
        {
            assert!((x - y).abs() < 1e-15);
        }
        assert!(a.warnings.is_empty());
    }

    #[test]
    fn aln_errors() {
        let d = tempfile::tempdir().unwrap();
        let p = write(
            d.path(),
            "y.aln",
            "2\na.ply\n#\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n",
        );
        assert!(read_aln(&p)
            .unwrap_err()
            .to_string()
            .contains("announces 2 meshes but ends after 1"));
        let p = write(
            d.path(),
            "z.aln",
            "1\na.ply\n#\n1 0 0 0\n0 1 0 0\n0 0 x 0\n0 0 0 1\n",
        );
        assert!(read_aln(&p)
            .unwrap_err()
            .to_string()
            .contains("z.aln: line 6: matrix of a.ply: 'x'"));
        let p = write(d.path(), "w.aln", "one\n");
        assert!(read_aln(&p)
            .unwrap_err()
            .to_string()
            .contains("expected the number of meshes"));
    }

    #[test]
    fn xf_reads_16_numbers() {
        let d = tempfile::tempdir().unwrap();
        let p = write(d.path(), "s.xf", "1 0 0 5\n0 1 0 6\n0 0 1 7\n0 0 0 1\n");
        assert_eq!(read_xf(&p).unwrap().translation(), [5.0, 6.0, 7.0]);
        let p = write(d.path(), "t.xf", "1 0 0 5\n0 1 0 6\n");
        assert!(read_xf(&p)
            .unwrap_err()
            .to_string()
            .contains("expected 16 numbers"));
    }
}
