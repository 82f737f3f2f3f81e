//! Distances between two surfaces, both ways (accuracy and completeness, Chamfer and
//! Hausdorff), and from a point set to a surface.
//!
//! The measures are those of multi-view stereo benchmarks (Seitz, Curless, Diebel,
//! Scharstein, Szeliski, "A comparison and evaluation of multi-view stereo
//! reconstruction algorithms", CVPR 2006, section 5.1; Knapitsch et al., "Tanks and
//! Temples", ACM TOG 2017): *accuracy* is how far our surface lies from the reference
//! (distances from points of ours to the reference surface), *completeness* how much
//! of the reference ours covers (distances from points of the reference to our
//! surface). Each surface is represented by uniform, area-weighted random points on
//! its triangles (and, when asked, its vertices used by faces too) ([`sample_surface`](super::sample_surface)); each distance is
//! the exact distance to the other surface's triangles ([`MeshDistance`]).
//!
//! Besides the distances: the F-score at a threshold `tau` (Knapitsch et al. 2017,
//! section 4: precision, the fraction of our samples within `tau` of the reference;
//! recall, the fraction of the reference's samples within `tau` of ours; their harmonic
//! mean), and the normal consistency (Mescheder, Oechsle, Niemeyer, Nowozin, Geiger,
//! "Occupancy networks", CVPR 2019, section 4: the mean absolute cosine between the
//! normal at a sample and the normal of the other surface at its nearest point; 1 for
//! parallel surfaces), taken over the random samples both ways, which lie inside
//! triangles (a vertex has no single normal).
//!
//! All lengths are in the world units of the inputs (metres for the Stanford scans),
//! and both surfaces must be in the same frame. Results are identical for any thread
//! count.

use super::mesh_distance::MeshDistance;
use super::sampling::{referenced_vertices, sample_surface_with_faces};
use super::stats::DistanceStats;
use super::surface::{faces_diagonal, Position, Surface};
use super::MetricsError;

/// Parameters of a surface comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareParams {
    /// Area-uniform random points drawn on each surface. Default
    /// 200 000 per side, which leaves the rank of a percentile uncertain by at most
    /// `sqrt(0.25 / 200 000)`, about 0.1 %.
    pub samples: usize,
    /// Measure from the vertices (used by faces) too. They guarantee that every part
    /// of a surface is measured, however small its area (a stray sliver far away
    /// shows in the Hausdorff distance), but they are not area-uniform: where a mesh
    /// is finely tessellated they outweigh the random points. Default false: the
    /// statistics are purely area-uniform, as the distances between two surfaces
    /// should be (each point stands for the same area whatever the tessellation).
    pub vertices: bool,
    /// Seed of the random points. Default 0x5eed.
    pub seed: u64,
    /// Threshold of [`DistanceStats::far_fraction`] and of the F-score, world units;
    /// `None` (the default) means 1 % of the diagonal of the reference's bounding box.
    pub far: Option<f64>,
}

impl Default for CompareParams {
    fn default() -> Self {
        CompareParams {
            samples: 200_000,
            vertices: false,
            seed: 0x5eed,
            far: None,
        }
    }
}

/// The two-way comparison of a surface with a reference. World units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// Distances from the samples of our surface to the reference surface.
    pub accuracy: DistanceStats,
    /// Distances from the samples of the reference to our surface.
    pub completeness: DistanceStats,
    /// `(accuracy.mean + completeness.mean) / 2`: the symmetric Chamfer distance (mean,
    /// not squared).
    pub chamfer: f64,
    /// `max(accuracy.max, completeness.max)`: the symmetric Hausdorff distance between
    /// the samples and the surfaces.
    pub hausdorff: f64,
    /// The F-score's threshold `tau` (world units): the `far` of both statistics.
    pub threshold: f64,
    /// Fraction (0 to 1) of our samples within `threshold` of the reference.
    pub precision: f64,
    /// Fraction (0 to 1) of the reference's samples within `threshold` of ours.
    pub recall: f64,
    /// `2 precision recall / (precision + recall)`; 0 when both are 0 or one side has
    /// no sample (NaN when neither has).
    pub fscore: f64,
    /// Mean `|n . n'|` over the random samples of both surfaces (see the module docs);
    /// NaN without samples.
    pub normal_consistency: f64,
}

/// A reference surface prepared for comparisons: its distance hierarchy and samples,
/// built once for comparing many surfaces or point sets with it.
#[derive(Debug, Clone)]
pub struct Comparer {
    reference: MeshDistance,
    /// Unit normal of each reference face (zero for a degenerate one).
    normals: Vec<[f64; 3]>,
    samples: Vec<[f64; 3]>,
    /// Face of each random sample: `samples[vertices + j]` lies on `sample_faces[j]`.
    sample_faces: Vec<u32>,
    far: f64,
    params: CompareParams,
}

