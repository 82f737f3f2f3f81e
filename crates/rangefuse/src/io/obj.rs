//! Wavefront OBJ reader: the geometry of `v` and `f` statements.
//!
//! Understood: `v x y z` (extra numbers, a `w` or the vertex colours some exporters
//! write, are ignored), `f` with any of the forms `v`, `v/vt`, `v//vn`, `v/vt/vn`,
//! 1-based and negative (relative to the vertices read so far) indices, polygons
//! (fan-triangulated), `#` comments, `\` line continuations, CRLF line ends. Every
//! other statement (`vt`, `vn`, `g`, `o`, `s`, `usemtl`, `mtllib`, `l`, `p`, ...) is
//! skipped. Every error names the file and the line.

use std::path::Path;

use super::error::LoadError;
use super::mesh_data::{push_polygon, MeshData};
use super::mesh_text::{finite, read_bytes, shown, tokens};

/// Reads an OBJ file.
///
/// # Errors
/// [`LoadError::Read`] when the file cannot be read, [`LoadError::Format`] naming the
/// line when a `v` or `f` statement is malformed or an index is out of range.
pub fn read_obj(path: &Path) -> Result<MeshData, LoadError> {
    parse_obj(&read_bytes(path)?, path)
}

/// Parses OBJ bytes; `path` only names the file in errors.
pub fn parse_obj(bytes: &[u8], path: &Path) -> Result<MeshData, LoadError> {
    let err = |line: usize, msg: String| LoadError::format(path, format!("line {line}"), msg);
    let mut mesh = MeshData::default();
    // Faces as (line, first index into `corners`, count): indices are checked once the
    // vertex count is known, since a face may name a vertex defined after it.
    let mut corners: Vec<i64> = Vec::new();
    let mut polys: Vec<(usize, usize, usize)> = Vec::new();
    let mut joined: Vec<u8> = Vec::new();
    let mut raw = bytes.split(|&c| c == b'\n').enumerate();
    while let Some((i, mut line)) = raw.next() {
        let number = i + 1;
        // Continuations: a line ending in `\` goes on with the next.
        if trim_end(line).ends_with(b"\\") {
            joined.clear();
            loop {
                let t = trim_end(line);
                if let Some(body) = t.strip_suffix(b"\\") {
                    joined.extend_from_slice(body);
                    joined.push(b' ');
                    match raw.next() {
                        Some((_, next)) => line = next,
                        None => break,
                    }
                } else {
                    joined.extend_from_slice(t);
                    break;
                }
            }
            line = &joined;
        }
        let mut t = tokens(line);
        match t.next() {
            Some(b"v") => {
                let mut p = [0.0; 3];
                for (axis, slot) in p.iter_mut().enumerate() {
                    let Some(w) = t.next() else {
                        return Err(err(
                            number,
                            format!(
                                "vertex {}: expected 3 coordinates, found {axis}",
                                mesh.vertices.len() + 1
                            ),
                        ));
                    };
                    *slot = finite(w).ok_or_else(|| {
                        err(
                            number,
                            format!(
                                "vertex {}: '{}' is not a finite number",
                                mesh.vertices.len() + 1,
                                shown(w)
                            ),
                        )
                    })?;
                }
                mesh.vertices.push(p);
            }
            Some(b"f") => {
                let first = corners.len();
                for w in t {
                    let v = w.split(|&c| c == b'/').next().unwrap_or_default();
                    let idx = std::str::from_utf8(v)
                        .ok()
                        .and_then(|s| s.parse::<i64>().ok())
                        .ok_or_else(|| {
                            err(
                                number,
                                format!("face: '{}' is not a vertex index", shown(w)),
                            )
                        })?;
                    let resolved = match idx {
                        0 => {
                            return Err(err(
                                number,
                                "face: vertex index 0 (OBJ indices start at 1)".into(),
                            ))
                        }
                        i if i < 0 => {
                            let r = mesh.vertices.len() as i64 + i;
                            if r < 0 {
                                return Err(err(
                                    number,
                                    format!("face: relative vertex index {i} points before the first vertex ({} read so far)", mesh.vertices.len()),
                                ));
                            }
                            r
                        }
                        i => i - 1,
                    };
                    corners.push(resolved);
                }
                polys.push((number, first, corners.len() - first));
            }
            _ => {}
        }
    }
    let nv = mesh.vertices.len();
    let mut poly: Vec<u32> = Vec::new();
    for &(line, first, n) in &polys {
        poly.clear();
        for &c in &corners[first..first + n] {
            if c as usize >= nv || c > u32::MAX as i64 {
                return Err(err(
                    line,
                    format!("face: vertex index {} out of range ({nv} vertices)", c + 1),
                ));
            }
            poly.push(c as u32);
        }
        push_polygon(&poly, &mut mesh.faces, &mut mesh.degenerate_faces);
    }
    Ok(mesh)
}

