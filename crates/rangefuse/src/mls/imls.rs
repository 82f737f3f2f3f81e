//! The one-pass implicit MLS of Kolluri 2005 ("Provably good moving least squares"):
//! `f(q) = sum_i theta_i(q) (q - x_i) . n_i`, with `theta_i` the normalised kernel
//! weights. Cheap (one neighbourhood per point); on a surface of curvature radius R it
//! sits outward by about `h^2 / (2 R)`.
//!
//! Its support is tested at the foot of the point on the surface, at the cost of a
//! second neighbourhood query.

use super::samples::MlsSamples;
use super::source::{KernelSource, ScalarSource};
use super::{Evaluation, MlsOperator, SupportParams};

/// The Kolluri IMLS operator.
pub struct Imls<'a> {
    samples: &'a MlsSamples,
    support: SupportParams,
}

impl<'a> Imls<'a> {
    /// Over `samples`.
    pub fn new(samples: &'a MlsSamples, support: SupportParams) -> Self {
        Imls { samples, support }
    }
}

impl Imls<'_> {
    /// The signed distance and normal at `q` with the kernel sums from `src`.
    pub fn evaluate_with(&self, src: &mut impl KernelSource, q: [f64; 3]) -> Option<Evaluation> {
        let s = self.samples;
        src.gather(q, 0.0);
        let k = src.sums(q);
        if k.sum <= 0.0 {
            return None;
        }
        let n = k.normal;
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if l.is_nan() || l <= 0.0 {
            return None;
        }
        let d = k.plane / k.sum;
        let normal = n.map(|v| v / l);
        // The support test is made at the foot of q on the surface (q - d n), so that a
        // corner a voxel or two from a well-sampled surface still gets its distance.
        let at_foot = if d.abs() < 1e-3 * s.h_min as f64 {
            k
        } else {
            let foot = [0, 1, 2].map(|a| q[a] - d * normal[a]);
            src.gather(foot, 0.0);
            src.sums(foot)
        };
        Evaluation::where_supported(&self.support, d, normal, &at_foot)
    }
}

impl MlsOperator for Imls<'_> {
    fn evaluate(&self, q: [f64; 3]) -> Option<Evaluation> {
        self.evaluate_with(&mut ScalarSource::new(self.samples), q)
    }
}
