//! The weighted MLS surface (docs/design.md section 6): samples with per-sample weights and
//! support radii, the Gaussian kernel, and the operators behind one trait
//! ([`MlsOperator`]) and one choice ([`Operator`]). Each operator's logic runs over a
//! [`KernelSource`]: the `f64` reference ([`ScalarSource`]) or the field stage's brick
//! batches of `f32` sample blocks ([`BlockSource`], [`SampleBlock`]; section 6.1).
//! Where the surface is defined, for every operator: [`SupportParams`] (section 6,
//! "Support": coverage against the nominal spacing and against the local sampling, and
//! a sample nearby).

pub mod block;
pub mod feature_marks;
pub mod imls;
pub mod kernel;
pub mod operator;
pub mod rimls;
pub mod samples;
pub mod source;
pub mod surfel;
pub mod vertex_colors;
pub mod vertex_normals;

pub use block::{KernelSums, SampleBlock};
pub use feature_marks::{normal_spread, FeatureMarks, FeatureParams, FeatureReport};
pub use imls::Imls;
pub use kernel::{candidates, neighborhood, neighborhood_among, Neighborhood, CUTOFF};
pub use operator::{Operator, OperatorKind, OperatorParams};
pub use rimls::{Rimls, RimlsFit, RimlsParams};
pub use samples::{usable_bounds, usable_samples, MlsSamples, RadiusClass, CLASS_RATIO};
pub use source::{BlockSource, FieldWork, KernelSource, ScalarSource};
pub use surfel::{Surfel, SurfelParams};

/// What an operator says at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Signed distance to the surface (world units), positive on the side the normals
    /// point to (outside).
    pub distance: f64,
    /// Unit normal of the field there.
    pub normal: [f32; 3],
    /// Sum of the kernel weights `phi_i` at the point (the support: a confidence).
    pub weight_sum: f32,
}

impl Evaluation {
    /// The evaluation of signed distance `d` and normal `normal` when the kernel at
    /// the foot point, `at_foot`, supports a surface (`support`); `None` otherwise.
    pub fn where_supported(
        support: &SupportParams,
        d: f64,
        normal: [f64; 3],
        at_foot: &KernelSums,
    ) -> Option<Self> {
        support.supported_by(at_foot).then(|| Evaluation {
            distance: d,
            normal: normal.map(|v| v as f32),
            weight_sum: at_foot.sum as f32,
        })
    }
}

/// An MLS operator: signed distance and normal at a point, `None` where the surface is
/// undefined (too little support: holes stay holes).
pub trait MlsOperator: Sync {
    /// Evaluates at `q` (scan set frame).
    fn evaluate(&self, q: [f64; 3]) -> Option<Evaluation>;
}

/// Where the surface is defined (docs/design.md section 6, "Support"): at a point `p`
/// (an operator's foot point) with unweighted coverage `C(p) = sum_i exp(-|p - x_i|^2 /
/// h_i^2)`, `N(p)` samples within their kernel's reach `3 h_i` and the nearest sample at
/// `r(p)`, when
///
/// - `C(p) >= min_weight_sum` (absolute: a fraction of what one scan gives at the
///   nominal spacing; removes isolated stray samples),
/// - `C(p) >= min_relative * N(p) / 9` (relative to the local sampling: `N / 9` is the
///   coverage a surface through `p` would have if sampled at the density of the samples
///   in the support, `N` samples on a disc of radius `3 h`, so a point in a gap or past
///   the edge of a sheet fails however densely the samples around it stand), and
/// - `r(p) <= max_nearest`.
///
/// A mesh vertex is emitted only within `max_nearest` of a sample
/// ([`SupportParams::near_data`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupportParams {
    /// Smallest unweighted kernel coverage. Default: see [`SupportParams::for_spacing`].
    pub min_weight_sum: f64,
    /// Smallest fraction of the local coverage `N / 9` (`N` the samples within their
    /// kernel's reach, see the type's docs). Default: the same fraction as
    /// `min_weight_sum`'s, 0.2.
    pub min_relative: f64,
    /// Farthest the nearest sample may be, world units (about 2 h).
    pub max_nearest: f64,
}

