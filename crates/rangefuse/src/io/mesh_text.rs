//! Token-level reading of the text mesh formats (OFF, OBJ): whole-file reads, the
//! whitespace tokens of a line (`#` comments dropped), numbers and tokens for error
//! messages.

use std::path::Path;

use super::error::LoadError;

/// Reads a whole file, mapping failures to [`LoadError::Read`].
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, LoadError> {
    std::fs::read(path).map_err(|source| LoadError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// Whitespace-separated tokens of one line (ASCII whitespace; a `#` starts a comment).
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    let end = line.iter().position(|&c| c == b'#').unwrap_or(line.len());
    line[..end]
        .split(|c| c.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

/// A token shown in an error message: at most 40 characters, lossy UTF-8.
pub(crate) fn shown(t: &[u8]) -> String {
    String::from_utf8_lossy(&t[..t.len().min(40)]).into_owned()
}

/// A finite f64 from a token.
pub(crate) fn finite(t: &[u8]) -> Option<f64> {
    std::str::from_utf8(t)
        .ok()?
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
}
