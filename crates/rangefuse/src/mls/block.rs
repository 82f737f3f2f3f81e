//! The samples near a region as one contiguous block, and the kernel sums over it: the
//! inner loop of the field stage (docs/design.md section 6).
//!
//! The corners of one brick of the lattice share almost all their neighbours, so the
//! field stage gathers the samples a brick can reach once ([`SampleBlock::gather`]: one
//! k-d tree query per brick instead of one per corner and iteration), and every corner
//! then picks its own candidates from that block by a linear scan
//! ([`SampleBlock::select`]), which keeps the samples' order.
//!
//! Layout and precision. A block is a structure of arrays in `f32`, with positions
//! *relative to the block's centre* (the brick's): within a brick they are a few
//! support radii, so `f32` resolves them to about `1e-7 h`, where absolute coordinates
//! would give `1e-7` of the scan's extent. The kernel `exp(-d^2 / h^2)`, the sums of the
//! kernel values, of the normals and of the surfel step are `f32`: each is a weighted
//! mean of a few hundred terms of the same sign or of size `h`, whose rounding (about
//! `1e-6` relative) is three orders below the projection's tolerance (`1e-3 h`) and
//! the quantisation of the output (`f32` vertices). What is `f64`: the iterate's position,
//! the step it takes and the returned distance, which accumulate over iterations and
//! are differences of nearly equal world coordinates; the robust operator's refits,
//! which subtract nearly equal means.
//!
//! Determinism. The loops run over [`LANES`] entries at a time with one accumulator per
//! lane and quantity, and the lanes are summed in a fixed order at the end: on x86-64
//! with AVX2 the loops are written in AVX2 registers (`simd`, chosen at run time),
//! elsewhere in portable code doing the same operations in the same order, so a sum is
//! the same bits on every machine and for any number of threads. A corner's candidates are exactly the samples that pass
//! [`SampleBlock::select`]'s test, in the samples' order, whatever superset they were
//! picked from; a tile holding every sample within its halo therefore computes the same
//! bits as the whole set ([`crate::pipeline::tiles`]).
//!
//! The exponential is a polynomial ([`exp_neg`]) rather than `f32::exp`, because a
//! call to the C library's `expf` cannot be vectorised; its relative error (below
//! `2e-7` on the kernel's range) is that of `expf` within a few units in the last place.

use multiversion::multiversion;

use super::kernel::{candidates, CUTOFF};
use super::samples::MlsSamples;

/// Entries processed together by the kernel loops.
pub const LANES: usize = 8;

/// What the kernel says at a point: the sums a neighbourhood gives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KernelSums {
    /// Sum of the kernel values `phi_i`.
    pub sum: f64,
    /// Sum of the unweighted kernels (the support test's coverage).
    pub coverage: f64,
    /// Distance to the nearest sample whose kernel reaches (+inf if none).
    pub nearest: f64,
    /// Samples whose kernel reaches (within `3 h_i`): with the coverage, how densely
    /// the samples of the support are spaced (the support test's local density,
    /// [`super::SupportParams`]).
    pub count: f64,
    /// `sum phi_i n_i`.
    pub normal: [f64; 3],
    /// `sum phi_i (p - x_i) . n_i`.
    pub plane: f64,
}

/// Samples relative to a centre, as structure of arrays (see the module docs), padded
/// to a multiple of [`LANES`] with entries that no point reaches.
#[derive(Debug, Clone, Default)]
pub struct SampleBlock {
    centre: [f64; 3],
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    nx: Vec<f32>,
    ny: Vec<f32>,
    nz: Vec<f32>,
    /// Weight times mass, `w_i m_i` ([`super::kernel`]).
    wm: Vec<f32>,
    /// `1 / h_i^2`.
    inv_h2: Vec<f32>,
    /// `3 h_i`, the kernel's reach (0 for padding).
    reach: Vec<f32>,
    /// `(3 h_i)^2` (-1 for padding: no distance passes).
    cut2: Vec<f32>,
    /// Sample index of each entry.
    index: Vec<u32>,
    /// Entries without the padding.
    len: usize,
}

