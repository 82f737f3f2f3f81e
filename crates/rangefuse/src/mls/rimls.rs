//! Robust implicit MLS (Oztireli, Guennebaud, Gross, "Feature preserving point set
//! surfaces based on non-linear kernel regression", Eurographics 2009): Kolluri's
//! implicit `f(q) = sum_i phi_i(q) (q - x_i) . n_i / sum_i phi_i(q)` refitted by
//! iteratively reweighted least squares, so that samples that disagree with the current
//! fit (those of the other side of a sharp edge, outliers) lose their influence and
//! edges and corners stay sharp instead of being rounded over the kernel's width.
//!
//! The paper's Algorithm 1 (its inner loop, the evaluation of `f` and its gradient at a
//! fixed point), with our kernel `phi_i(q) = w_i m_i exp(-|q - x_i|^2 / h_i^2)` (weights
//! `w_i`, per-sample radii `h_i` and mass `m_i` of [`super::kernel`]): with
//! `d_i = q - x_i` and `f_i = d_i . n_i`, refit `k = 0, 1, ...`:
//!
//! - `alpha_i = 1` for `k = 0`, else
//!   `alpha_i = exp(-((f_i - f) / (sigma_r h_i))^2) * exp(-(|n_i - grad f| / sigma_n)^2)`
//!   (the residual weight, paper eq. 12, and the normal weight, eq. 13, with `f` and
//!   `grad f` of the previous fit);
//! - `w_i = alpha_i phi_i`, `grad w_i = -2 alpha_i phi_i d_i / h_i^2` (the gradient of the
//!   Gaussian, the refitting weights held fixed as the paper does);
//! - `f = sum w_i f_i / sum w_i`,
//!   `grad f = (sum grad w_i f_i - f sum grad w_i + sum w_i n_i) / sum w_i` (eq. 10);
//!
//! until `grad f` changes by less than [`RimlsParams::tolerance`] or after
//! [`RimlsParams::iterations`] refits. The signed distance is `f` (`|grad f|` is about 1
//! near the surface), the normal `grad f / |grad f|`.
//!
//! The residual scale `sigma_r` is relative to each sample's own radius `h_i`, so that
//! the parameter does not depend on the units or the sampling density; `sigma_n` is a
//! difference of unit vectors (dimensionless). The paper recommends values of 0.5 to 1.5
//! for both; smaller keeps sharper edges but lets the noise through.
//!
//! The support test is that of [`super::Imls`]: made at the foot `q - f n` of the point
//! on the surface.

use super::kernel::{neighborhood_among, Neighborhood};
use super::samples::MlsSamples;
use super::source::{KernelSource, ScalarSource};
use super::{Evaluation, MlsOperator, SupportParams};
use crate::params::{check, ParamError};

/// Parameters of the robust implicit MLS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RimlsParams {
    /// Residual scale `sigma_r`, in multiples of each sample's support radius `h_i`.
    /// Default 0.5.
    pub sigma_r: f64,
    /// Normal scale `sigma_n` (differences of unit normals). Default 0.75.
    pub sigma_n: f64,
    /// Largest number of refits after the first plain fit. Default 4 (the paper reports
    /// convergence in 1 to 4).
    pub iterations: usize,
    /// Stop refitting when the gradient moves by less than this (dimensionless).
    /// Default 1e-3.
    pub tolerance: f64,
}

impl Default for RimlsParams {
    fn default() -> Self {
        RimlsParams {
            sigma_r: 0.5,
            sigma_n: 0.75,
            iterations: 4,
            tolerance: 1e-3,
        }
    }
}

impl RimlsParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "sigma_r",
            self.sigma_r,
            self.sigma_r.is_finite() && self.sigma_r > 0.0,
            "must be a finite number > 0 (multiples of the support radius)",
        )?;
        check(
            "sigma_n",
            self.sigma_n,
            self.sigma_n.is_finite() && self.sigma_n > 0.0,
            "must be a finite number > 0",
        )?;
        check(
            "rimls_iterations",
            self.iterations as f64,
            self.iterations <= 100,
            "must be between 0 and 100",
        )?;
        check(
            "rimls tolerance",
            self.tolerance,
            self.tolerance.is_finite() && self.tolerance >= 0.0,
            "must be a finite number >= 0",
        )
    }
}

/// The robust implicit MLS operator.
pub struct Rimls<'a> {
    samples: &'a MlsSamples,
    support: SupportParams,
    params: RimlsParams,
}

/// One robust fit at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RimlsFit {
    /// `f(q)`, world units.
    pub value: f64,
    /// `grad f(q)` (about unit length near the surface).
    pub gradient: [f64; 3],
    /// Refits made (0: the plain fit only).
    pub refits: usize,
}

