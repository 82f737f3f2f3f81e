//! The PLY header of the merged mesh, written before its vertices once the counts are
//! known. It must match [`crate::io::ply::write_mesh`] byte for byte, since the streamed
//! merge promises the in-core output (tested).

/// PLY header of the mesh [`crate::io::ply::write_mesh`] writes (binary little endian,
/// position, normal, quality, the feature mark when `features` as the in-core command
/// writes it, the colour when `colors`, triangles).
pub(super) fn header(
    vertices: usize,
    faces: usize,
    f64_positions: bool,
    features: bool,
    colors: bool,
) -> String {
    let pty = if f64_positions { "double" } else { "float" };
    let mut h = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by rangefuse\nelement vertex {vertices}\nproperty {pty} x\nproperty {pty} y\nproperty {pty} z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float quality\n"
    );
    if features {
        h.push_str("property float feature\n");
    }
    if colors {
        h.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    if faces > 0 {
        h.push_str(&format!(
            "element face {faces}\nproperty list uchar int vertex_indices\n"
        ));
    }
    h.push_str("end_header\n");
    h
}