impl SampleBlock {
    /// Number of samples in the block (without the padding).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Number of entries with the padding (what the kernel loops run over).
    pub fn padded_len(&self) -> usize {
        self.index.len()
    }

    /// True when the block holds no sample.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The centre the positions are relative to (world units).
    pub fn centre(&self) -> [f64; 3] {
        self.centre
    }

    /// The sample indices of the entries, in order.
    pub fn indices(&self) -> &[u32] {
        &self.index[..self.len]
    }

    /// `p` (world) relative to the centre, in `f32`.
    pub fn relative(&self, p: [f64; 3]) -> [f32; 3] {
        [0, 1, 2].map(|a| (p[a] - self.centre[a]) as f32)
    }

    fn clear(&mut self, centre: [f64; 3]) {
        self.centre = centre;
        self.len = 0;
        for v in [
            &mut self.x,
            &mut self.y,
            &mut self.z,
            &mut self.nx,
            &mut self.ny,
            &mut self.nz,
            &mut self.wm,
            &mut self.inv_h2,
            &mut self.reach,
            &mut self.cut2,
        ] {
            v.clear();
        }
        self.index.clear();
    }

    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        p: [f32; 3],
        n: [f32; 3],
        wm: f32,
        inv_h2: f32,
        reach: f32,
        cut2: f32,
        i: u32,
    ) {
        self.x.push(p[0]);
        self.y.push(p[1]);
        self.z.push(p[2]);
        self.nx.push(n[0]);
        self.ny.push(n[1]);
        self.nz.push(n[2]);
        self.wm.push(wm);
        self.inv_h2.push(inv_h2);
        self.reach.push(reach);
        self.cut2.push(cut2);
        self.index.push(i);
    }

    fn pad(&mut self) {
        self.len = self.index.len();
        while !self.index.len().is_multiple_of(LANES) {
            self.push([0.0; 3], [0.0; 3], 0.0, 0.0, 0.0, -1.0, u32::MAX);
        }
    }

    /// Every sample of `s` whose kernel may reach a point within `extent` of `centre`
    /// (world units), in the samples' order: one query per radius class.
    pub fn gather(&mut self, s: &MlsSamples, centre: [f64; 3], extent: f64) {
        self.clear(centre);
        // A little beyond the kernel's reach, so that the selections made from this
        // block (tested in relative f32 coordinates) never miss a sample that the
        // tree's absolute f32 test left out.
        let slack = 1e-3 * s.h_min as f64;
        let found = candidates(s, centre, extent + slack);
        let many = s.classes.len() > 1 || s.h_max > s.h_min;
        for i in found {
            let k = i as usize;
            let x = s.points[k];
            let h = s.radii[k] as f64;
            let mass = if many {
                (s.h_min as f64 / h).powi(2)
            } else {
                1.0
            };
            let reach = (CUTOFF as f64 * h) as f32;
            self.push(
                [0, 1, 2].map(|a| (x[a] as f64 - centre[a]) as f32),
                s.normals[k],
                (s.weights[k] as f64 * mass) as f32,
                (1.0 / (h * h)) as f32,
                reach,
                reach * reach,
                i,
            );
        }
        self.pad();
    }

    /// The entries of `from` whose kernel reaches a point within `reach` of `c`
    /// (relative to `from`'s centre): `|x_i - c| <= 3 h_i + reach`, tested in `f32`;
    /// the order of `from` is kept. `keep` is scratch space.
    pub fn select(&mut self, from: &SampleBlock, c: [f32; 3], reach: f32, keep: &mut Vec<u32>) {
        let m = select_mask(from, c, reach, keep);
        let keep = &keep[..m];
        self.centre = from.centre;
        let pick = |to: &mut Vec<f32>, v: &[f32]| {
            to.clear();
            to.extend(keep.iter().map(|&k| v[k as usize]));
        };
        pick(&mut self.x, &from.x);
        pick(&mut self.y, &from.y);
        pick(&mut self.z, &from.z);
        pick(&mut self.nx, &from.nx);
        pick(&mut self.ny, &from.ny);
        pick(&mut self.nz, &from.nz);
        pick(&mut self.wm, &from.wm);
        pick(&mut self.inv_h2, &from.inv_h2);
        pick(&mut self.reach, &from.reach);
        pick(&mut self.cut2, &from.cut2);
        self.index.clear();
        self.index
            .extend(keep.iter().map(|&k| from.index[k as usize]));
        self.pad();
    }

    /// The kernel at `p` (relative): the sums, and `phi_i` of every entry in
    /// `scratch.phi` (0 where the kernel does not reach).
    pub fn kernel(&self, p: [f32; 3], scratch: &mut KernelScratch) -> KernelSums {
        kernel_sums(self, p, scratch)
    }

    /// The surfel step's sums at `p` (relative) along the unit normal `n`, after
    /// [`Self::kernel`] at `p` with the same scratch: `(sum phi_i ((1 - c) a_i b_i +
    /// c d_i . n), sum phi_i ((1 - c) b_i^2 + c))` ([`super::surfel`]).
    pub fn surfel_step(
        &self,
        p: [f32; 3],
        n: [f32; 3],
        scratch: &mut KernelScratch,
        c: f32,
    ) -> (f64, f64) {
        surfel_sums(self, p, n, scratch, c)
    }
}

