//! OFF reader (Geomview's Object File Format): `OFF`, then `#vertices #faces #edges`,
//! the vertex lines, then the face lines `n i_1 ... i_n`.
//!
//! Understood: the keyword variants with per-vertex extras (`COFF`, `NOFF`, `CNOFF`,
//! `STOFF`, ...; the extras after the first three numbers of a vertex line are
//! ignored, as are colours after a face's indices), counts on the keyword line
//! (`OFF 8 6 0`), `#` comments and blank lines anywhere, polygons (fan-triangulated).
//! Not understood, with an error that says so: binary OFF and the `4OFF` / `nOFF`
//! dimension variants. Every error names the file and the line.

use std::path::Path;

use super::error::LoadError;
use super::mesh_data::{push_polygon, MeshData};
use super::mesh_text::{finite, read_bytes, shown, tokens};

/// Reads an OFF file.
///
/// # Errors
/// [`LoadError::Read`] when the file cannot be read, [`LoadError::Format`] naming the
/// line when its content is malformed (bad keyword, counts, numbers, indices, or a file
/// that ends before the announced counts).
pub fn read_off(path: &Path) -> Result<MeshData, LoadError> {
    parse_off(&read_bytes(path)?, path)
}

/// Parses OFF bytes; `path` only names the file in errors.
pub fn parse_off(bytes: &[u8], path: &Path) -> Result<MeshData, LoadError> {
    let err = |line: usize, msg: String| LoadError::format(path, format!("line {line}"), msg);
    // Non-empty lines (after comments) with their 1-based numbers.
    let mut lines = bytes
        .split(|&c| c == b'\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| tokens(l).next().is_some());

    let Some((kline, first)) = lines.next() else {
        return Err(LoadError::format(
            path,
            "file",
            "empty file (expected 'OFF')",
        ));
    };
    let mut words: Vec<&[u8]> = tokens(first).collect();
    let keyword = words.remove(0);
    check_keyword(keyword).map_err(|m| err(kline, m))?;
    if words
        .first()
        .is_some_and(|w| w.eq_ignore_ascii_case(b"BINARY"))
    {
        return Err(err(
            kline,
            "binary OFF is not supported (convert it to ASCII OFF, PLY or OBJ)".into(),
        ));
    }
    // The counts: on the keyword line, else on the next non-empty line.
    let (cline, counts) = if words.is_empty() {
        let Some((l, text)) = lines.next() else {
            return Err(err(
                kline,
                "file ends before the vertex and face counts".into(),
            ));
        };
        (l, tokens(text).collect::<Vec<_>>())
    } else {
        (kline, words)
    };
    if counts.len() < 2 {
        return Err(err(
            cline,
            format!(
                "expected '#vertices #faces #edges', found {} numbers",
                counts.len()
            ),
        ));
    }
    let count = |t: &[u8], what: &str| -> Result<usize, LoadError> {
        std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse::<usize>().ok())
            .ok_or_else(|| {
                err(
                    cline,
                    format!("{what} count '{}' is not a non-negative integer", shown(t)),
                )
            })
    };
    let nv = count(counts[0], "vertex")?;
    let nf = count(counts[1], "face")?;
    if let Some(ne) = counts.get(2) {
        count(ne, "edge")?;
    }
    // Each vertex or face line takes at least 2 bytes: refuse counts the file cannot
    // hold before allocating for them.
    if nv.saturating_add(nf) > bytes.len() / 2 + 1 {
        return Err(err(
            cline,
            format!("counts {nv} vertices and {nf} faces are more than the file holds (truncated file or wrong count)"),
        ));
    }

    let mut mesh = MeshData {
        vertices: Vec::with_capacity(nv),
        faces: Vec::with_capacity(nf),
        degenerate_faces: 0,
    };
    for k in 0..nv {
        let Some((l, text)) = lines.next() else {
            return Err(err(
                bytes.split(|&c| c == b'\n').count(),
                format!("file ends after {k} of {nv} vertices (truncated or wrong count)"),
            ));
        };
        let mut t = tokens(text);
        let mut p = [0.0; 3];
        for (axis, slot) in p.iter_mut().enumerate() {
            let Some(w) = t.next() else {
                return Err(err(
                    l,
                    format!("vertex {k}: expected 3 coordinates, found {axis}"),
                ));
            };
            *slot = finite(w).ok_or_else(|| {
                err(
                    l,
                    format!("vertex {k}: '{}' is not a finite number", shown(w)),
                )
            })?;
        }
        mesh.vertices.push(p);
    }
    let mut poly: Vec<u32> = Vec::new();
    for k in 0..nf {
        let Some((l, text)) = lines.next() else {
            return Err(err(
                bytes.split(|&c| c == b'\n').count(),
                format!("file ends after {k} of {nf} faces (truncated or wrong count)"),
            ));
        };
        let mut t = tokens(text);
        let n = t.next().unwrap_or_default();
        let n = std::str::from_utf8(n)
            .ok()
            .and_then(|s| s.parse::<usize>().ok())
            .ok_or_else(|| {
                err(
                    l,
                    format!(
                        "face {k}: vertex count '{}' is not a non-negative integer",
                        shown(n)
                    ),
                )
            })?;
        poly.clear();
        for m in 0..n {
            let Some(w) = t.next() else {
                return Err(err(
                    l,
                    format!("face {k}: announces {n} vertices, found {m}"),
                ));
            };
            let i = std::str::from_utf8(w)
                .ok()
                .and_then(|s| s.parse::<i64>().ok())
                .ok_or_else(|| {
                    err(
                        l,
                        format!("face {k}: '{}' is not an integer vertex index", shown(w)),
                    )
                })?;
            if i < 0 || i as usize >= nv {
                return Err(err(
                    l,
                    format!("face {k}: vertex index {i} out of range ({nv} vertices)"),
                ));
            }
            poly.push(i as u32);
        }
        push_polygon(&poly, &mut mesh.faces, &mut mesh.degenerate_faces);
    }
    Ok(mesh)
}