fn trim_end(l: &[u8]) -> &[u8] {
    let end = l
        .iter()
        .rposition(|c| !c.is_ascii_whitespace())
        .map_or(0, |e| e + 1);
    &l[..end]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<MeshData, String> {
        parse_obj(text.as_bytes(), Path::new("m.obj")).map_err(|e| e.to_string())
    }

    #[test]
    fn forms_of_indices_polygons_and_skipped_statements() {
        let text = "# quad\r\nmtllib a.mtl\r\no quad\r\nv 0 0 0 1.0\r\nv 1 0 0\r\nv 1 1 0 0.5 0.5 0.5\r\nv 0 1 0\r\nvt 0 0\r\nvn 0 0 1\r\nusemtl m\r\ns off\r\nf 1/1/1 2/1/1 3//1 4\r\nf -4 -2 \\\r\n -1\r\nl 1 2\r\nf 1 2\r\n";
        let m = parse(text).unwrap();
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
        assert_eq!(m.degenerate_faces, 1);
        assert_eq!(m.vertices[2], [1.0, 1.0, 0.0]);
        // A face may name a vertex defined after it.
        let m = parse("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
        assert_eq!(m.faces, vec![[0, 1, 2]]);
        assert_eq!(parse("").unwrap(), MeshData::default());
    }

    #[test]
    fn malformed_input_names_the_line() {
        let cases = [
            ("v 0 0\n", "m.obj: line 1: vertex 1: expected 3 coordinates, found 2"),
            ("v 0 0 0\nv 0 x 0\n", "m.obj: line 2: vertex 2: 'x' is not a finite number"),
            ("v 0 0 inf\n", "m.obj: line 1: vertex 1: 'inf' is not a finite number"),
            ("v 0 0 0\nf 1 a 1\n", "m.obj: line 2: face: 'a' is not a vertex index"),
            ("v 0 0 0\nf 1 0 1\n", "m.obj: line 2: face: vertex index 0 (OBJ indices start at 1)"),
            ("v 0 0 0\nf 1 -2 1\n", "m.obj: line 2: face: relative vertex index -2 points before the first vertex (1 read so far)"),
            ("v 0 0 0\nv 0 0 0\nv 0 0 0\n\nf 1 2 4\n", "m.obj: line 5: face: vertex index 4 out of range (3 vertices)"),
            ("v 0 0 0\nf 1 1 99999999999\n", "m.obj: line 2: face: vertex index 99999999999 out of range"),
        ];
        for (text, want) in cases {
            let e = parse(text).unwrap_err();
            assert!(e.starts_with(want), "{text:?}: {e}");
            assert_eq!(e.lines().count(), 1);
        }
    }

    #[test]
    fn every_truncation_and_corruption_is_handled() {
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1/2/3 2 3\nf -4 -2 \\\n-1\n";
        for cut in 0..text.len() {
            let _ = parse_obj(&text.as_bytes()[..cut], Path::new("m.obj"));
        }
        let mut bytes = text.as_bytes().to_vec();
        for i in 0..bytes.len() {
            let keep = bytes[i];
            for b in [0u8, b'9', b'-', 0xff, b'\n', b'\\', b'/'] {
                bytes[i] = b;
                let _ = parse_obj(&bytes, Path::new("m.obj"));
            }
            bytes[i] = keep;
        }
    }
}