/// The entries of `from` within `3 h_i + reach` of `c`, their positions written to
/// the front of `keep` (scratch space: twice the entries); returns how many. The distance test is an element-wise loop
/// (compiled for AVX2 too, like [`kernel_sums`]), the compaction a branch-free one.
#[multiversion(targets("x86_64+avx2"))]
fn select_mask(from: &SampleBlock, c: [f32; 3], reach: f32, keep: &mut Vec<u32>) -> usize {
    let n = from.len;
    let (x, y, z, r3) = (&from.x[..n], &from.y[..n], &from.z[..n], &from.reach[..n]);
    keep.clear();
    keep.resize(2 * n, 0);
    let (keep, inside) = keep.split_at_mut(n);
    for k in 0..n {
        let d = [x[k] - c[0], y[k] - c[1], z[k] - c[2]];
        let r = r3[k] + reach;
        inside[k] = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= r * r) as u32;
    }
    let mut m = 0;
    for (k, &i) in inside.iter().enumerate() {
        keep[m] = k as u32;
        m += i as usize;
    }
    m
}

/// Scratch space of the kernel loops, one per thread of evaluation.
#[derive(Debug, Clone, Default)]
pub struct KernelScratch {
    /// `phi_i` of the last [`SampleBlock::kernel`], per entry (0 beyond the kernel).
    pub phi: Vec<f32>,
}

impl KernelScratch {
    fn resize(&mut self, n: usize) {
        // Every entry is written before it is read: no need to clear.
        if self.phi.len() < n {
            self.phi.resize(n, 0.0);
        }
    }
}

/// `LANES` entries of `v` from `o`, as an array (one bounds check per chunk).
#[inline(always)]
fn lanes(v: &[f32], o: usize) -> &[f32; LANES] {
    v[o..o + LANES]
        .try_into()
        .expect("a chunk of LANES entries")
}

/// The `f64` sum of the lanes, in order.
fn total(acc: &[f32; LANES]) -> f64 {
    acc.iter().map(|&v| v as f64).sum()
}