impl Comparer {
    /// Prepares `reference` (sampled with `params.samples` random points and
    /// `params.seed`).
    ///
    /// # Errors
    /// [`MetricsError::FaceIndex`] or [`MetricsError::NonFinite`] for a malformed
    /// reference; [`MetricsError::Param`] when `params.far` is negative or not finite.
    pub fn new<S: Surface + ?Sized>(
        reference: &S,
        params: &CompareParams,
    ) -> Result<Self, MetricsError> {
        Self::build(reference, params, true)
    }

    fn build<S: Surface + ?Sized>(
        reference: &S,
        params: &CompareParams,
        sample: bool,
    ) -> Result<Self, MetricsError> {
        let distance = MeshDistance::new(reference)?;
        let far = resolve_far(reference, params.far)?;
        let (samples, sample_faces) = if sample {
            surface_samples(reference, params)?
        } else {
            (Vec::new(), Vec::new())
        };
        Ok(Comparer {
            reference: distance,
            normals: face_normals(reference),
            samples,
            sample_faces,
            far,
            params: params.clone(),
        })
    }

    /// The far threshold in use, world units.
    pub fn far(&self) -> f64 {
        self.far
    }

    /// The reference's distance hierarchy.
    pub fn reference(&self) -> &MeshDistance {
        &self.reference
    }

    /// Compares `ours` with the reference, sampling `ours` with the same parameters.
    /// A surface without faces gives NaN accuracy (nothing to sample) and infinite
    /// completeness.
    ///
    /// # Errors
    /// [`MetricsError::FaceIndex`] or [`MetricsError::NonFinite`] for a malformed
    /// `ours`.
    pub fn compare<S: Surface + ?Sized>(&self, ours: &S) -> Result<Comparison, MetricsError> {
        let ours_distance = MeshDistance::new(ours)?;
        let ours_normals = face_normals(ours);
        let (ours_samples, ours_faces) = surface_samples(ours, &self.params)?;
        let (acc, acc_cos) = one_way(
            &self.reference,
            &self.normals,
            &ours_samples,
            &ours_faces,
            &ours_normals,
        );
        let (comp, comp_cos) = one_way(
            &ours_distance,
            &ours_normals,
            &self.samples,
            &self.sample_faces,
            &self.normals,
        );
        let accuracy = DistanceStats::from_distances(&acc, self.far);
        let completeness = DistanceStats::from_distances(&comp, self.far);
        let precision = 1.0 - accuracy.far_fraction;
        let recall = 1.0 - completeness.far_fraction;
        let fscore = if precision.is_nan() && recall.is_nan() {
            f64::NAN
        } else {
            // A side without samples scores 0 (an empty mesh covers nothing).
            let (p, r) = (precision.max(0.0), recall.max(0.0));
            if p + r > 0.0 {
                2.0 * p * r / (p + r)
            } else {
                0.0
            }
        };
        let (cos_sum, cos_n) = (acc_cos.0 + comp_cos.0, acc_cos.1 + comp_cos.1);
        Ok(Comparison {
            accuracy,
            completeness,
            chamfer: 0.5 * (accuracy.mean + completeness.mean),
            hausdorff: accuracy.max.max(completeness.max),
            threshold: self.far,
            precision,
            recall,
            fscore,
            normal_consistency: if cos_n > 0 {
                cos_sum / cos_n as f64
            } else {
                f64::NAN
            },
        })
    }

    /// Distances from `points` (`#P by 3`, f32 or f64, world units; e.g. the raw scan
    /// samples) to the reference surface: one direction only, an accuracy.
    ///
    /// # Errors
    /// [`MetricsError::NonFinite`] when a point is NaN or infinite.
    pub fn compare_points<P: Position>(&self, points: &[P]) -> Result<DistanceStats, MetricsError> {
        if let Some(i) = points
            .iter()
            .position(|p| !p.to_f64().iter().all(|c| c.is_finite()))
        {
            return Err(MetricsError::NonFinite {
                what: "point",
                index: i,
            });
        }
        Ok(DistanceStats::from_distances(
            &self.reference.distances(points),
            self.far,
        ))
    }
}

/// Compares surface `ours` with surface `reference` both ways: a one-off [`Comparer`].
/// Same errors as [`Comparer::new`] and [`Comparer::compare`].
pub fn compare<A: Surface + ?Sized, B: Surface + ?Sized>(
    ours: &A,
    reference: &B,
    params: &CompareParams,
) -> Result<Comparison, MetricsError> {
    Comparer::new(reference, params)?.compare(ours)
}

