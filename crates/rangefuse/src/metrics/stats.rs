//! Summary statistics of a set of distances (mean, percentiles, maximum, fraction far).

/// Summary of `#D` distances, in the distances' units (world units for the metrics of
/// this module). Every field but `count` and `far` is NaN when there is no distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistanceStats {
    /// Number of distances summarised.
    pub count: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// 50th percentile (see [`percentile`] for the definition).
    pub median: f64,
    /// 90th percentile.
    pub p90: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest distance.
    pub max: f64,
    /// The threshold of `far_fraction`.
    pub far: f64,
    /// Fraction (0 to 1) of the distances strictly greater than `far`.
    pub far_fraction: f64,
}

impl DistanceStats {
    /// Summarises `distances` (`#D`, any order; NaN sorts last), with `far` the
    /// threshold of [`DistanceStats::far_fraction`]. Deterministic: the mean is summed in
    /// the given order, in f64.
    pub fn from_distances(distances: &[f64], far: f64) -> Self {
        let n = distances.len();
        if n == 0 {
            return DistanceStats {
                count: 0,
                mean: f64::NAN,
                median: f64::NAN,
                p90: f64::NAN,
                p95: f64::NAN,
                p99: f64::NAN,
                max: f64::NAN,
                far,
                far_fraction: f64::NAN,
            };
        }
        let mean = distances.iter().sum::<f64>() / n as f64;
        let far_count = distances.iter().filter(|&&d| d > far).count();
        let mut sorted = distances.to_vec();
        crate::parallel::sort_unstable_by(&mut sorted, f64::total_cmp);
        DistanceStats {
            count: n,
            mean,
            median: percentile(&sorted, 0.5),
            p90: percentile(&sorted, 0.9),
            p95: percentile(&sorted, 0.95),
            p99: percentile(&sorted, 0.99),
            max: sorted[n - 1],
            far,
            far_fraction: far_count as f64 / n as f64,
        }
    }
}

/// The `q` quantile (`0 <= q <= 1`) of ascending `sorted` values, interpolating linearly
/// between the two nearest order statistics at rank `q * (#D - 1)` (numpy's default
/// "linear" method; the median of an even count is the mean of the middle two). NaN
/// for an empty slice.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let rank = q.clamp(0.0, 1.0) * (n - 1) as f64;
    let i = rank.floor() as usize;
    let t = rank - i as f64;
    if i + 1 >= n {
        return sorted[n - 1];
    }
    if t == 0.0 {
        return sorted[i];
    }
    sorted[i] + t * (sorted[i + 1] - sorted[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_sets() {
        let s = DistanceStats::from_distances(&[4.0, 1.0, 3.0, 2.0], 2.5);
        assert_eq!(s.count, 4);
        assert_eq!(s.mean, 2.5);
        assert_eq!(s.median, 2.5);
        assert_eq!(s.max, 4.0);
        assert_eq!(s.far_fraction, 0.5);
        assert!((s.p90 - 3.7).abs() < 1e-12);
        let one = DistanceStats::from_distances(&[7.0], 1.0);
        assert_eq!((one.median, one.p99, one.max), (7.0, 7.0, 7.0));
        let none = DistanceStats::from_distances(&[], 1.0);
        assert!(none.mean.is_nan() && none.p95.is_nan() && none.far_fraction.is_nan());
        let v: Vec<f64> = (0..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.95), 95.0);
        assert_eq!(percentile(&v, 0.0), 0.0);
        assert_eq!(percentile(&v, 1.0), 100.0);
    }
}
