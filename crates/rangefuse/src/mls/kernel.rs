//! The weighted Gaussian kernel of the MLS surface (docs/design.md section 6):
//! `phi_i(p) = w_i * exp(-|p - x_i|^2 / h_i^2)`, cut off at `3 h_i`; with per-sample
//! radii (adaptive support) also scaled by `(h_min / h_i)^2`, so that every sample's
//! kernel carries the same total weight over the surface whatever its width. Measured
//! on the perturbed real bunny (`bench/results/misalignment-2026-12-13.md`), without
//! that scaling the widened samples pulled the surface toward their own sheet.

use super::samples::MlsSamples;

/// Kernels are zero beyond this many radii.
pub const CUTOFF: f32 = 3.0;

/// The samples whose kernel reaches `p`, with their kernel values `phi_i(p)` (the
/// un-normalised weights), and the distance to the nearest sample found.
pub struct Neighborhood {
    /// Sample indices.
    pub index: Vec<u32>,
    /// `phi_i(p)` for each.
    pub phi: Vec<f64>,
    /// Sum of `phi`.
    pub sum: f64,
    /// Sum of the unweighted kernels `exp(-|p - x_i|^2 / h_i^2)`: how densely samples
    /// cover `p`, whatever their weights (the support test uses this, so that weights
    /// below 1 near scan borders do not open holes).
    pub coverage: f64,
    /// Distance from `p` to the nearest of these samples (world units; +inf if none).
    pub nearest: f64,
}

/// The kernel neighbourhood of `p`.
pub fn neighborhood(s: &MlsSamples, p: [f64; 3]) -> Neighborhood {
    let found = candidates(s, p, 0.0);
    neighborhood_among(s, p, &found)
}

/// Candidate samples for the kernel neighbourhoods of every point within `reach` of
/// `q`: one tree query serves an iteration that moves the point by up to `reach`.
///
/// Sorted by sample index, so that the kernel sums over them ([`neighborhood_among`])
/// run in sample order, not in the tree's: a subset of the samples that keeps their
/// order (a tile with its halo, [`crate::pipeline::tiles`]) then gives bit-identical
/// sums wherever it holds every sample within reach.
pub fn candidates(s: &MlsSamples, q: [f64; 3], reach: f64) -> Vec<u32> {
    let c = [q[0] as f32, q[1] as f32, q[2] as f32];
    let mut out = Vec::new();
    for class in &s.classes {
        let found = class
            .tree
            .within_unsorted(&c, CUTOFF * class.h_max + reach as f32);
        out.extend(found.iter().map(|n| class.sample(n.index)));
    }
    out.sort_unstable();
    out
}

/// The kernel neighbourhood of `p` among `found` (which must hold every sample whose
/// kernel reaches `p`).
pub fn neighborhood_among(s: &MlsSamples, p: [f64; 3], found: &[u32]) -> Neighborhood {
    let mut nb = Neighborhood {
        index: Vec::with_capacity(found.len()),
        phi: Vec::with_capacity(found.len()),
        sum: 0.0,
        coverage: 0.0,
        nearest: f64::INFINITY,
    };
    for &f in found {
        let i = f as usize;
        let x = s.points[i];
        let d2 = (p[0] - x[0] as f64).powi(2)
            + (p[1] - x[1] as f64).powi(2)
            + (p[2] - x[2] as f64).powi(2);
        let h = s.radii[i] as f64;
        if d2 > (CUTOFF as f64 * h).powi(2) {
            continue;
        }
        nb.nearest = nb.nearest.min(d2.sqrt());
        // exp in f32: 2x faster than f64, 1e-7 relative error, far below the noise.
        let g = ((-d2 / (h * h)) as f32).exp() as f64;
        nb.coverage += g;
        // A sample's kernel integrates to pi h_i^2 over its surface: scaled by
        // (h_min / h_i)^2, a sample with a widened support spreads the same influence
        // over a larger area instead of outweighing its neighbours (1 with one radius).
        let mass = if s.classes.len() > 1 || s.h_max > s.h_min {
            (s.h_min as f64 / h).powi(2)
        } else {
            1.0
        };
        let phi = s.weights[i] as f64 * g * mass;
        nb.index.push(f);
        nb.phi.push(phi);
        nb.sum += phi;
    }
    nb
}
