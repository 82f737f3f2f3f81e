//! Colour at the vertices of a reconstruction, blended from the samples' colours with
//! the weights of the geometry: at a vertex `v`, `c(v) = sum phi_i(v) c_i / sum
//! phi_i(v)` over the coloured samples, `phi_i` the kernel of [`super::kernel`]
//! (the sample's weight times the Gaussian of its support). So the colour of a sample
//! counts exactly as much as its position does: near a scan's border, where its
//! weight falls toward zero (docs/design.md section 5), its colour gives way to that of
//! the scan seen from the front, and a smear of border colour does not reach the mesh.
//!
//! Colours are averaged as stored (8-bit sRGB values, as MeshLab's attribute transfer
//! does): scanner colour is rarely calibrated enough for linear-light blending to
//! matter, and the average of equal colours is that colour either way.
//!
//! The source is the scanner's RGB, or its intensity shown as grey
//! ([`SampleColors::intensity`]); in a campaign where only some range maps have it,
//! the others do not take part in the blend, and a vertex that no coloured sample
//! reaches is grey ([`NO_COLOR`]), counted in [`Blend::uncoloured`].

use super::kernel::{candidates, neighborhood_among};
use super::samples::MlsSamples;
use crate::parallel;

/// The colour of a vertex no coloured sample reaches: mid grey.
pub const NO_COLOR: [u8; 3] = [128, 128, 128];

/// The colour of each of a set of [`MlsSamples`], in their order (`None`: the sample
/// has none).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SampleColors {
    /// One per sample.
    pub colors: Vec<Option<[u8; 3]>>,
}

impl SampleColors {
    /// Samples that have a colour.
    pub fn coloured(&self) -> usize {
        self.colors.iter().filter(|c| c.is_some()).count()
    }

    /// Grey levels from intensities (`None`: the sample has none): the intensities'
    /// 0.5th to 99.5th percentile, over every sample that has one, stretched onto 0 to
    /// 255, so that scanners of any intensity scale (0 to 1, 12 bits, 16 bits) give a
    /// readable picture and a few saturated returns do not flatten it. Returns the
    /// grey levels and the range used.
    pub fn intensity(values: &[Option<f32>]) -> (Self, Option<(f32, f32)>) {
        let mut finite: Vec<f32> = values
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        if finite.is_empty() {
            return (
                SampleColors {
                    colors: vec![None; values.len()],
                },
                None,
            );
        }
        finite.sort_unstable_by(f32::total_cmp);
        let at = |q: f64| finite[((finite.len() - 1) as f64 * q).round() as usize];
        let (lo, hi) = (at(0.005), at(0.995));
        let grey = |v: f32| -> [u8; 3] {
            let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
            let g = (t.clamp(0.0, 1.0) * 255.0).round() as u8;
            [g, g, g]
        };
        let colors = values
            .iter()
            .map(|v| v.filter(|v| v.is_finite()).map(grey))
            .collect();
        (SampleColors { colors }, Some((lo, hi)))
    }
}

/// The vertex colours of [`blend`] and how many vertices no coloured sample reached.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Blend {
    /// One per vertex.
    pub colors: Vec<[u8; 3]>,
    /// Vertices no coloured sample reaches ([`NO_COLOR`]).
    pub uncoloured: usize,
}

/// The colour at `v`: the kernel-weighted mean of the coloured samples reaching it, or
/// `None` when none does. The sums run in the samples' order (f64), so the colour does
/// not depend on the thread count.
pub fn color_at(samples: &MlsSamples, colors: &SampleColors, v: [f32; 3]) -> Option<[u8; 3]> {
    let q = v.map(f64::from);
    let found = candidates(samples, q, 0.0);
    let nb = neighborhood_among(samples, q, &found);
    let mut acc = [0.0f64; 3];
    let mut sum = 0.0f64;
    for (&i, &phi) in nb.index.iter().zip(&nb.phi) {
        if let Some(c) = colors.colors[i as usize] {
            for k in 0..3 {
                acc[k] += phi * c[k] as f64;
            }
            sum += phi;
        }
    }
    (sum > 0.0).then(|| acc.map(|a| (a / sum).round().clamp(0.0, 255.0) as u8))
}

/// The colour of every vertex ([`color_at`]), in parallel.
pub fn blend(samples: &MlsSamples, colors: &SampleColors, vertices: &[[f32; 3]]) -> Blend {
    assert_eq!(
        colors.colors.len(),
        samples.len(),
        "one colour entry per sample"
    );
    let found = parallel::map_slice(vertices, |v| color_at(samples, colors, *v));
    let uncoloured = found.iter().filter(|c| c.is_none()).count();
    Blend {
        colors: found.into_iter().map(|c| c.unwrap_or(NO_COLOR)).collect(),
        uncoloured,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(weights: &[f32]) -> MlsSamples {
        let n = weights.len();
        let p: Vec<[f32; 3]> = (0..n).map(|i| [i as f32 * 0.1, 0.0, 0.0]).collect();
        MlsSamples::new(&p, &vec![[0.0, 0.0, 1.0]; n], weights, &vec![0.1; n])
    }

    #[test]
    fn one_colour_is_kept_exactly_and_uncoloured_samples_do_not_blend() {
        let s = line(&[1.0; 5]);
        let c = SampleColors {
            colors: vec![Some([200, 10, 30]), None, Some([200, 10, 30]), None, None],
        };
        assert_eq!(color_at(&s, &c, [0.1, 0.0, 0.0]), Some([200, 10, 30]));
        // Far from every sample (beyond 3 h), nothing reaches.
        assert_eq!(color_at(&s, &c, [5.0, 0.0, 0.0]), None);
        let b = blend(&s, &c, &[[0.1, 0.0, 0.0], [5.0, 0.0, 0.0]]);
        assert_eq!(b.colors, vec![[200, 10, 30], NO_COLOR]);
        assert_eq!(b.uncoloured, 1);
    }

    #[test]
    fn the_blend_follows_the_weights() {
        // Two samples at the same place, red with weight 3, blue with weight 1.
        let p = vec![[0.0f32; 3]; 2];
        let s = MlsSamples::new(&p, &[[0.0, 0.0, 1.0]; 2], &[3.0, 1.0], &[0.1, 0.1]);
        let c = SampleColors {
            colors: vec![Some([255, 0, 0]), Some([0, 0, 255])],
        };
        // 3/4 of 255 = 191.25, 1/4 = 63.75.
        assert_eq!(color_at(&s, &c, [0.01, 0.0, 0.0]), Some([191, 0, 64]));
    }

    #[test]
    fn intensity_is_stretched_over_its_robust_range() {
        let mut v: Vec<Option<f32>> = (0..=1000).map(|i| Some(i as f32)).collect();
        v.push(None);
        v.push(Some(f32::NAN));
        let (c, range) = SampleColors::intensity(&v);
        assert_eq!(range, Some((5.0, 995.0)));
        assert_eq!(c.colors[0], Some([0; 3]));
        assert_eq!(c.colors[500], Some([128; 3]));
        assert_eq!(c.colors[1000], Some([255; 3]));
        assert_eq!(c.colors[1001], None);
        assert_eq!(c.colors[1002], None);
        assert_eq!(c.coloured(), 1001);
        let (none, range) = SampleColors::intensity(&[None, None]);
        assert_eq!((none.coloured(), range), (0, None));
    }
}
