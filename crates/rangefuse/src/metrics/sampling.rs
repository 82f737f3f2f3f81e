//! Uniform random points on a triangle surface, weighted by area, seeded and identical
//! for any thread count.

use super::surface::{validate, Surface};
use super::MetricsError;
use crate::linalg::sub;
use crate::parallel;
use crate::random::unit;

/// `count` points (`count by 3`, world units) drawn uniformly from the area of
/// `surface`: a triangle is picked with probability proportional to its area, then a
/// point uniformly inside it by `(1 - sqrt r1) a + sqrt r1 (1 - r2) b + sqrt r1 r2 c`
/// (Osada, Funkhouser, Chazelle, Dobkin, "Shape distributions", ACM TOG 2002,
/// section 4.2). Point `j` depends only on `seed` and `j` (counter-based draws of
/// [`crate::random`]). Empty when the surface has
/// no area (no faces, or only degenerate ones).
///
/// # Errors
/// [`MetricsError::FaceIndex`] or [`MetricsError::NonFinite`] for a malformed surface.
pub fn sample_surface<S: Surface + ?Sized>(
    surface: &S,
    count: usize,
    seed: u64,
) -> Result<Vec<[f64; 3]>, MetricsError> {
    Ok(sample_surface_with_faces(surface, count, seed)?
        .into_iter()
        .map(|(p, _)| p)
        .collect())
}

/// [`sample_surface`] with, for each point, the index of the face it lies on (in the
/// surface's face array): the same points for the same `seed`.
///
/// # Errors
/// As [`sample_surface`].
pub fn sample_surface_with_faces<S: Surface + ?Sized>(
    surface: &S,
    count: usize,
    seed: u64,
) -> Result<Vec<([f64; 3], u32)>, MetricsError> {
    validate(surface)?;
    let faces = surface.faces();
    let mut cumulative = Vec::with_capacity(faces.len());
    let mut total = 0.0f64;
    for f in faces {
        let [a, b, c] = f.map(|i| surface.vertex(i as usize));
        let (u, v) = (sub(b, a), sub(c, a));
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        total += 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        cumulative.push(total);
    }
    if total <= 0.0 || !total.is_finite() {
        return Ok(Vec::new());
    }
    // The face of point j is the first whose cumulative area exceeds x_j (zero-area
    // faces are never picked: their cumulative area equals their predecessor's). The
    // draws are looked up in increasing order, each chunk walking the cumulative areas
    // forward from a binary search: sequential memory access instead of one cache-missing
    // binary search per point, with the same faces as the search of each point alone.
    let mut order: Vec<(u64, usize)> = parallel::map_indexed(count, |j| {
        // x >= 0: the bits of an f64 sort like its value.
        ((unit(seed, 3 * j as u64) * total).to_bits(), j)
    });
    parallel::sort_unstable(&mut order);
    const CHUNK: usize = 4096;
    let last = faces.len() - 1;
    let found: Vec<Vec<(usize, u32)>> = parallel::map_indexed(order.len().div_ceil(CHUNK), |c| {
        let part = &order[c * CHUNK..((c + 1) * CHUNK).min(order.len())];
        let x0 = f64::from_bits(part[0].0);
        let mut t = cumulative.partition_point(|&a| a <= x0);
        part.iter()
            .map(|&(bits, j)| {
                let x = f64::from_bits(bits);
                while t < faces.len() && cumulative[t] <= x {
                    t += 1;
                }
                (j, t.min(last) as u32)
            })
            .collect()
    });
    let mut face_of = vec![0u32; count];
    for (j, t) in found.into_iter().flatten() {
        face_of[j] = t;
    }
    Ok(parallel::map_indexed(count, |j| {
        let t = face_of[j];
        let j = 3 * j as u64;
        let [a, b, c] = faces[t as usize].map(|i| surface.vertex(i as usize));
        let r1 = unit(seed, j + 1).sqrt();
        let r2 = unit(seed, j + 2);
        let (wa, wb, wc) = (1.0 - r1, r1 * (1.0 - r2), r1 * r2);
        ([0, 1, 2].map(|k| wa * a[k] + wb * b[k] + wc * c[k]), t)
    }))
}

/// The vertices used by at least one face (`#U by 3`, in index order): the vertices
/// that lie on the surface.
pub fn referenced_vertices<S: Surface + ?Sized>(surface: &S) -> Vec<[f64; 3]> {
    let n = surface.num_vertices();
    let mut used = vec![false; n];
    for f in surface.faces() {
        for &i in f {
            if let Some(u) = used.get_mut(i as usize) {
                *u = true;
            }
        }
    }
    (0..n)
        .filter(|&i| used[i])
        .map(|i| surface.vertex(i))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::surface::MeshView;
    use super::*;

    #[test]
    fn area_weighted_and_deterministic() {
        // Two squares of areas 1 and 9 in the plane z = 0, x < 1 and x > 2, plus a
        // degenerate face.
        let v = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.0, 0.0],
            [5.0, 0.0, 0.0],
            [5.0, 3.0, 0.0],
            [2.0, 3.0, 0.0],
        ];
        let f = [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7], [0, 1, 1]];
        let view = MeshView::new(&v, &f);
        let n = 20_000;
        let pts = sample_surface(&view, n, 42).unwrap();
        assert_eq!(pts.len(), n);
        let small = pts.iter().filter(|p| p[0] < 1.5).count() as f64 / n as f64;
        // Expected 0.1, standard deviation 0.002.
        assert!((small - 0.1).abs() < 0.01, "{small}");
        // Uniform inside the big square: mean at its centre.
        let big: Vec<_> = pts.iter().filter(|p| p[0] > 1.5).collect();
        let my = big.iter().map(|p| p[1]).sum::<f64>() / big.len() as f64;
        assert!((my - 1.5).abs() < 0.03, "{my}");
        assert!(pts
            .iter()
            .all(|p| p[2] == 0.0 && p[0] >= 0.0 && p[0] <= 5.0));
        let one = parallel::with_threads(1, || sample_surface(&view, n, 42).unwrap());
        assert_eq!(pts, one);
        assert_ne!(pts, sample_surface(&view, n, 43).unwrap());
        // No area: nothing to sample.
        let flat = MeshView::new(&v, &f[4..]);
        assert!(sample_surface(&flat, 10, 1).unwrap().is_empty());
        assert_eq!(referenced_vertices(&flat), vec![v[0], v[1]]);
    }
}