impl SupportParams {
    /// Thresholds for samples of spacing `s` and support radius `h`: an unweighted
    /// kernel coverage of at least `fraction` of what one scan gives at its nominal
    /// spacing (`pi h^2 / s^2`, the integral of the Gaussian over a plane sampled at
    /// density `1/s^2`) and of what the samples in the support give at their own
    /// density (`N / 9`), and a sample within `2 h`. docs/design.md section 12: a
    /// fraction of 0.2 removed stray samples without opening holes on the real bunny.
    /// The test is on coverage, not on the weighted sum: with the weighted sum, the low
    /// weights near scan borders opened holes (1.6 % of the reference farther than 1 mm
    /// on the bunny against 0.02 % unweighted).
    pub fn for_spacing(s: f64, h: f64, fraction: f64) -> Self {
        SupportParams {
            min_weight_sum: fraction * std::f64::consts::PI * (h / s).powi(2),
            min_relative: fraction,
            max_nearest: 2.0 * h,
        }
    }

    /// True when `nb` supports a surface.
    pub fn supported(&self, nb: &Neighborhood) -> bool {
        self.supports(nb.coverage, nb.index.len() as f64, nb.nearest, nb.sum)
    }

    /// True when the kernel sums `k` support a surface.
    pub fn supported_by(&self, k: &KernelSums) -> bool {
        self.supports(k.coverage, k.count, k.nearest, k.sum)
    }

    /// True when a mesh vertex whose nearest sample is `nearest` away (world units)
    /// may be emitted: no farther from the data than a supported foot point may be.
    pub fn near_data(&self, nearest: f64) -> bool {
        nearest <= self.max_nearest
    }

    fn supports(&self, coverage: f64, count: f64, nearest: f64, sum: f64) -> bool {
        let local = count / f64::from(CUTOFF * CUTOFF);
        coverage >= self.min_weight_sum
            && coverage >= self.min_relative * local
            && nearest <= self.max_nearest
            && sum > 0.0
    }
}

