//! Which surface extraction turns the corner field into a mesh.

/// Which surface extraction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Extractor {
    /// Marching Cubes (the default).
    #[default]
    MarchingCubes,
    /// Extended Marching Cubes (Kobbelt et al. 2001): an extra vertex on sharp edges
    /// and corners ([`crate::extract::emc`]). In-core only.
    Extended,
}