/// The per-lane accumulators of [`kernel_sums`]: lane `l` holds the sum over the
/// entries `l, l + LANES, l + 2 LANES, ...` in that order.
#[derive(Debug, Clone, Copy, PartialEq)]
struct KernelLanes {
    sum: [f32; LANES],
    coverage: [f32; LANES],
    count: [u32; LANES],
    near: [f32; LANES],
    normal: [[f32; LANES]; 3],
    plane: [f32; LANES],
}

impl KernelLanes {
    fn sums(&self) -> KernelSums {
        KernelSums {
            sum: total(&self.sum),
            coverage: total(&self.coverage),
            count: self.count.iter().map(|&c| c as f64).sum(),
            nearest: (self.near.iter().cloned().fold(f32::INFINITY, f32::min) as f64).sqrt(),
            normal: self.normal.map(|a| total(&a)),
            plane: total(&self.plane),
        }
    }
}

/// [`SampleBlock::kernel`]'s loop: one pass over the entries, [`LANES`] at a time,
/// one accumulator per lane and quantity (independent chains, so that no addition
/// waits on the one before), the lanes added in order at the end. On x86-64 with AVX2
/// (detected at run time) the pass is [`simd`]'s, elsewhere [`kernel_lanes`]: the same
/// operations in the same order (no fused multiply-add), so the same bits.
fn kernel_sums(b: &SampleBlock, p: [f32; 3], t: &mut KernelScratch) -> KernelSums {
    let n = b.index.len();
    t.resize(n);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is available (checked just above).
        return unsafe { simd::kernel_lanes(b, p, &mut t.phi[..n]) }.sums();
    }
    kernel_lanes(b, p, &mut t.phi[..n]).sums()
}

/// [`kernel_sums`]'s pass in portable code, `phi_i` written to `phi`.
fn kernel_lanes(b: &SampleBlock, p: [f32; 3], phi: &mut [f32]) -> KernelLanes {
    let mut a = KernelLanes {
        sum: [0.0; LANES],
        coverage: [0.0; LANES],
        count: [0; LANES],
        near: [f32::INFINITY; LANES],
        normal: [[0.0; LANES]; 3],
        plane: [0.0; LANES],
    };
    for o in (0..phi.len()).step_by(LANES) {
        let (x, y, z) = (lanes(&b.x, o), lanes(&b.y, o), lanes(&b.z, o));
        let (nx, ny, nz) = (lanes(&b.nx, o), lanes(&b.ny, o), lanes(&b.nz, o));
        let (wm, ih2, cut2) = (lanes(&b.wm, o), lanes(&b.inv_h2, o), lanes(&b.cut2, o));
        for l in 0..LANES {
            let d = [p[0] - x[l], p[1] - y[l], p[2] - z[l]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let inside = d2 <= cut2[l];
            let e = exp_neg(-d2 * ih2[l]);
            let g = if inside { e } else { 0.0 };
            let f = wm[l] * g;
            phi[o + l] = f;
            a.sum[l] += f;
            a.coverage[l] += g;
            a.count[l] += inside as u32;
            let dn = if inside { d2 } else { f32::INFINITY };
            a.near[l] = if dn < a.near[l] { dn } else { a.near[l] };
            a.normal[0][l] += f * nx[l];
            a.normal[1][l] += f * ny[l];
            a.normal[2][l] += f * nz[l];
            a.plane[l] += f * (d[0] * nx[l] + d[1] * ny[l] + d[2] * nz[l]);
        }
    }
    a
}

/// [`SampleBlock::surfel_step`]'s loop, dispatched like [`kernel_sums`].
fn surfel_sums(b: &SampleBlock, p: [f32; 3], n: [f32; 3], t: &KernelScratch, c: f32) -> (f64, f64) {
    let phi = &t.phi[..b.index.len()];
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is available (checked just above).
        let (num, den) = unsafe { simd::surfel_lanes(b, p, n, phi, c) };
        return (total(&num), total(&den));
    }
    let (num, den) = surfel_lanes(b, p, n, phi, c);
    (total(&num), total(&den))
}

