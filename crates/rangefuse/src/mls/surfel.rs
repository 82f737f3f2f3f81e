//! The surfel projection of Amenta and Kil 2004 ("Defining point-set surfaces"), the
//! operator of Fiorin, Cignoni and Scopigno 2008 (their section 3).
//!
//! Vector field `n(p) = normalize(sum_i theta_i(p) n_i)`; energy
//! `e(p, n) = sum_i theta_i(p) dist_M(p, x_i, n_i)` with the ellipsoidal distance
//! `dist_M = ((p - x_i) . n_i)^2 + c |(p - x_i) - ((p - x_i) . n_i) n_i|^2`. A point is
//! projected by repeating: `n = n(p)`, then the `t` minimising `e(p + t n, n)` with the
//! weights frozen at `p` (closed form, since e is quadratic in t:
//! `t = -sum theta [(1-c) a_i b_i + c d_i.n] / sum theta [(1-c) b_i^2 + c]` with
//! `d_i = p - x_i`, `a_i = d_i . n_i`, `b_i = n . n_i`), `p += t n`, until the
//! distance still to go is below the tolerance, or the iteration cap. The distance
//! still to go is `|t|` itself, or, once two successive steps shrink by a ratio
//! `rho < 1/2` (the iteration contracts near the surface), the geometric tail
//! `|t| rho / (1 - rho)` of the steps to come, which stops most corners one kernel sum
//! sooner: on the bunny 2.09 M sums instead of 2.81 M, the vertices within 0.8 um
//! (1e-3 h) of the step-only rule's. The signed distance of `q` is `(q - p*) . n*`.
//!
//! On curved parts the choice of `c` decides the bias. At a fixed point (`t = 0`) the
//! condition is `(1-c) sum theta a_i b_i + c sum theta d_i . n = 0`. On a sphere of
//! radius R with a Gaussian of width h, to first order `a_i b_i = r - R - rho^2 / 2R`
//! and `d_i . n = r - R + rho^2 / 2R` (rho the tangential offset, `<rho^2> = h^2`), so
//! the surface sits at `r = R + (1 - 2c) h^2 / 2R`: `c = 0` (the plane distance, whose
//! zero set is Kolluri's IMLS) is outward by `h^2 / 2R`, `c = 1` (the centroid) inward
//! by as much, and `c = 1/2` is unbiased. The default is 1/2; a test checks it.

use super::block::KernelSums;
use super::samples::MlsSamples;
use super::source::{KernelSource, ScalarSource};
use super::{Evaluation, MlsOperator, SupportParams};
use crate::params::{check, ParamError};

/// The candidates of a projection are gathered for every point within this many
/// (smallest) support radii of where they were gathered, and gathered again when the
/// iterate moves farther: about one step of a corner next to the surface.
pub const REACH: f64 = 0.75;

/// Parameters of the surfel projection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfelParams {
    /// Weight `c` of the tangential part of the ellipsoidal distance (0: distance to
    /// the surfel's plane; 1: Euclidean). Default 0.5 (no curvature bias, see the
    /// module docs).
    pub c: f64,
    /// Stop when the distance still to go (the step, or the geometric tail of the
    /// steps once they shrink by half or more each time; see the module docs) is
    /// below this many support radii. Default 1e-3.
    pub tolerance: f64,
    /// Iteration cap. Default 8.
    pub max_iterations: usize,
    /// Stop after the first step when it is longer than this (world units): the point
    /// is that far from the surface, so the sign of its distance is certain and, for
    /// surface extraction on a lattice of cell size v, its exact value is never used
    /// when `far >= 2 v` (only edges with a sign change are interpolated). The returned
    /// distance is then the first step's. Default infinity (always project fully).
    pub far: f64,
    /// The point is undefined when an iterate moves farther than this from where the
    /// projection started (world units). It bounds the region whose samples can change
    /// the result to `3 h_max + max_travel` around the point, which is what lets a tile
    /// with a halo of that size compute the same value as the whole set
    /// ([`crate::pipeline::tiles`]). Default infinity.
    pub max_travel: f64,
}

impl Default for SurfelParams {
    fn default() -> Self {
        SurfelParams {
            c: 0.5,
            tolerance: 1e-3,
            max_iterations: 8,
            far: f64::INFINITY,
            max_travel: f64::INFINITY,
        }
    }
}

impl SurfelParams {
    /// Checks the parameters a user can set.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "surfel c",
            self.c,
            (0.0..=1.0).contains(&self.c),
            "must be between 0 and 1",
        )
    }
}

/// The surfel projection operator.
pub struct Surfel<'a> {
    samples: &'a MlsSamples,
    support: SupportParams,
    params: SurfelParams,
}

impl<'a> Surfel<'a> {
    /// Over `samples`.
    pub fn new(samples: &'a MlsSamples, support: SupportParams, params: SurfelParams) -> Self {
        Surfel {
            samples,
            support,
            params,
        }
    }

