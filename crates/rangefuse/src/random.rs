//! Seeded, counter-based random numbers: the one place that makes them.
//!
//! Every draw is a pure function of a seed, a stream and a counter (the splitmix64
//! output function of Steele, Lea and Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014), so that draw `n` is the same whichever thread asks for it
//! and in whatever order: results that use it are identical for any thread count.
//! Not for cryptography.

/// The splitmix64 output for counter `n` of stream `seed`.
#[inline]
pub fn splitmix(seed: u64, n: u64) -> u64 {
    let mut z = seed
        .wrapping_mul(0xd1b54a32d192ed03)
        .wrapping_add(n.wrapping_add(1).wrapping_mul(0x9e3779b97f4a7c15));
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

/// Uniform in `[0, 1)` with 53 random bits: draw `n` of stream `seed`.
#[inline]
pub fn unit(seed: u64, n: u64) -> f64 {
    (splitmix(seed, n) >> 11) as f64 / (1u64 << 53) as f64
}

/// A stream of draws identified by a seed and a list of keys (for example a view and a
/// purpose), read at explicit counters. Two streams with different keys are unrelated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stream {
    key: u64,
}

impl Stream {
    /// The stream of `seed` and `keys`.
    pub fn new(seed: u64, keys: &[u64]) -> Self {
        let mut key = splitmix(seed, 0x5157_7eed);
        for (i, &k) in keys.iter().enumerate() {
            key = splitmix(key ^ k.wrapping_mul(0x2545f4914f6cdd1d), i as u64 + 1);
        }
        Stream { key }
    }

    /// Raw 64 random bits at counter `n`.
    #[inline]
    pub fn bits(&self, n: u64) -> u64 {
        splitmix(self.key, n)
    }

    /// Uniform in `[0, 1)` at counter `n`.
    #[inline]
    pub fn unit(&self, n: u64) -> f64 {
        unit(self.key, n)
    }

    /// Uniform in `[lo, hi)` at counter `n`.
    #[inline]
    pub fn uniform(&self, n: u64, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit(n)
    }

    /// Standard normal (mean 0, variance 1) from counters `2n` and `2n + 1`, by the
    /// Box-Muller transform (Box and Muller, Ann. Math. Statist. 1958).
    #[inline]
    pub fn normal(&self, n: u64) -> f64 {
        // 1 - u is in (0, 1]: the logarithm is finite.
        let u = 1.0 - self.unit(2 * n);
        let v = self.unit(2 * n + 1);
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// A unit vector uniform on the sphere from counters `2n` and `2n + 1`.
    pub fn direction(&self, n: u64) -> [f64; 3] {
        let z = 2.0 * self.unit(2 * n) - 1.0;
        let phi = std::f64::consts::TAU * self.unit(2 * n + 1);
        let r = (1.0 - z * z).max(0.0).sqrt();
        [r * phi.cos(), r * phi.sin(), z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_and_independence_of_streams() {
        let s = Stream::new(7, &[1, 2]);
        let n = 200_000;
        let (mut m, mut m2) = (0.0, 0.0);
        for i in 0..n {
            let x = s.normal(i);
            m += x;
            m2 += x * x;
        }
        m /= n as f64;
        m2 /= n as f64;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) = 0.0032 for the
        // variance.
        assert!(m.abs() < 0.01, "{m}");
        assert!((m2 - 1.0).abs() < 0.015, "{m2}");
        let u: f64 = (0..n).map(|i| s.unit(i)).sum::<f64>() / n as f64;
        assert!((u - 0.5).abs() < 0.003, "{u}");
        assert_eq!(Stream::new(7, &[1, 2]), s);
        assert_ne!(Stream::new(7, &[2, 1]).bits(0), s.bits(0));
        assert_ne!(Stream::new(8, &[1, 2]).bits(0), s.bits(0));
        let d = s.direction(3);
        assert!((d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - 1.0).abs() < 1e-12);
        let mean_z: f64 = (0..n).map(|i| s.direction(i)[2]).sum::<f64>() / n as f64;
        assert!(mean_z.abs() < 0.01, "{mean_z}");
    }
}