impl<'a> Rimls<'a> {
    /// Over `samples`.
    pub fn new(samples: &'a MlsSamples, support: SupportParams, params: RimlsParams) -> Self {
        Rimls {
            samples,
            support,
            params,
        }
    }

    /// The robust fit at `q` over the neighbourhood `nb` of `q`; `None` when the weights
    /// vanish.
    pub fn fit(&self, q: [f64; 3], nb: &Neighborhood) -> Option<RimlsFit> {
        let s = self.samples;
        let inv_sr = 1.0 / self.params.sigma_r;
        let inv_sn2 = 1.0 / (self.params.sigma_n * self.params.sigma_n);
        let mut f = 0.0f64;
        let mut grad = [0.0f64; 3];
        let mut refits = 0;
        for k in 0..=self.params.iterations {
            let mut sum_w = 0.0;
            let mut sum_gw = [0.0f64; 3];
            let mut sum_f = 0.0;
            let mut sum_gf = [0.0f64; 3];
            let mut sum_n = [0.0f64; 3];
            for (&i, &phi) in nb.index.iter().zip(&nb.phi) {
                let i = i as usize;
                let (x, n) = (s.points[i], s.normals[i]);
                let n = n.map(f64::from);
                let d = [0, 1, 2].map(|a| q[a] - f64::from(x[a]));
                let fi = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
                let h = f64::from(s.radii[i]);
                let alpha = if k == 0 {
                    1.0
                } else {
                    let r = (fi - f) * inv_sr / h;
                    let dn = (n[0] - grad[0]).powi(2)
                        + (n[1] - grad[1]).powi(2)
                        + (n[2] - grad[2]).powi(2);
                    (-(r * r) - dn * inv_sn2).exp()
                };
                let w = alpha * phi;
                let gw = -2.0 * w / (h * h);
                sum_w += w;
                sum_f += w * fi;
                for a in 0..3 {
                    sum_gw[a] += gw * d[a];
                    sum_gf[a] += gw * d[a] * fi;
                    sum_n[a] += w * n[a];
                }
            }
            if sum_w.is_nan() || sum_w <= f64::MIN_POSITIVE {
                // Every sample rejected (only possible when refitting): keep the last fit.
                if k == 0 {
                    return None;
                }
                break;
            }
            let new_f = sum_f / sum_w;
            let new_grad = [0, 1, 2].map(|a| (sum_gf[a] - new_f * sum_gw[a] + sum_n[a]) / sum_w);
            let change = (0..3)
                .map(|a| (new_grad[a] - grad[a]).abs())
                .fold(0.0, f64::max);
            f = new_f;
            grad = new_grad;
            refits = k;
            if k > 0 && change < self.params.tolerance {
                break;
            }
        }
        (f.is_finite() && grad.iter().all(|g| g.is_finite())).then_some(RimlsFit {
            value: f,
            gradient: grad,
            refits,
        })
    }
}

impl Rimls<'_> {
    /// The signed distance and normal at `q`, the candidates from `src` (the refits run
    /// over them in `f64`).
    pub fn evaluate_with(&self, src: &mut impl KernelSource, q: [f64; 3]) -> Option<Evaluation> {
        let s = self.samples;
        src.gather(q, 0.0);
        let nb = neighborhood_among(s, q, src.candidates());
        if nb.sum <= 0.0 {
            return None;
        }
        let fit = self.fit(q, &nb)?;
        let g = fit.gradient;
        let l = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        if l.is_nan() || l <= 0.0 {
            return None;
        }
        let normal = g.map(|v| v / l);
        let d = fit.value;
        // Support at the foot of q on the surface, as for the one-pass implicit.
        let foot = if d.abs() < 1e-3 * s.h_min as f64 {
            q
        } else {
            [0, 1, 2].map(|a| q[a] - d * normal[a])
        };
        src.gather(foot, 0.0);
        let at_foot = src.sums(foot);
        Evaluation::where_supported(&self.support, d, normal, &at_foot)
    }

    /// The normalised gradient at `v` (zero where the fit is undefined), the sum of
    /// the kernel weights there and the distance to the nearest sample (world units),
    /// the candidates from `src`.
    pub fn normal_with(&self, src: &mut impl KernelSource, q: [f64; 3]) -> ([f32; 3], f32, f64) {
        src.gather(q, 0.0);
        let nb = neighborhood_among(self.samples, q, src.candidates());
        let sum = nb.sum as f32;
        let normal = match self.fit(q, &nb) {
            Some(f) => {
                let g = f.gradient;
                let l = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
                if l > 0.0 {
                    g.map(|x| (x / l) as f32)
                } else {
                    [0.0; 3]
                }
            }
            None => [0.0; 3],
        };
        (normal, sum, nb.nearest)
    }
}

