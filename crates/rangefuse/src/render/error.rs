//! Why a picture could not be made.

use thiserror::Error;

use crate::io::WriteError;

/// Errors of the renderer. Each message is one line that says what to change.
#[derive(Debug, Error)]
pub enum RenderError {
    /// There is nothing to draw (no point, no triangle, or only non-finite positions).
    #[error("nothing to render: {0}")]
    Empty(&'static str),
    /// The image size is out of range (each side 16 to 16384 pixels, and large enough
    /// for the views and the legend asked for).
    #[error("image size {width}x{height}: {reason}")]
    Size {
        /// Width asked for, pixels.
        width: usize,
        /// Height asked for, pixels.
        height: usize,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A per-vertex array does not have one entry per vertex.
    #[error("{what} has {got} entries for {expected} vertices")]
    Length {
        /// Which array.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The number of vertices.
        expected: usize,
    },
    /// A triangle names a vertex that does not exist.
    #[error("triangle {face} refers to vertex {index}, but there are {vertices} vertices")]
    FaceIndex {
        /// Triangle number.
        face: usize,
        /// The bad index.
        index: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// A view could not be understood.
    #[error("view '{0}': expected front, back, left, side (right), top, bottom or 'azimuth,elevation' in degrees")]
    View(String),
    /// A parameter is out of range.
    #[error("parameter {name} = {value}: {expected}")]
    Param {
        /// The parameter (as the CLI flag is called).
        name: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        expected: &'static str,
    },
    /// The PNG encoder failed (should not happen for a valid image).
    #[error("PNG encoding failed: {0}")]
    Encode(String),
    /// Bytes that are not a PNG this module reads (8-bit grey, grey+alpha, RGB or RGBA).
    #[error("not a readable PNG: {0}")]
    Decode(String),
    /// The picture could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
}