    /// The samples.
    pub fn samples(&self) -> &'a MlsSamples {
        self.samples
    }

    /// Projects `q` on the surface: `(p*, n*, sum of kernel weights at q)`, `None`
    /// where no sample reaches or where the surface at `p*` has too little support.
    pub fn project(&self, q: [f64; 3]) -> Option<([f64; 3], [f64; 3], f64)> {
        self.project_with(&mut ScalarSource::new(self.samples), q)
    }

    /// [`Self::project`] with the kernel sums from `src`.
    pub fn project_with(
        &self,
        src: &mut impl KernelSource,
        q: [f64; 3],
    ) -> Option<([f64; 3], [f64; 3], f64)> {
        self.project_recording(src, q, &mut None)
    }

    /// [`Self::project_with`], keeping the kernel sums at `q` itself (the first
    /// iterate's, taken whatever the outcome when some are) in `at_q`: what the
    /// feature marking reads (its normal spread, [`super::feature_marks`]) at no cost.
    pub fn project_recording(
        &self,
        src: &mut impl KernelSource,
        q: [f64; 3],
        at_q: &mut Option<KernelSums>,
    ) -> Option<([f64; 3], [f64; 3], f64)> {
        let s = self.samples;
        let c = self.params.c;
        let tol = self.params.tolerance * s.h_min as f64;
        let mut p = q;
        let mut first_sum = None;
        let mut last_step: Option<f64> = None;
        // One gathering of candidates for all iterations while the point stays within
        // `reach` of where they were gathered (the source gathers again when it moves
        // farther).
        src.gather(q, REACH * s.h_min as f64);
        for it in 0..=self.params.max_iterations {
            let travelled =
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
            if travelled > self.params.max_travel {
                return None;
            }
            let k = src.sums(p);
            if it == 0 {
                *at_q = Some(k);
            }
            // Iterate wherever some sample reaches; the support test is made where the
            // point lands on the surface (below), so that a corner a voxel or two away
            // from a well-sampled surface still gets its distance.
            if k.sum <= 0.0 {
                return None;
            }
            first_sum.get_or_insert(k.sum);
            let n = k.normal;
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if l.is_nan() || l <= 0.0 {
                return None;
            }
            let n = n.map(|v| v / l);
            let landed = |p| {
                self.support
                    .supported_by(&k)
                    .then(|| (p, n, first_sum.unwrap_or(0.0)))
            };
            if it == self.params.max_iterations {
                return landed(p);
            }
            let (num, den) = src.surfel_step(p, n, c);
            if den.is_nan() || den <= 0.0 {
                return None;
            }
            let t = -num / den;
            p = [p[0] + t * n[0], p[1] + t * n[1], p[2] + t * n[2]];
            if it == 0 && t.abs() > self.params.far {
                return landed(p);
            }
            if t.abs() < tol {
                // Converged: the field's direction at p* is the last n within tolerance,
                // and p* is within the tolerance of where the sums were taken.
                return landed(p);
            }
            // The projection is a contraction near the surface: once two successive
            // steps shrink by a ratio rho below 1/2, the steps still to come add up to
            // about |t| rho / (1 - rho) (a geometric tail), the distance of p from its
            // limit. When that is below the tolerance too, p is as close to the limit
            // as the test above guarantees, one sum sooner.
            if let Some(prev) = last_step {
                let rho = t.abs() / prev;
                if rho < 0.5 && t.abs() * rho / (1.0 - rho) < tol {
                    return landed(p);
                }
            }
            last_step = Some(t.abs());
        }
        None
    }

    /// The signed distance and normal at `q` with the kernel sums from `src`.
    pub fn evaluate_with(&self, src: &mut impl KernelSource, q: [f64; 3]) -> Option<Evaluation> {
        self.evaluate_recording(src, q, &mut None)
    }

    /// [`Self::evaluate_with`], keeping the kernel sums at `q` in `at_q`
    /// ([`Self::project_recording`]).
    pub fn evaluate_recording(
        &self,
        src: &mut impl KernelSource,
        q: [f64; 3],
        at_q: &mut Option<KernelSums>,
    ) -> Option<Evaluation> {
        let (p, n, sum) = self.project_recording(src, q, at_q)?;
        let d = (q[0] - p[0]) * n[0] + (q[1] - p[1]) * n[1] + (q[2] - p[2]) * n[2];
        Some(Evaluation {
            distance: d,
            normal: n.map(|v| v as f32),
            weight_sum: sum as f32,
        })
    }
}

impl MlsOperator for Surfel<'_> {
    fn evaluate(&self, q: [f64; 3]) -> Option<Evaluation> {
        self.evaluate_with(&mut ScalarSource::new(self.samples), q)
    }
}