impl MlsOperator for Rimls<'_> {
    fn evaluate(&self, q: [f64; 3]) -> Option<Evaluation> {
        self.evaluate_with(&mut ScalarSource::new(self.samples), q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mls::{Imls, MlsSamples};

    /// The faces `x = 0` (normal +x) and `y = 0` (normal +y) of the solid quarter
    /// space `x < 0, y < 0`, sampled on grids of spacing `s`, z in `[0, 1]`, out to
    /// `-0.5` on each face.
    fn wedge(s: f32) -> MlsSamples {
        let (mut p, mut n) = (Vec::new(), Vec::new());
        let m = (0.5 / s) as i32;
        for k in 0..=(1.0 / s) as i32 {
            let z = k as f32 * s;
            for j in 0..=m {
                let t = -(j as f32) * s;
                p.push([0.0, t, z]);
                n.push([1.0, 0.0, 0.0]);
                if j > 0 {
                    p.push([t, 0.0, z]);
                    n.push([0.0, 1.0, 0.0]);
                }
            }
        }
        let w = vec![1.0; p.len()];
        let r = vec![1.5 * s; p.len()];
        MlsSamples::new(&p, &n, &w, &r)
    }

    /// Distance to the quarter space's surface, outside positive.
    fn truth(q: [f64; 3]) -> f64 {
        let (x, y) = (q[0], q[1]);
        if x > 0.0 && y > 0.0 {
            (x * x + y * y).sqrt()
        } else {
            x.max(y)
        }
    }

    #[test]
    fn plane_distance_is_exact() {
        let s = 0.01f32;
        let m = wedge(s);
        let sup = SupportParams::for_spacing(s as f64, 1.5 * s as f64, 0.2);
        let op = Rimls::new(&m, sup, RimlsParams::default());
        // Far from the edge on the x = 0 face.
        for q in [[0.004, -0.3, 0.5], [-0.007, -0.25, 0.4]] {
            let e = op.evaluate(q).unwrap();
            assert!((e.distance - q[0]).abs() < 1e-6, "{e:?}");
            assert!((e.normal[0] - 1.0).abs() < 1e-6);
        }
        assert!(
            op.evaluate([0.2, -0.3, 0.5]).is_none(),
            "too far: undefined"
        );
    }

    #[test]
    fn the_edge_stays_sharp_where_the_plain_implicit_rounds_it() {
        let s = 0.01f32;
        let m = wedge(s);
        let h = 1.5 * s as f64;
        let sup = SupportParams::for_spacing(s as f64, h, 0.2);
        let robust = Rimls::new(&m, sup, RimlsParams::default());
        let plain = Imls::new(&m, sup);
        // Points on the faces near the edge, and off them inside and outside, from half a
        // radius to two radii of the edge: the plain implicit blends the two planes
        // there (its zero set chamfers the edge), the robust one keeps the nearer face's
        // distance. (Closer than about h / 4 the fit may settle on either face.)
        let (mut worst_r, mut worst_p) = (0.0f64, 0.0f64);
        for t in [0.5, 1.0, 2.0] {
            for off in [-0.2, 0.0, 0.2] {
                for q in [[off * h, -t * h, 0.5], [-t * h, off * h, 0.5]] {
                    let want = truth(q);
                    let r = robust.evaluate(q).unwrap().distance;
                    let p = plain.evaluate(q).unwrap().distance;
                    worst_r = worst_r.max((r - want).abs());
                    worst_p = worst_p.max((p - want).abs());
                }
            }
        }
        println!(
            "wedge edge: worst distance error robust {:.4} h, plain {:.4} h",
            worst_r / h,
            worst_p / h
        );
        assert!(
            worst_p > 0.1 * h,
            "the plain implicit rounds the edge: {worst_p}"
        );
        assert!(worst_r < 0.02 * h, "{worst_r}");
    }

    #[test]
    fn one_pass_without_refits_is_the_plain_implicit() {
        let s = 0.01f32;
        let m = wedge(s);
        let sup = SupportParams::for_spacing(s as f64, 1.5 * s as f64, 0.2);
        let zero = Rimls::new(
            &m,
            sup,
            RimlsParams {
                iterations: 0,
                ..Default::default()
            },
        );
        let plain = Imls::new(&m, sup);
        for q in [
            [-0.003, -0.002, 0.5],
            [0.01, -0.02, 0.3],
            [-0.02, 0.004, 0.7],
        ] {
            let a = zero.evaluate(q).unwrap().distance;
            let b = plain.evaluate(q).unwrap().distance;
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }
}