/// Checks the keyword: `[ST][C][N][4][n]OFF`, without the dimension variants.
fn check_keyword(k: &[u8]) -> Result<(), String> {
    let s = String::from_utf8_lossy(k);
    let Some(prefix) = s.strip_suffix("OFF") else {
        return Err(format!(
            "expected 'OFF' (or COFF, NOFF, ...), found '{}'",
            shown(k)
        ));
    };
    let rest = prefix.strip_prefix("ST").unwrap_or(prefix);
    let rest = rest.strip_prefix('C').unwrap_or(rest);
    let rest = rest.strip_prefix('N').unwrap_or(rest);
    if rest == "4" || rest == "n" || rest == "4n" {
        return Err(format!(
            "'{s}' (points of other dimensions than 3) is not supported"
        ));
    }
    if !rest.is_empty() {
        return Err(format!(
            "expected 'OFF' (or COFF, NOFF, ...), found '{}'",
            shown(k)
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<MeshData, String> {
        parse_off(text.as_bytes(), Path::new("m.off")).map_err(|e| e.to_string())
    }

    #[test]
    fn cube_with_comments_quads_and_colours() {
        let text = "# a cube\nCOFF\n\n8 6 12\n0 0 0 255 0 0\n1 0 0 255 0 0\n1 1 0 1 1 1\n0 1 0 1 1 1 # c\n0 0 1 1 1 1\n1 0 1 1 1 1\n1 1 1 1 1 1\n0 1 1 1 1 1\n4 0 3 2 1 0.5 0.5 0.5\n4 4 5 6 7\n4 0 1 5 4\n4 2 3 7 6\n4 0 4 7 3\n4 1 2 6 5\n";
        let m = parse(text).unwrap();
        assert_eq!(m.vertices.len(), 8);
        assert_eq!(m.faces.len(), 12);
        assert_eq!(m.faces[0], [0, 3, 2]);
        assert_eq!(m.faces[1], [0, 2, 1]);
        assert_eq!(m.vertices[6], [1.0, 1.0, 1.0]);
        assert_eq!(m.vertices[3], [0.0, 1.0, 0.0]);
        // Counts on the keyword line, a point "face" and CRLF line ends.
        let m = parse("OFF 3 2 0\r\n0 0 0\r\n1 0 0\r\n0 1 1.5e-1\r\n3 0 1 2\r\n1 0\r\n").unwrap();
        assert_eq!((m.faces.len(), m.degenerate_faces), (1, 1));
        assert_eq!(m.vertices[2][2], 0.15);
    }

    #[test]
    fn malformed_input_names_the_line() {
        let cases = [
            ("", "m.off: file: empty file"),
            ("PLY\n", "m.off: line 1: expected 'OFF'"),
            (
                "4OFF\n",
                "m.off: line 1: '4OFF' (points of other dimensions than 3) is not supported",
            ),
            ("OFF BINARY\n", "m.off: line 1: binary OFF is not supported"),
            (
                "OFF\n",
                "m.off: line 1: file ends before the vertex and face counts",
            ),
            (
                "OFF\n3\n",
                "m.off: line 2: expected '#vertices #faces #edges', found 1 numbers",
            ),
            (
                "OFF\n-3 1 0\n",
                "m.off: line 2: vertex count '-3' is not a non-negative integer",
            ),
            ("OFF\n3 1 x\n", "m.off: line 2: edge count 'x'"),
            (
                "OFF\n99999999 1 0\n0 0 0\n",
                "m.off: line 2: counts 99999999 vertices and 1 faces are more than the file holds",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n",
                "m.off: line 4: vertex 1: expected 3 coordinates, found 2",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n",
                "m.off: line 4: vertex 1: 'nan' is not a finite number",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 0\n",
                "m.off: line 5: file ends after 2 of 3 vertices",
            ),
            (
                "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
                "m.off: line 7: file ends after 1 of 2 faces",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
                "m.off: line 6: face 0: vertex index 3 out of range (3 vertices)",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n",
                "m.off: line 6: face 0: vertex index -1 out of range",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n",
                "m.off: line 6: face 0: announces 4 vertices, found 3",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n",
                "m.off: line 6: face 0: '1.5' is not an integer vertex index",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\nthree 0 1 2\n",
                "m.off: line 6: face 0: vertex count 'three'",
            ),
        ];
        for (text, want) in cases {
            let e = parse(text).unwrap_err();
            assert!(e.starts_with(want), "{text:?}: {e}");
            assert_eq!(e.lines().count(), 1);
        }
    }

    #[test]
    fn every_truncation_is_an_error_or_a_mesh_never_a_panic() {
        let text = "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n";
        for cut in 0..text.len() {
            let _ = parse_off(&text.as_bytes()[..cut], Path::new("m.off"));
        }
        let mut bytes = text.as_bytes().to_vec();
        for i in 0..bytes.len() {
            let keep = bytes[i];
            for b in [0u8, b'9', b'-', 0xff, b'\n'] {
                bytes[i] = b;
                let _ = parse_off(&bytes, Path::new("m.off"));
            }
            bytes[i] = keep;
        }
    }
}
