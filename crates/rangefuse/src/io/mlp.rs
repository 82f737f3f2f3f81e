//! MeshLab projects (`.mlp`): XML naming mesh files with their 4x4 matrices. The one
//! file that uses the `roxmltree` XML crate.
//!
//! ```xml
//! <!DOCTYPE MeshLabDocument>
//! <MeshLabProject>
//!  <MeshGroup>
//!   <MLMesh label="scan1" filename="scan1.ply" visible="1">
//!    <MLMatrix44>
//! 1 0 0 0
//! 0 1 0 0
//! 0 0 1 0
//! 0 0 0 1
//! </MLMatrix44>
//!   </MLMesh>
//!  </MeshGroup>
//! </MeshLabProject>
//! ```
//!
//! The matrix is row-major and maps the mesh to the project frame (as in `.aln`).
//! File names are relative to the project's folder. Meshes marked `visible="0"` are
//! read all the same (hidden is a viewing choice, not a statement about the data).
//! Raster layers (photos) are ignored.

use std::path::Path;

use super::align::{resolve, AlignedScan, Alignment};
use super::error::LoadError;
use crate::scan::Transform;

/// Parses a MeshLab project.
pub fn read_mlp(path: &Path) -> Result<Alignment, LoadError> {
    let text = super::align::read_text(path)?;
    parse_mlp(&text, path)
}

/// Parses the text of a MeshLab project; `path` names it in messages and is the folder
/// its file names are relative to.
pub fn parse_mlp(text: &str, path: &Path) -> Result<Alignment, LoadError> {
    // MeshLab writes `<!DOCTYPE MeshLabDocument>`; a DTD must be allowed explicitly.
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, opts).map_err(|e| {
        let p = e.pos();
        LoadError::format(
            path,
            format!("line {}", p.row),
            format!("not well-formed XML: {e}"),
        )
    })?;
    let line_of = |n: roxmltree::Node| doc.text_pos_at(n.range().start).row as usize;
    let root = doc.root_element();
    if root.tag_name().name() != "MeshLabProject" {
        return Err(LoadError::format(
            path,
            format!("line {}", line_of(root)),
            format!(
                "root element is <{}>, expected <MeshLabProject>",
                root.tag_name().name()
            ),
        ));
    }
    let mut out = Alignment::default();
    for (k, mesh) in root
        .descendants()
        .filter(|n| n.has_tag_name("MLMesh"))
        .enumerate()
    {
        let line = line_of(mesh);
        let at = format!("line {line}");
        let what = format!("MLMesh {}", k + 1);
        let name = mesh.attribute("filename").ok_or_else(|| {
            LoadError::format(path, &at, format!("{what} has no filename attribute"))
        })?;
        let transform = match mesh.children().find(|n| n.has_tag_name("MLMatrix44")) {
            None => Transform::identity(),
            Some(m) => {
                let mat_at = format!("line {}", line_of(m));
                let body = m.text().unwrap_or("");
                let mut v = Vec::with_capacity(16);
                for w in body.split_whitespace() {
                    match w.parse::<f64>() {
                        Ok(x) if x.is_finite() => v.push(x),
                        _ => {
                            return Err(LoadError::format(
                                path,
                                &mat_at,
                                format!("MLMatrix44 of {name}: '{w}' is not a finite number"),
                            ))
                        }
                    }
                }
                let arr: [f64; 16] = v.as_slice().try_into().map_err(|_| {
                    LoadError::format(
                        path,
                        &mat_at,
                        format!(
                            "MLMatrix44 of {name}: expected 16 numbers, found {}",
                            v.len()
                        ),
                    )
                })?;
                Transform::from_row_major(&arr)
            }
        };
        out.scans.push(AlignedScan {
            path: resolve(path, name),
            transform,
            line,
            weight: None,
        });
    }
    if out.scans.is_empty() {
        return Err(LoadError::format(
            path,
            format!("line {}", line_of(root)),
            "the project names no mesh (no MLMesh element)",
        ));
    }
    Ok(out)
}

/// The text of a MeshLab project naming `scans` (file names as given).
pub fn mlp_text(scans: &[(String, Transform)]) -> String {
    let mut s = String::from("<!DOCTYPE MeshLabDocument>\n<MeshLabProject>\n <MeshGroup>\n");
    for (name, t) in scans {
        let esc = name
            .replace('&', "&amp;")
            .replace('"', "&quot;")
            .replace('<', "&lt;");
        s.push_str(&format!(
            "  <MLMesh label=\"{esc}\" filename=\"{esc}\" visible=\"1\">\n   <MLMatrix44>\n"
        ));
        for row in t.m {
            s.push_str(&format!("{} {} {} {} \n", row[0], row[1], row[2], row[3]));
        }
        s.push_str("</MLMatrix44>\n  </MLMesh>\n");
    }
    s.push_str(" </MeshGroup>\n <RasterGroup/>\n</MeshLabProject>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_meshes_and_matrices() {
        let d = tempfile::tempdir().unwrap();
        let t = Transform::from_conf([1.0, 2.0, 3.0], [0.1, 0.2, 0.3, 0.9]);
        let p = d.path().join("p.mlp");
        std::fs::write(
            &p,
            mlp_text(&[
                ("a.ply".into(), Transform::identity()),
                ("sub/b & c.e57".into(), t),
            ]),
        )
        .unwrap();
        let a = read_mlp(&p).unwrap();
        assert_eq!(a.scans.len(), 2);
        assert_eq!(a.scans[1].path, d.path().join("sub/b & c.e57"));
        assert_eq!(a.scans[0].line, 4);
        for (x, y) in a.scans[1]
            .transform
            .to_row_major()
            .iter()
            .zip(t.to_row_major())
        {
            assert!((x - y).abs() < 1e-15);
        }
    }

    #[test]
    fn errors_name_the_line() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("e.mlp");
        std::fs::write(&p, "<MeshLabProject>\n<MeshGroup>\n<MLMesh filename=\"a.ply\">\n<MLMatrix44>1 0 0</MLMatrix44></MLMesh></MeshGroup></MeshLabProject>").unwrap();
        let e = read_mlp(&p).unwrap_err().to_string();
        assert!(
            e.ends_with("e.mlp: line 4: MLMatrix44 of a.ply: expected 16 numbers, found 3"),
            "{e}"
        );
        std::fs::write(
            &p,
            "<MeshLabProject>\n<MeshGroup>\n<MLMesh label=\"x\"/>\n</MeshGroup></MeshLabProject>",
        )
        .unwrap();
        let e = read_mlp(&p).unwrap_err().to_string();
        assert!(
            e.ends_with("e.mlp: line 3: MLMesh 1 has no filename attribute"),
            "{e}"
        );
        std::fs::write(&p, "<MeshLabProject>\n<MeshGroup>\n</MeshLabProject>").unwrap();
        let e = read_mlp(&p).unwrap_err().to_string();
        assert!(e.contains("e.mlp: line 3: not well-formed XML"), "{e}");
        std::fs::write(&p, "<Other/>").unwrap();
        let e = read_mlp(&p).unwrap_err().to_string();
        assert!(e.contains("expected <MeshLabProject>"), "{e}");
    }
}
