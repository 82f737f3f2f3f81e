//! The kernel loops of [`super`] in AVX2 registers: [`LANES`] entries per instruction,
//! one register per accumulated quantity.
//!
//! Written by hand because the compiler does not vectorise these loops by itself: a
//! sum of `f32` may not be reordered, so its loop vectoriser leaves a reduction scalar,
//! and the lane-by-lane form ([`super::kernel_lanes`]) is too large for its
//! straight-line vectoriser once the exponential is inlined. Each function here does,
//! lane for lane, the operations of its portable twin in the same order (a multiply
//! then an add, never a fused multiply-add), so both give the same bits; the tests
//! compare them.

use std::arch::x86_64::*;

use super::{KernelLanes, SampleBlock, EXP_MIN, EXP_POLY, LANES, LN2_HI, LN2_LO, SHIFT};

/// `LANES` entries of `v` from `o`.
#[inline]
#[target_feature(enable = "avx2")]
fn load(v: &[f32], o: usize) -> __m256 {
    let a: &[f32; LANES] = v[o..o + LANES]
        .try_into()
        .expect("a chunk of LANES entries");
    // SAFETY: `a` is LANES = 8 readable f32; the load has no alignment requirement.
    unsafe { _mm256_loadu_ps(a.as_ptr()) }
}

/// The lanes of `v`.
#[inline]
#[target_feature(enable = "avx2")]
fn lanes_of(v: __m256) -> [f32; LANES] {
    let mut a = [0.0f32; LANES];
    // SAFETY: `a` is LANES = 8 writable f32; the store has no alignment requirement.
    unsafe { _mm256_storeu_ps(a.as_mut_ptr(), v) };
    a
}

/// `a * b + c`, rounded twice like the portable code.
#[inline]
#[target_feature(enable = "avx2")]
fn mul_add(a: __m256, b: __m256, c: __m256) -> __m256 {
    _mm256_add_ps(_mm256_mul_ps(a, b), c)
}

/// [`super::exp_neg`] of every lane.
#[inline]
#[target_feature(enable = "avx2")]
fn exp_neg(x: __m256) -> __m256 {
    let min = _mm256_set1_ps(EXP_MIN);
    let x = _mm256_blendv_ps(x, min, _mm256_cmp_ps::<_CMP_LT_OQ>(x, min));
    let shift = _mm256_set1_ps(SHIFT);
    let t = mul_add(x, _mm256_set1_ps(std::f32::consts::LOG2_E), shift);
    let k = _mm256_sub_ps(t, shift);
    let r = _mm256_sub_ps(
        _mm256_sub_ps(x, _mm256_mul_ps(k, _mm256_set1_ps(LN2_HI))),
        _mm256_mul_ps(k, _mm256_set1_ps(LN2_LO)),
    );
    let r2 = _mm256_mul_ps(r, r);
    let [c0, c1, c2, c3, c4] = EXP_POLY.map(|c| _mm256_set1_ps(c));
    let mut poly = mul_add(c0, r, c1);
    poly = mul_add(poly, r, c2);
    poly = mul_add(poly, r, c3);
    poly = mul_add(poly, r, c4);
    poly = mul_add(poly, r, _mm256_set1_ps(0.5));
    poly = _mm256_add_ps(mul_add(poly, r2, r), _mm256_set1_ps(1.0));
    let bits = _mm256_sub_epi32(
        _mm256_castps_si256(t),
        _mm256_set1_epi32(SHIFT.to_bits() as i32),
    );
    let e = _mm256_slli_epi32::<23>(_mm256_add_epi32(bits, _mm256_set1_epi32(127)));
    _mm256_mul_ps(poly, _mm256_castsi256_ps(e))
}

/// `a . b` of three lanes' vectors, summed in the portable code's order.
#[inline]
#[target_feature(enable = "avx2")]
fn dot(a: [__m256; 3], b: [__m256; 3]) -> __m256 {
    _mm256_add_ps(
        _mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1])),
        _mm256_mul_ps(a[2], b[2]),
    )
}