/// [`surfel_sums`]'s pass in portable code.
fn surfel_lanes(
    b: &SampleBlock,
    p: [f32; 3],
    n: [f32; 3],
    phi: &[f32],
    c: f32,
) -> ([f32; LANES], [f32; LANES]) {
    let k1 = 1.0 - c;
    let mut num = [0.0f32; LANES];
    let mut den = [0.0f32; LANES];
    for o in (0..phi.len()).step_by(LANES) {
        let (x, y, z) = (lanes(&b.x, o), lanes(&b.y, o), lanes(&b.z, o));
        let (nx, ny, nz) = (lanes(&b.nx, o), lanes(&b.ny, o), lanes(&b.nz, o));
        let f = lanes(phi, o);
        for l in 0..LANES {
            let d = [p[0] - x[l], p[1] - y[l], p[2] - z[l]];
            let a = d[0] * nx[l] + d[1] * ny[l] + d[2] * nz[l];
            let bb = n[0] * nx[l] + n[1] * ny[l] + n[2] * nz[l];
            let dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
            num[l] += f[l] * (k1 * a * bb + c * dn);
            den[l] += f[l] * (k1 * bb * bb + c);
        }
    }
    (num, den)
}

/// `exp(x)` for `x <= 0` (arguments below -87 give `exp(-87)`), as a polynomial the
/// compiler vectorises: `x = k ln 2 + r` with `|r| <= ln 2 / 2` (Cody and Waite's
/// two-part `ln 2`), `exp(r)` by the degree-7 minimax polynomial of the Cephes
/// library's `expf`, and `2^k` put in the exponent bits.
#[inline(always)]
pub fn exp_neg(x: f32) -> f32 {
    let x = if x < EXP_MIN { EXP_MIN } else { x };
    let t = x * std::f32::consts::LOG2_E + SHIFT;
    let k = t - SHIFT;
    let r = x - k * LN2_HI - k * LN2_LO;
    let r2 = r * r;
    let [c0, c1, c2, c3, c4] = EXP_POLY;
    let poly = (((((c0 * r + c1) * r + c2) * r + c3) * r + c4) * r + 0.5) * r2 + r + 1.0;
    let e = (t.to_bits() as i32 - SHIFT.to_bits() as i32 + 127) << 23;
    poly * f32::from_bits(e as u32)
}

/// [`exp_neg`]'s smallest argument.
const EXP_MIN: f32 = -87.0;
/// `1.5 * 2^23`: adding it rounds to an integer.
const SHIFT: f32 = 12_582_912.0;
/// `ln 2` in two parts (Cody and Waite).
const LN2_HI: f32 = 0.693_359_4;
const LN2_LO: f32 = -2.121_944_4e-4;
/// The polynomial's coefficients of `r^7 ... r^3` (then `0.5 r^2 + r + 1`).
const EXP_POLY: [f32; 5] = [
    1.987_569_1e-4,
    1.398_199_9e-3,
    8.333_452e-3,
    4.166_579_6e-2,
    1.666_666_5e-1,
];

