//! What kind of input a file is: by its extension, checked against its first bytes.
//!
//! Extensions lie (a `.txt` that is an XYZ list, a PTX saved as `.pts`, an E57 renamed
//! `.scan`), so [`detect`] reads the first few KiB and trusts the content when it is
//! unambiguous: binary magic numbers (`ply`, `ASTM-E57`, `LASF`), XML with a
//! `MeshLabProject` root, and the shape of the first lines of the text formats.

use std::io::Read;
use std::path::Path;

use super::error::LoadError;

/// A kind of input file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// PLY mesh or point set (`.ply`).
    Ply,
    /// Stanford alignment list (`.conf`).
    Conf,
    /// MeshLab alignment list (`.aln`).
    Aln,
    /// MeshLab project (`.mlp`, XML).
    Mlp,
    /// ASTM E57 (`.e57`): one or more scans with poses.
    E57,
    /// Leica PTX (`.ptx`, ascii): one or more gridded scans with transforms.
    Ptx,
    /// ASPRS LAS or its compressed LAZ (`.las`, `.laz`).
    Las,
    /// Ascii point list (`.xyz`, `.txt`, `.asc`, `.csv`).
    Xyz,
    /// Leica PTS ascii point list with a count line (`.pts`).
    Pts,
}

impl InputKind {
    /// The kind an extension names, `None` when unknown.
    pub fn from_extension(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
        Some(match ext.as_str() {
            "ply" => InputKind::Ply,
            "conf" => InputKind::Conf,
            "aln" => InputKind::Aln,
            "mlp" => InputKind::Mlp,
            "e57" => InputKind::E57,
            "ptx" => InputKind::Ptx,
            "las" | "laz" => InputKind::Las,
            "xyz" | "txt" | "asc" | "csv" => InputKind::Xyz,
            "pts" => InputKind::Pts,
            _ => return None,
        })
    }

    /// True for files that list other files (`.conf`, `.aln`, `.mlp`).
    pub fn is_list(self) -> bool {
        matches!(self, InputKind::Conf | InputKind::Aln | InputKind::Mlp)
    }

    /// Short name for messages.
    pub fn name(self) -> &'static str {
        match self {
            InputKind::Ply => "PLY",
            InputKind::Conf => "Stanford .conf",
            InputKind::Aln => "MeshLab .aln",
            InputKind::Mlp => "MeshLab project",
            InputKind::E57 => "E57",
            InputKind::Ptx => "PTX",
            InputKind::Las => "LAS/LAZ",
            InputKind::Xyz => "XYZ",
            InputKind::Pts => "PTS",
        }
    }

    /// The kind the first bytes of a file show, `None` when they are not conclusive.
    pub fn sniff(head: &[u8]) -> Option<Self> {
        if head.starts_with(b"ply\n") || head.starts_with(b"ply\r\n") {
            return Some(InputKind::Ply);
        }
        if head.starts_with(b"ASTM-E57") {
            return Some(InputKind::E57);
        }
        if head.starts_with(b"LASF") {
            return Some(InputKind::Las);
        }
        let text = std::str::from_utf8(head).ok().or_else(|| {
            // The head may end inside a multi-byte character.
            let e = std::str::from_utf8(head).unwrap_err();
            (e.error_len().is_none())
                .then(|| std::str::from_utf8(&head[..e.valid_up_to()]).ok())
                .flatten()
        })?;
        let trimmed = text.trim_start_matches('\u{feff}').trim_start();
        if trimmed.starts_with('<') {
            return trimmed
                .contains("<MeshLabProject")
                .then_some(InputKind::Mlp);
        }
        // Complete lines only (the head may cut the last one).
        let complete = match text.rfind('\n') {
            Some(i) if text.len() == head.len() => &text[..i],
            _ => text,
        };
        let lines: Vec<Vec<&str>> = complete
            .lines()
            .map(|l| {
                l.split(|c: char| c.is_whitespace() || c == ',' || c == ';')
                    .filter(|w| !w.is_empty())
                    .collect::<Vec<_>>()
            })
            .filter(|w| !w.is_empty())
            .take(12)
            .collect();
        let first = lines.first()?;
        if matches!(first[0], "camera" | "bmesh" | "mesh") {
            return Some(InputKind::Conf);
        }
        let is_int = |w: &str| w.parse::<u64>().is_ok();
        let all_numbers = |ws: &[&str]| ws.iter().all(|w| w.parse::<f64>().is_ok());
        if first.len() == 1 && is_int(first[0]) {
            let second = lines.get(1)?;
            if second.len() == 1 && is_int(second[0]) {
                // PTX: columns, rows, then 4 lines of 3 and 4 lines of 4 numbers.
                let shape: Vec<usize> = lines.iter().skip(2).take(8).map(|l| l.len()).collect();
                if shape.len() < 8 || shape == [3, 3, 3, 3, 4, 4, 4, 4] {
                    return Some(InputKind::Ptx);
                }
                return None;
            }
            if second.len() >= 3 && all_numbers(second) {
                return Some(InputKind::Pts);
            }
            if !all_numbers(second) {
                return Some(InputKind::Aln);
            }
            return None;
        }
        if first.len() >= 3 && all_numbers(first) {
            return Some(InputKind::Xyz);
        }
        None
    }
}

