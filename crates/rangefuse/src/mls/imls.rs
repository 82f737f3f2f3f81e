//! The one-pass implicit MLS of Kolluri 2005 ("Provably good moving least squares"):
//! `f(q) = sum_i theta_i(q) (q - x_i) . n_i`, with `theta_i` the normalised kernel
//! weights. Cheap (one neighbourhood per point); on a surface of curvature radius R it
//! sits outward by about `h^2 / (2 R)`.
//!
//! Its support is tested at the foot of the point on the surface, at the cost of a
//! second neighbourhood query.

use super::kernel::neighborhood;
use super::samples::MlsSamples;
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

impl MlsOperator for Imls<'_> {
    fn evaluate(&self, q: [f64; 3]) -> Option<Evaluation> {
        let s = self.samples;
        let nb = neighborhood(s, q);
        if nb.sum <= 0.0 {
            return None;
        }
        let mut f = 0.0;
        let mut n = [0.0f64; 3];
        for (&i, &phi) in nb.index.iter().zip(&nb.phi) {
            let (x, ni) = (s.points[i as usize], s.normals[i as usize]);
            let d = [q[0] - x[0] as f64, q[1] - x[1] as f64, q[2] - x[2] as f64];
            f += phi * (d[0] * ni[0] as f64 + d[1] * ni[1] as f64 + d[2] * ni[2] as f64);
            for a in 0..3 {
                n[a] += phi * ni[a] as f64;
            }
        }
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if l.is_nan() || l <= 0.0 {
            return None;
        }
        let d = f / nb.sum;
        let normal = n.map(|v| v / l);
        // The support test is made at the foot of q on the surface (q - d n), so that a
        // corner a voxel or two from a well-sampled surface still gets its distance.
        let foot = [
            q[0] - d * normal[0],
            q[1] - d * normal[1],
            q[2] - d * normal[2],
        ];
        let at_foot = if d.abs() < 1e-3 * s.h_min as f64 {
            nb
        } else {
            neighborhood(s, foot)
        };
        Evaluation::where_supported(&self.support, d, normal, &at_foot)
    }
}
