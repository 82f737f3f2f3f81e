//! Seeded randomness whose result does not depend on the thread count.
//!
//! Every draw is a hash of `(seed, stream, index)` through the SplitMix64 finaliser, so
//! item `i` gets the same number whichever thread handles it and in whatever order: a
//! sequential generator shared by rayon workers could not promise that. Written by hand
//! because the whole generator is the 6-line finaliser (Steele, Lea, Flood 2014, also
//! the seeding function of the xoshiro family); a crate would add a dependency for it
//! and would still need this indexing scheme on top.

/// SplitMix64 finaliser: a bijective 64-bit mix with full avalanche.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// 64 random bits for item `index` of stream `stream` under `seed`.
pub fn bits(seed: u64, stream: u64, index: u64) -> u64 {
    mix(mix(mix(seed) ^ stream) ^ index)
}

/// A uniform number in `[0, 1)` for item `index` of stream `stream` under `seed`.
pub fn unit(seed: u64, stream: u64, index: u64) -> f64 {
    (bits(seed, stream, index) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniformly distributed unit vector (from two draws: `index` uses the stream's items
/// `2 index` and `2 index + 1`).
pub fn unit_vector(seed: u64, stream: u64, index: u64) -> [f64; 3] {
    let z = 2.0 * unit(seed, stream, 2 * index) - 1.0;
    let phi = 2.0 * std::f64::consts::PI * unit(seed, stream, 2 * index + 1);
    let r = (1.0 - z * z).max(0.0).sqrt();
    [r * phi.cos(), r * phi.sin(), z]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_uniform_and_repeatable() {
        let n = 100_000;
        let mut hist = [0usize; 10];
        let mut mean = 0.0;
        for i in 0..n {
            let u = unit(7, 1, i);
            assert!((0.0..1.0).contains(&u));
            assert_eq!(u, unit(7, 1, i));
            hist[(u * 10.0) as usize] += 1;
            mean += u;
        }
        mean /= n as f64;
        assert!((mean - 0.5).abs() < 0.005, "mean {mean}");
        for h in hist {
            assert!((h as f64 - 10_000.0).abs() < 400.0, "bin {h}");
        }
        assert_ne!(unit(7, 1, 3), unit(8, 1, 3));
        assert_ne!(unit(7, 1, 3), unit(7, 2, 3));
    }

    #[test]
    fn unit_vectors_are_unit_and_centred() {
        let mut sum = [0.0f64; 3];
        for i in 0..20_000 {
            let v = unit_vector(3, 0, i);
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            assert!((l - 1.0).abs() < 1e-12);
            for a in 0..3 {
                sum[a] += v[a] / 20_000.0;
            }
        }
        assert!(sum.iter().all(|s| s.abs() < 0.02), "{sum:?}");
    }
}