/// `count` points of the unit sphere on a Fibonacci lattice (the test fixture of the
/// operators' tests).
#[cfg(test)]
pub(crate) fn fibonacci_sphere(count: usize) -> Vec<[f32; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / count as f64;
            let r = (1.0 - y * y).sqrt();
            let t = golden * i as f64;
            [(r * t.cos()) as f32, y as f32, (r * t.sin()) as f32]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plane z = 0.1 x sampled on a jittered grid of spacing s, normals up, plus a
    /// sphere of radius 1 sampled by a Fibonacci lattice.
    fn plane(s: f32) -> MlsSamples {
        let mut p = Vec::new();
        for j in 0..60 {
            for i in 0..60 {
                let (x, y) = (i as f32 * s, j as f32 * s);
                p.push([x, y, 0.1 * x]);
            }
        }
        let l = (1.0f32 + 0.01).sqrt();
        let n = vec![[-0.1 / l, 0.0, 1.0 / l]; p.len()];
        MlsSamples::new(&p, &n, &vec![1.0; p.len()], &vec![1.5 * s; p.len()])
    }

    fn sphere(count: usize, h: f32) -> MlsSamples {
        let pts = fibonacci_sphere(count);
        MlsSamples::new(&pts, &pts, &vec![1.0; count], &vec![h; count])
    }

    #[test]
    fn plane_distance_is_exact_for_both_operators() {
        let s = 0.01;
        let m = plane(s);
        let sup = SupportParams::for_spacing(s as f64, 1.5 * s as f64, 0.2);
        let ops: [Box<dyn MlsOperator>; 2] = [
            Box::new(Imls::new(&m, sup)),
            Box::new(Surfel::new(&m, sup, SurfelParams::default())),
        ];
        for op in &ops {
            for (x, y, z) in [
                (0.3, 0.3, 0.03 + 0.005),
                (0.25, 0.35, 0.025 - 0.004),
                (0.4, 0.2, 0.04),
            ] {
                let e = op.evaluate([x, y, z]).unwrap();
                let want = (z - 0.1 * x) / (1.01f64).sqrt();
                assert!((e.distance - want).abs() < 1e-5, "{} vs {want}", e.distance);
                assert!((e.normal[2] - 1.0 / 1.01f32.sqrt()).abs() < 1e-4);
            }
            // Far from the samples: undefined.
            assert!(op.evaluate([0.3, 0.3, 0.2]).is_none());
            assert!(op.evaluate([2.0, 0.3, 0.0]).is_none());
        }
    }

    /// The plane z = 0 seen by `scans` overlapping scans of spacing `s` (grids offset
    /// from each other), without the samples within `hole` of the origin; radius 1.5 s.
    fn plane_with_hole(s: f32, scans: usize, hole: f32) -> MlsSamples {
        let mut p = Vec::new();
        for k in 0..scans {
            let off = k as f32 / scans as f32;
            for j in -30..=30 {
                for i in -30..=30 {
                    let (x, y) = ((i as f32 + off) * s, (j as f32 + 0.7 * off) * s);
                    if (x * x + y * y).sqrt() >= hole {
                        p.push([x, y, 0.0]);
                    }
                }
            }
        }
        let n = vec![[0.0, 0.0, 1.0]; p.len()];
        MlsSamples::new(&p, &n, &vec![1.0; p.len()], &vec![1.5 * s; p.len()])
    }

    /// The relative test makes the support independent of how many scans overlap: at
    /// the centre of a gap of radius 1.5 h the absolute coverage test passes where three
    /// scans overlap (the coverage is three times one scan's) but not with one scan;
    /// the relative test fails with either. A gap of 0.5 h is a surface either way.
    #[test]
    fn a_gap_is_a_hole_however_many_scans_overlap() {
        let s = 0.01f32;
        let h = 1.5 * s as f64;
        let support = SupportParams::for_spacing(s as f64, h, 0.2);
        let absolute = SupportParams {
            min_relative: 0.0,
            ..support
        };
        for (scans, absolute_passes) in [(1, false), (3, true)] {
            let gap = plane_with_hole(s, scans, 1.5 * h as f32);
            let nb = neighborhood(&gap, [0.0, 0.0, 0.0]);
            let local = nb.index.len() as f64 / 9.0;
            println!(
                "{scans} scans, gap 1.5 h: coverage {:.3} (absolute threshold {:.3}), local {local:.3}, ratio {:.3}",
                nb.coverage,
                support.min_weight_sum,
                nb.coverage / local
            );
            assert_eq!(absolute.supported(&nb), absolute_passes, "{scans} scans");
            assert!(!support.supported(&nb), "{scans} scans");
            let small = plane_with_hole(s, scans, 0.5 * h as f32);
            assert!(support.supported(&neighborhood(&small, [0.0, 0.0, 0.0])));
        }
    }

    #[test]
    fn surfel_projection_is_unbiased_on_a_sphere_where_imls_sits_outward() {
        let h = 0.08f32;
        let m = sphere(20000, h);
        // Spacing of 20000 points on the unit sphere: sqrt(4 pi / 20000).
        let s = (4.0 * std::f64::consts::PI / 20000.0).sqrt();
        let sup = SupportParams::for_spacing(s, h as f64, 0.2);
        let imls = Imls::new(&m, sup);
        let surfel = Surfel::new(&m, sup, SurfelParams::default());
        let q = [0.3f64, 0.5, 0.81];
        let r = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        let truth = r - 1.0;
        let plane_only = Surfel::new(
            &m,
            sup,
            SurfelParams {
                c: 0.0,
                ..Default::default()
            },
        );
        let di = imls.evaluate(q).unwrap().distance;
        let ds = surfel.evaluate(q).unwrap().distance;
        let d0 = plane_only.evaluate(q).unwrap().distance;
        println!("sphere: truth {truth:.5} imls {di:.5} surfel c=0.5 {ds:.5} c=0 {d0:.5} (h^2/2R = {:.5})", (h * h / 2.0));
        // c = 0 has the zero set of the IMLS.
        assert!((d0 - di).abs() < 0.1 * (h * h / 2.0) as f64);
        assert!(
            (ds - truth).abs() < 0.2 * (h * h / 2.0) as f64,
            "surfel {ds} vs {truth}"
        );
        assert!(
            (di - truth) < -0.5 * (h * h / 2.0) as f64,
            "imls sits outside: its zero set is outward so d is smaller"
        );
    }
}