/// Distances from `points` (`#P by 3`, world units) to surface `reference`, one
/// direction; `far` as in [`CompareParams::far`]. Same errors as [`Comparer::new`] and
/// [`Comparer::compare_points`].
pub fn compare_points<P: Position, B: Surface + ?Sized>(
    points: &[P],
    reference: &B,
    far: Option<f64>,
) -> Result<DistanceStats, MetricsError> {
    let params = CompareParams {
        far,
        ..CompareParams::default()
    };
    Comparer::build(reference, &params, false)?.compare_points(points)
}

/// The vertices used by faces (when `params.vertices`), then `params.samples` random
/// points; and the face of each random point.
fn surface_samples<S: Surface + ?Sized>(
    s: &S,
    params: &CompareParams,
) -> Result<(Vec<[f64; 3]>, Vec<u32>), MetricsError> {
    let mut out = if params.vertices {
        referenced_vertices(s)
    } else {
        Vec::new()
    };
    let random = sample_surface_with_faces(s, params.samples, params.seed)?;
    out.reserve(random.len());
    let mut faces = Vec::with_capacity(random.len());
    for (p, f) in random {
        out.push(p);
        faces.push(f);
    }
    Ok((out, faces))
}

/// Unit normal of every face (`#F by 3`; zero for a degenerate face).
fn face_normals<S: Surface + ?Sized>(s: &S) -> Vec<[f64; 3]> {
    let n = s.num_vertices();
    crate::parallel::map_slice(s.faces(), |f| {
        if f.iter().any(|&i| i as usize >= n) {
            return [0.0; 3];
        }
        let [a, b, c] = f.map(|i| s.vertex(i as usize));
        let u = [0, 1, 2].map(|k| b[k] - a[k]);
        let v = [0, 1, 2].map(|k| c[k] - a[k]);
        let m = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let l = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
        if l > 0.0 && l.is_finite() {
            m.map(|x| x / l)
        } else {
            [0.0; 3]
        }
    })
}

/// Distances from `samples` to the surface `to` (normals `to_normals`), and the sum and
/// count of `|cos|` between the normals of the random samples (the last
/// `sample_faces.len()` of `samples`, on faces with normals `from_normals`) and the
/// normals at their nearest points. Pairs where either normal is zero are left out.
fn one_way(
    to: &MeshDistance,
    to_normals: &[[f64; 3]],
    samples: &[[f64; 3]],
    sample_faces: &[u32],
    from_normals: &[[f64; 3]],
) -> (Vec<f64>, (f64, usize)) {
    let closest = to.closest_all(samples);
    let distances: Vec<f64> = closest
        .iter()
        .zip(samples)
        .map(|(c, q)| match c {
            Some(c) => c.distance,
            None if !q.iter().all(|v| v.is_finite()) => f64::NAN,
            None => f64::INFINITY,
        })
        .collect();
    let first = samples.len() - sample_faces.len();
    let (mut sum, mut count) = (0.0, 0usize);
    for (c, &f) in closest[first..].iter().zip(sample_faces) {
        if let Some(c) = c {
            let a = from_normals[f as usize];
            let b = to_normals[c.face as usize];
            let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            if a != [0.0; 3] && b != [0.0; 3] {
                sum += d.abs();
                count += 1;
            }
        }
    }
    (distances, (sum, count))
}

/// The far threshold: the given one checked, or 1 % of the diagonal of the box of the
/// vertices used by faces (0 without faces).
fn resolve_far<S: Surface + ?Sized>(s: &S, far: Option<f64>) -> Result<f64, MetricsError> {
    if let Some(f) = far {
        if !(f.is_finite() && f >= 0.0) {
            return Err(MetricsError::Param {
                name: "far",
                value: f.to_string(),
                expected: "must be a finite length >= 0",
            });
        }
        return Ok(f);
    }
    Ok(0.01 * faces_diagonal(s))
}

#[cfg(test)]
mod tests {
    use super::super::surface::MeshView;
    use super::*;
    use crate::parallel;

