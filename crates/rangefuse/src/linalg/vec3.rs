//! 3-vector arithmetic on `[f64; 3]` / `[f32; 3]` arrays.
//!
//! One definition of each helper, so every stage computes a dot or cross product with
//! the same operation order (results are bit-identical wherever they are used). The
//! `f32` forms compute in `f32` throughout; mixed forms say where they widen or narrow.

/// Dot product `a . b`, summed in the order x, y, z.
#[inline]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Difference `a - b`.
#[inline]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Cross product `a x b`.
#[inline]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean distance `|a - b|`.
#[inline]
pub fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// `a` scaled to unit length; `a` itself when its length is 0 or not finite.
#[inline]
pub fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    if n > 0.0 && n.is_finite() {
        a.map(|c| c / n)
    } else {
        a
    }
}

/// `v / |v|`, or `None` for a zero or non-finite vector.
#[inline]
pub fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (l > 0.0 && l.is_finite()).then(|| v.map(|x| x / l))
}

/// Dot product of `f32` vectors, computed in `f32`.
#[inline]
pub fn dot32(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product of `f32` vectors, computed in `f32`.
#[inline]
pub fn cross32(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Difference `a - b` of `f32` points, each coordinate widened to `f64` before
/// subtracting (no `f32` rounding of the difference).
#[inline]
pub fn sub_widened(a: [f32; 3], b: [f32; 3]) -> [f64; 3] {
    [
        a[0] as f64 - b[0] as f64,
        a[1] as f64 - b[1] as f64,
        a[2] as f64 - b[2] as f64,
    ]
}

/// The unit vector along `v`, divided in `f64` and then narrowed to `f32`; `None` when
/// the length is 0 or not finite (a stored normal must be a real direction).
#[inline]
pub fn unit_f32(v: [f64; 3]) -> Option<[f32; 3]> {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (l > 0.0 && l.is_finite()).then(|| [(v[0] / l) as f32, (v[1] / l) as f32, (v[2] / l) as f32])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_and_normalisation() {
        let (x, y) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert_eq!(cross(x, y), [0.0, 0.0, 1.0]);
        assert_eq!(dot(sub([3.0, 4.0, 0.0], [0.0; 3]), x), 3.0);
        assert_eq!(normalize([3.0, 4.0, 0.0]), [0.6, 0.8, 0.0]);
        assert_eq!(normalize([0.0; 3]), [0.0; 3]);
        assert_eq!(unit_f32([0.0; 3]), None);
        assert_eq!(unit_f32([0.0, 2.0, 0.0]), Some([0.0, 1.0, 0.0]));
        assert_eq!(distance([0.0; 3], [3.0, 4.0, 0.0]), 5.0);
        assert_eq!(cross32([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]);
        assert_eq!(dot32([1.0, 2.0, 3.0], [1.0, 1.0, 1.0]), 6.0);
        assert_eq!(sub_widened([1.0, 2.0, 3.0], [1.0; 3]), [0.0, 1.0, 2.0]);
    }
}