#[cfg(target_arch = "x86_64")]
mod simd;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mls::kernel::neighborhood;

    #[test]
    fn exp_matches_the_library_within_a_few_ulp() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let x = -20.0 * i as f32 / 200_000.0;
            let want = (x as f64).exp();
            let got = exp_neg(x) as f64;
            worst = worst.max(((got - want) / want).abs());
        }
        assert!(worst < 3e-7, "relative error {worst}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert!(exp_neg(-1000.0) > 0.0 && exp_neg(-1000.0) < 1e-37);
    }

    fn plane(s: f32) -> MlsSamples {
        let mut p = Vec::new();
        for j in 0..40 {
            for i in 0..40 {
                let (x, y) = (i as f32 * s, j as f32 * s);
                p.push([x, y, 0.1 * x + 0.002 * ((i * 7 + j * 3) % 5) as f32]);
            }
        }
        let n = vec![[-0.1, 0.0, 1.0]; p.len()];
        let w: Vec<f32> = (0..p.len()).map(|i| 0.5 + (i % 3) as f32 * 0.25).collect();
        MlsSamples::new(&p, &n, &w, &vec![1.5 * s; p.len()])
    }

    #[test]
    fn block_sums_are_the_neighbourhood_sums() {
        let s = 0.01;
        let m = plane(s);
        let centre = [0.2, 0.2, 0.02];
        let mut block = SampleBlock::default();
        block.gather(&m, centre, 0.05);
        let mut near = SampleBlock::default();
        let mut scratch = KernelScratch::default();
        for q in [[0.21, 0.19, 0.03], [0.18, 0.23, 0.015], [0.2, 0.2, 0.06]] {
            near.select(&block, block.relative(q), 0.0, &mut Vec::new());
            let k = near.kernel(near.relative(q), &mut scratch);
            let nb = neighborhood(&m, q);
            assert!(near.indices().len() >= nb.index.len());
            assert!(
                (k.sum - nb.sum).abs() < 1e-5 * nb.sum,
                "{} {}",
                k.sum,
                nb.sum
            );
            assert!((k.coverage - nb.coverage).abs() < 1e-5 * nb.coverage);
            assert_eq!(k.count, nb.index.len() as f64);
            assert!((k.nearest - nb.nearest).abs() < 1e-7);
            let kept: Vec<u32> = near
                .indices()
                .iter()
                .zip(&scratch.phi)
                .filter(|(_, &f)| f > 0.0)
                .map(|(&i, _)| i)
                .collect();
            assert_eq!(kept, nb.index);
        }
    }

    #[test]
    fn the_avx2_loops_are_the_portable_loops_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            let m = plane(0.01);
            let mut block = SampleBlock::default();
            block.gather(&m, [0.2, 0.2, 0.02], 0.06);
            assert!(block.padded_len() > 8 * LANES);
            let n = block.padded_len();
            for q in [[0.21, 0.19, 0.03], [0.2, 0.2, 0.02], [0.25, 0.2, 0.2]] {
                let p = block.relative(q);
                let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
                let portable = kernel_lanes(&block, p, &mut a);
                // SAFETY: AVX2 is available (checked above).
                let vector = unsafe { simd::kernel_lanes(&block, p, &mut b) };
                assert_eq!(portable, vector);
                assert_eq!(a, b);
                let dir = [0.1, -0.2, 0.97];
                let portable = surfel_lanes(&block, p, dir, &a, 0.3);
                // SAFETY: as above.
                let vector = unsafe { simd::surfel_lanes(&block, p, dir, &a, 0.3) };
                assert_eq!(portable, vector);
            }
        }
    }

    #[test]
    fn selection_keeps_order_and_does_not_depend_on_the_superset() {
        let m = plane(0.01);
        let (mut wide, mut narrow) = (SampleBlock::default(), SampleBlock::default());
        wide.gather(&m, [0.2, 0.2, 0.0], 0.1);
        narrow.gather(&m, [0.2, 0.2, 0.0], 0.03);
        assert!(wide.len() > narrow.len());
        let c = wide.relative([0.205, 0.195, 0.02]);
        let (mut a, mut b) = (SampleBlock::default(), SampleBlock::default());
        a.select(&wide, c, 0.004, &mut Vec::new());
        b.select(&narrow, c, 0.004, &mut Vec::new());
        assert_eq!(a.indices(), b.indices());
        assert!(a.indices().windows(2).all(|w| w[0] < w[1]));
        let (mut pa, mut pb) = (KernelScratch::default(), KernelScratch::default());
        let (ka, kb) = (a.kernel(c, &mut pa), b.kernel(c, &mut pb));
        assert_eq!(ka, kb);
    }
}