/// How many bytes [`detect`] reads.
const HEAD: usize = 4096;

/// The kind of `path`: its extension's, unless its content clearly says otherwise (then
/// the content's, with a warning). Fails with [`LoadError::Unsupported`] when neither
/// the extension nor the content is known.
pub fn detect(path: &Path, warnings: &mut Vec<String>) -> Result<InputKind, LoadError> {
    let mut head = Vec::with_capacity(HEAD);
    let read = std::fs::File::open(path).and_then(|f| f.take(HEAD as u64).read_to_end(&mut head));
    if let Err(source) = read {
        return Err(LoadError::Read {
            path: path.to_path_buf(),
            source,
        });
    }
    let by_ext = InputKind::from_extension(path);
    let by_content = InputKind::sniff(&head);
    match (by_ext, by_content) {
        (Some(e), Some(c)) if e == c => Ok(e),
        // An XYZ list whose first line is a count reads the same either way.
        (Some(InputKind::Xyz), Some(InputKind::Pts))
        | (Some(InputKind::Pts), Some(InputKind::Xyz)) => Ok(by_ext.unwrap()),
        (Some(e), Some(c)) => {
            warnings.push(format!(
                "{}: the extension says {} but the content is {}; read as {}",
                path.display(),
                e.name(),
                c.name(),
                c.name()
            ));
            Ok(c)
        }
        (Some(e), None) => Ok(e),
        (None, Some(c)) => Ok(c),
        (None, None) => Err(LoadError::Unsupported {
            path: path.to_path_buf(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniffs_each_kind() {
        assert_eq!(
            InputKind::sniff(b"ply\nformat ascii 1.0\n"),
            Some(InputKind::Ply)
        );
        assert_eq!(InputKind::sniff(b"ASTM-E57\0\0"), Some(InputKind::E57));
        assert_eq!(InputKind::sniff(b"LASF\x00\x00"), Some(InputKind::Las));
        assert_eq!(
            InputKind::sniff(b"<!DOCTYPE MeshLabDocument>\n<MeshLabProject>\n"),
            Some(InputKind::Mlp)
        );
        assert_eq!(InputKind::sniff(b"<html></html>"), None);
        assert_eq!(
            InputKind::sniff(b"bmesh a.ply 0 0 0 0 0 0 1\n"),
            Some(InputKind::Conf)
        );
        assert_eq!(
            InputKind::sniff(b"2\na.ply\n#\n1 0 0 0\n"),
            Some(InputKind::Aln)
        );
        assert_eq!(
            InputKind::sniff(b"3\n0.1 0.2 0.3 10\n1 2 3 4\n"),
            Some(InputKind::Pts)
        );
        let ptx =
            b"2\n2\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n0 0 0 0.5\n";
        assert_eq!(InputKind::sniff(ptx), Some(InputKind::Ptx));
        assert_eq!(
            InputKind::sniff(b"0.1 0.2 0.3\n1 2 3\n"),
            Some(InputKind::Xyz)
        );
        assert_eq!(InputKind::sniff(b"1.5,2,3\n"), Some(InputKind::Xyz));
        assert_eq!(InputKind::sniff(b"hello world\n"), None);
        assert_eq!(InputKind::sniff(&[0xff, 0xfe, 0x00]), None);
    }

    #[test]
    fn content_wins_over_a_lying_extension_with_a_warning() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("scan.ply");
        std::fs::write(&p, "0 0 0\n1 0 0\n0 1 0\n").unwrap();
        let mut w = Vec::new();
        assert_eq!(detect(&p, &mut w).unwrap(), InputKind::Xyz);
        assert!(
            w[0].contains("the extension says PLY but the content is XYZ"),
            "{w:?}"
        );
        let q = d.path().join("points.dat");
        std::fs::write(&q, "0 0 0\n1 0 0\n").unwrap();
        let mut w = Vec::new();
        assert_eq!(detect(&q, &mut w).unwrap(), InputKind::Xyz);
        assert!(w.is_empty());
        let r = d.path().join("notes.dat");
        std::fs::write(&r, "hello\n").unwrap();
        assert!(matches!(
            detect(&r, &mut w),
            Err(LoadError::Unsupported { .. })
        ));
    }
}
