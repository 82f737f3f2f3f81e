//! Small dense linear algebra (eigen-decomposition, SPD and truncated solves, rotations):
//! the one place that touches `nalgebra`, so the crate can be swapped here alone.

use nalgebra::{DMatrix, DVector, Matrix3, SymmetricEigen};

/// Eigen-decomposition of a symmetric 3x3 matrix (row-major): eigenvalues ascending
/// and the matching unit eigenvectors.
pub fn symmetric_eigen3(m: [[f64; 3]; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
    let a = Matrix3::new(
        m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
    );
    let e = SymmetricEigen::new(a);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| e.eigenvalues[i].total_cmp(&e.eigenvalues[j]));
    let vals = order.map(|i| e.eigenvalues[i]);
    let vecs = order.map(|i| {
        let c = e.eigenvectors.column(i);
        [c[0], c[1], c[2]]
    });
    (vals, vecs)
}

/// Solves `A x = b` for a symmetric positive definite `n x n` matrix `A` (row-major,
/// `n * n` values) by Cholesky factorisation; `None` when `A` is not positive definite
/// (a degenerate system) or a value is not finite.
pub fn solve_spd(a: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let n = b.len();
    if a.len() != n * n || a.iter().chain(b).any(|v| !v.is_finite()) {
        return None;
    }
    let m = DMatrix::from_row_slice(n, n, a);
    let chol = m.cholesky()?;
    let x = chol.solve(&DVector::from_column_slice(b));
    let out: Vec<f64> = x.iter().copied().collect();
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// The minimum-norm least-squares solution of `A x = b` for a symmetric positive
/// semi-definite `n x n` matrix `A` (row-major) restricted to its well-determined
/// directions: eigenvectors whose eigenvalue is below `relative` times the largest are
/// left out (the solution has no component along them). Returns the solution and the
/// number of directions kept; `None` when a value is not finite or `A` is zero.
pub fn solve_truncated(a: &[f64], b: &[f64], relative: f64) -> Option<(Vec<f64>, usize)> {
    let n = b.len();
    if a.len() != n * n || a.iter().chain(b).any(|v| !v.is_finite()) {
        return None;
    }
    let e = SymmetricEigen::new(DMatrix::from_row_slice(n, n, a));
    let top = e.eigenvalues.iter().fold(0.0f64, |m, v| m.max(*v));
    if top <= 0.0 {
        return None;
    }
    let bv = DVector::from_column_slice(b);
    let mut x = DVector::zeros(n);
    let mut kept = 0;
    for k in 0..n {
        let l = e.eigenvalues[k];
        if l > relative * top {
            let v = e.eigenvectors.column(k);
            x += v * (v.dot(&bv) / l);
            kept += 1;
        }
    }
    Some((x.iter().copied().collect(), kept))
}

/// Eigen-decomposition of a symmetric `n x n` matrix (row-major, `n * n` values):
/// the eigenvalues ascending and the matching unit eigenvectors (`n` values each);
/// `None` when the length is not a square or a value is not finite.
pub fn symmetric_eigen(a: &[f64]) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
    let n = (a.len() as f64).sqrt().round() as usize;
    if n * n != a.len() || a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let e = SymmetricEigen::new(DMatrix::from_row_slice(n, n, a));
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| e.eigenvalues[i].total_cmp(&e.eigenvalues[j]));
    let values = order.iter().map(|&i| e.eigenvalues[i]).collect();
    let vectors = order
        .iter()
        .map(|&i| e.eigenvectors.column(i).iter().copied().collect())
        .collect();
    Some((values, vectors))
}

/// Rotation matrix (row-major) of the rotation vector `w` (axis `w / |w|`, angle `|w|`
/// radians), by Rodrigues' formula; the identity for `w = 0`.
pub fn rotation_from_vector(w: [f64; 3]) -> [[f64; 3]; 3] {
    let angle = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    if angle == 0.0 {
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    }
    rotation_about_axis(w.map(|c| c / angle), angle)
}

/// Rotation matrix (row-major) of `angle` radians about the unit `axis` (Rodrigues).
pub fn rotation_about_axis(axis: [f64; 3], angle: f64) -> [[f64; 3]; 3] {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = axis;
    let v = 1.0 - c;
    [
        [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
        [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
        [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_of_diagonal_and_rotated_matrix() {
        let (v, e) = symmetric_eigen3([[3.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]);
        assert_eq!(v, [1.0, 2.0, 3.0]);
        assert!((e[0][1].abs() - 1.0).abs() < 1e-12);
        // Covariance of a plane z = x: smallest eigenvector along (1, 0, -1)/sqrt 2.
        let (v, e) = symmetric_eigen3([[1.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 1.0]]);
        assert!(v[0].abs() < 1e-12);
        assert!((e[0][0] + e[0][2]).abs() < 1e-12 && (e[0][0].abs() - 0.5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn cholesky_solves_and_refuses_indefinite_systems() {
        let a = [4.0, 1.0, 1.0, 3.0];
        let x = solve_spd(&a, &[1.0, 2.0]).unwrap();
        assert!((4.0 * x[0] + x[1] - 1.0).abs() < 1e-12 && (x[0] + 3.0 * x[1] - 2.0).abs() < 1e-12);
        assert!(solve_spd(&[1.0, 2.0, 2.0, 1.0], &[1.0, 1.0]).is_none());
        assert!(solve_spd(&[1.0, f64::NAN, 0.0, 1.0], &[1.0, 1.0]).is_none());
        assert!(solve_spd(&[1.0], &[1.0, 1.0]).is_none());
    }

    #[test]
    fn truncated_solve_leaves_undetermined_directions_at_zero() {
        // x1 is undetermined: the minimum-norm solution keeps it at 0.
        let a = [2.0, 0.0, 0.0, 0.0];
        let (x, kept) = solve_truncated(&a, &[4.0, 0.0], 1e-6).unwrap();
        assert_eq!((x[0], x[1], kept), (2.0, 0.0, 1));
        let (x, kept) = solve_truncated(&[4.0, 1.0, 1.0, 3.0], &[1.0, 2.0], 1e-6).unwrap();
        assert_eq!(kept, 2);
        assert!((4.0 * x[0] + x[1] - 1.0).abs() < 1e-12);
        assert!(solve_truncated(&[0.0; 4], &[1.0, 1.0], 1e-6).is_none());
        let (values, vectors) = symmetric_eigen(&[4.0, 1.0, 1.0, 4.0]).unwrap();
        assert!((values[0] - 3.0).abs() < 1e-12 && (values[1] - 5.0).abs() < 1e-12);
        assert!((vectors[1][0] - vectors[1][1]).abs() < 1e-12);
        assert!(symmetric_eigen(&[1.0, 2.0]).is_none());
    }

    #[test]
    fn rotation_vector_turns_by_its_length() {
        let r = rotation_from_vector([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        // x goes to y.
        assert!((r[1][0] - 1.0).abs() < 1e-15 && r[0][0].abs() < 1e-15);
        assert_eq!(rotation_from_vector([0.0; 3])[1], [0.0, 1.0, 0.0]);
    }
}