    /// The rectangle `[0, w] x [0, 1]` at height `z`, as an `n x n` grid of quads.
    fn rect(w: f64, z: f64, n: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let mut v = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                v.push([w * i as f64 / n as f64, j as f64 / n as f64, z]);
            }
        }
        let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        let mut f = Vec::new();
        for j in 0..n {
            for i in 0..n {
                f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (v, f)
    }

    /// From the vertices too (exact extremes at the corners), unless a test says not.
    fn params(samples: usize, far: f64) -> CompareParams {
        CompareParams {
            samples,
            vertices: true,
            far: Some(far),
            ..CompareParams::default()
        }
    }

    #[test]
    fn parallel_planes() {
        let (rv, rf) = rect(1.0, 0.0, 8);
        let (ov, of) = rect(1.0, 0.25, 5);
        let c = compare(
            &MeshView::new(&ov, &of),
            &MeshView::new(&rv, &rf),
            &params(5000, 0.2),
        )
        .unwrap();
        for s in [c.accuracy, c.completeness] {
            for x in [s.mean, s.median, s.p90, s.p99, s.max] {
                assert!((x - 0.25).abs() < 1e-12, "{x}");
            }
            assert_eq!(s.far_fraction, 1.0);
        }
        assert_eq!(c.accuracy.count, 36 + 5000);
        assert_eq!(c.completeness.count, 81 + 5000);
        assert!((c.chamfer - 0.25).abs() < 1e-12 && (c.hausdorff - 0.25).abs() < 1e-12);
        // Parallel: normals agree; every distance is beyond the threshold 0.2.
        assert!((c.normal_consistency - 1.0).abs() < 1e-12);
        assert_eq!(
            (c.precision, c.recall, c.fscore, c.threshold),
            (0.0, 0.0, 0.0, 0.2)
        );
        let c = compare(
            &MeshView::new(&ov, &of),
            &MeshView::new(&rv, &rf),
            &params(5000, 0.3),
        )
        .unwrap();
        assert_eq!((c.precision, c.recall, c.fscore), (1.0, 1.0, 1.0));
        // Random points only.
        let p = CompareParams {
            vertices: false,
            ..params(5000, 0.3)
        };
        let c = compare(&MeshView::new(&ov, &of), &MeshView::new(&rv, &rf), &p).unwrap();
        assert_eq!((c.accuracy.count, c.completeness.count), (5000, 5000));
    }

    #[test]
    fn half_coverage() {
        // Ours covers the left half of the reference: accurate but half complete.
        // Completeness distances: 0 on the left half, uniform on [0, 0.5] on the
        // right, so P(d <= t) = 0.5 + t.
        let (rv, rf) = rect(1.0, 0.0, 4);
        let (ov, of) = rect(0.5, 0.0, 2);
        let ours = MeshView::new(&ov, &of);
        let reference = MeshView::new(&rv, &rf);
        let c = compare(&ours, &reference, &params(40_000, 0.25)).unwrap();
        assert!(c.accuracy.max < 1e-12);
        let s = c.completeness;
        assert!(s.median < 0.01, "{}", s.median);
        assert!((s.p90 - 0.4).abs() < 0.01, "{}", s.p90);
        assert!((s.p95 - 0.45).abs() < 0.01, "{}", s.p95);
        assert!((s.max - 0.5).abs() < 1e-12);
        assert!((s.mean - 0.125).abs() < 0.005, "{}", s.mean);
        assert!((s.far_fraction - 0.25).abs() < 0.01, "{}", s.far_fraction);
        assert!((c.hausdorff - 0.5).abs() < 1e-12);
        // Precision 1, recall 0.75 (within 0.25 of ours): F = 1.5 / 1.75.
        assert_eq!(c.precision, 1.0);
        assert!((c.recall - 0.75).abs() < 0.01, "{}", c.recall);
        assert!((c.fscore - 2.0 * c.recall / (1.0 + c.recall)).abs() < 1e-12);
        // Deterministic for any thread count.
        let one = parallel::with_threads(1, || compare(&ours, &reference, &params(40_000, 0.25)));
        assert_eq!(one.unwrap(), c);
    }

    #[test]
    fn points_to_surface() {
        let (rv, rf) = rect(1.0, 0.0, 3);
        let reference = MeshView::new(&rv, &rf);
        let pts: Vec<[f32; 3]> = (0..100)
            .map(|i| [0.5, 0.5, if i < 90 { 0.0 } else { -2.0 }])
            .collect();
        let s = compare_points(&pts, &reference, None).unwrap();
        assert_eq!(s.count, 100);
        assert_eq!(s.median, 0.0);
        assert_eq!(s.max, 2.0);
        // Default far: 1 % of the diagonal sqrt(2).
        assert!((s.far - 0.01 * 2f64.sqrt()).abs() < 1e-15);
        assert!((s.far_fraction - 0.1).abs() < 1e-12);
        let bad = [[0.0, f32::NAN, 0.0]];
        assert!(matches!(
            compare_points(&bad, &reference, None),
            Err(MetricsError::NonFinite { index: 0, .. })
        ));
        assert!(matches!(
            compare_points(&pts, &reference, Some(-1.0)),
            Err(MetricsError::Param { name: "far", .. })
        ));
    }

    #[test]
    fn empty_surface() {
        let (rv, rf) = rect(1.0, 0.0, 2);
        let c = compare(
            &MeshView::<[f64; 3]>::new(&[], &[]),
            &MeshView::new(&rv, &rf),
            &params(100, 0.1),
        )
        .unwrap();
        assert_eq!(c.accuracy.count, 0);
        assert!(c.accuracy.mean.is_nan());
        assert_eq!(c.completeness.max, f64::INFINITY);
        assert!(c.precision.is_nan() && c.recall == 0.0 && c.fscore == 0.0);
        assert!(c.normal_consistency.is_nan());
    }
}