/// `p - x_i` and `n_i` of the `LANES` entries of `b` from `o`.
#[inline]
#[target_feature(enable = "avx2")]
fn offsets(pv: [__m256; 3], b: &SampleBlock, o: usize) -> ([__m256; 3], [__m256; 3]) {
    let d = [
        _mm256_sub_ps(pv[0], load(&b.x, o)),
        _mm256_sub_ps(pv[1], load(&b.y, o)),
        _mm256_sub_ps(pv[2], load(&b.z, o)),
    ];
    (d, [load(&b.nx, o), load(&b.ny, o), load(&b.nz, o)])
}

/// [`super::kernel_lanes`] in AVX2.
#[target_feature(enable = "avx2")]
pub(super) fn kernel_lanes(b: &SampleBlock, p: [f32; 3], phi: &mut [f32]) -> KernelLanes {
    let zero = _mm256_setzero_ps();
    let inf = _mm256_set1_ps(f32::INFINITY);
    let sign = _mm256_set1_ps(-0.0);
    let pv = p.map(|c| _mm256_set1_ps(c));
    let (mut sum, mut coverage, mut near, mut plane) = (zero, zero, inf, zero);
    // The entries within reach, per lane: the comparison's mask is -1 (all bits set)
    // where true, so subtracting it counts (one integer operation).
    let mut count = _mm256_setzero_si256();
    let mut normal = [zero; 3];
    for o in (0..phi.len()).step_by(LANES) {
        let (d, nv) = offsets(pv, b, o);
        let d2 = dot(d, d);
        let inside = _mm256_cmp_ps::<_CMP_LE_OQ>(d2, load(&b.cut2, o));
        let e = exp_neg(_mm256_mul_ps(_mm256_xor_ps(d2, sign), load(&b.inv_h2, o)));
        let g = _mm256_and_ps(inside, e);
        let f = _mm256_mul_ps(load(&b.wm, o), g);
        let out: &mut [f32; LANES] = (&mut phi[o..o + LANES])
            .try_into()
            .expect("a chunk of LANES entries");
        // SAFETY: `out` is LANES = 8 writable f32; the store has no alignment requirement.
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), f) };
        sum = _mm256_add_ps(sum, f);
        coverage = _mm256_add_ps(coverage, g);
        count = _mm256_sub_epi32(count, _mm256_castps_si256(inside));
        let dn = _mm256_blendv_ps(inf, d2, inside);
        near = _mm256_blendv_ps(near, dn, _mm256_cmp_ps::<_CMP_LT_OQ>(dn, near));
        for a in 0..3 {
            normal[a] = mul_add(f, nv[a], normal[a]);
        }
        plane = mul_add(f, dot(d, nv), plane);
    }
    KernelLanes {
        sum: lanes_of(sum),
        coverage: lanes_of(coverage),
        count: {
            let mut a = [0u32; LANES];
            // SAFETY: `a` is LANES = 8 writable u32; the store has no alignment requirement.
            unsafe { _mm256_storeu_si256(a.as_mut_ptr().cast(), count) };
            a
        },
        near: lanes_of(near),
        normal: [
            lanes_of(normal[0]),
            lanes_of(normal[1]),
            lanes_of(normal[2]),
        ],
        plane: lanes_of(plane),
    }
}

/// [`super::surfel_lanes`] in AVX2.
#[target_feature(enable = "avx2")]
pub(super) fn surfel_lanes(
    b: &SampleBlock,
    p: [f32; 3],
    n: [f32; 3],
    phi: &[f32],
    c: f32,
) -> ([f32; LANES], [f32; LANES]) {
    let pv = p.map(|v| _mm256_set1_ps(v));
    let nn = n.map(|v| _mm256_set1_ps(v));
    let (k1, cv) = (_mm256_set1_ps(1.0 - c), _mm256_set1_ps(c));
    let (mut num, mut den) = (_mm256_setzero_ps(), _mm256_setzero_ps());
    for o in (0..phi.len()).step_by(LANES) {
        let (d, nv) = offsets(pv, b, o);
        let f = load(phi, o);
        let a = dot(d, nv);
        let bb = dot(nn, nv);
        let dn = dot(d, nn);
        let t = mul_add(_mm256_mul_ps(k1, a), bb, _mm256_mul_ps(cv, dn));
        num = mul_add(f, t, num);
        let s = mul_add(_mm256_mul_ps(k1, bb), bb, cv);
        den = mul_add(f, s, den);
    }
    (lanes_of(num), lanes_of(den))
}
