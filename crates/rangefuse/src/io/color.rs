//! Per-sample RGB colour as the scan readers store it: 8 bits a channel
//! ([`super::RawScan::colors`]), whatever range the file declares for its channels.
//!
//! A channel declared over `lo..=hi` (0..255 for bytes, 0..65535 for 16-bit fields,
//! 0..1 for floats, an E57 file's `colorLimits`) maps linearly onto 0..255, rounded to
//! the nearest: `round((v - lo) / (hi - lo) * 255)`, so that both ends are exact
//! (65535 and 1.0 become 255) and 8-bit values read back unchanged. A value outside
//! its range is clamped into it and a NaN becomes 0; [`Quantizer`] counts them, and
//! the reader turns the count into one warning line naming the file (bad values are
//! the data's problem, not a reason to refuse the scan).

/// The declared range of one colour channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Channel {
    lo: f64,
    hi: f64,
}

impl Channel {
    /// The channel of values `lo..=hi`; `None` unless both are finite and `hi > lo`.
    pub(crate) fn new(lo: f64, hi: f64) -> Option<Self> {
        (lo.is_finite() && hi.is_finite() && hi > lo).then_some(Channel { lo, hi })
    }

    /// Bytes, 0..255.
    pub(crate) const BYTE: Channel = Channel { lo: 0.0, hi: 255.0 };

    /// 16-bit values, 0..65535.
    pub(crate) const WORD: Channel = Channel {
        lo: 0.0,
        hi: 65535.0,
    };

    /// Floats, 0..1.
    pub(crate) const UNIT: Channel = Channel { lo: 0.0, hi: 1.0 };

    /// `v` on 0..255: `Ok` when `v` is within the range, else `Err` of the clamped
    /// value (0 for NaN).
    #[inline]
    pub(crate) fn quantize(&self, v: f64) -> Result<u8, u8> {
        if v >= self.lo && v <= self.hi {
            // The fraction first, then 255 times it: the middle of a range is exactly
            // 127.5 (rounded up), whatever the range.
            Ok(((v - self.lo) / (self.hi - self.lo) * 255.0).round() as u8)
        } else if v > self.hi {
            Err(255)
        } else {
            Err(0) // below the range, or NaN
        }
    }

    /// The range, for messages: `0..255`, `0..1`.
    pub(crate) fn range_text(&self) -> String {
        format!("{}..{}", self.lo, self.hi)
    }
}

/// Turns the three channels of samples into 8-bit colours, counting the values that
/// were NaN or outside their channel's range.
#[derive(Debug, Clone)]
pub(crate) struct Quantizer {
    channels: [Channel; 3],
    /// Values clamped.
    pub(crate) bad: usize,
    /// The first one clamped: (sample, channel, value).
    pub(crate) first_bad: Option<(usize, usize, f64)>,
}

impl Quantizer {
    /// Red, green and blue of the ranges `channels`.
    pub(crate) fn new(channels: [Channel; 3]) -> Self {
        Quantizer {
            channels,
            bad: 0,
            first_bad: None,
        }
    }

    /// All three channels of the range `c`.
    pub(crate) fn uniform(c: Channel) -> Self {
        Quantizer::new([c; 3])
    }

    /// The colour of channel values `v`; `i` says where they are for the warning
    /// (the sample's index, or its line in a text format).
    #[inline]
    pub(crate) fn rgb(&mut self, i: usize, v: [f64; 3]) -> [u8; 3] {
        let mut out = [0u8; 3];
        for k in 0..3 {
            out[k] = match self.channels[k].quantize(v[k]) {
                Ok(c) => c,
                Err(c) => {
                    self.bad += 1;
                    if self.first_bad.is_none() {
                        self.first_bad = Some((i, k, v[k]));
                    }
                    c
                }
            };
        }
        out
    }

    /// One warning line when values were clamped: `{file}: {where_} ...`, `where_`
    /// telling where the first one is from its sample index (a line, a row).
    pub(crate) fn warning(
        &self,
        path: &std::path::Path,
        where_: impl Fn(usize) -> String,
    ) -> Option<String> {
        let (i, k, v) = self.first_bad?;
        Some(format!(
            "{}: {}: {} colour value(s) NaN or outside their range, clamped (first: {} {v}, range {})",
            path.display(),
            where_(i),
            self.bad,
            ["red", "green", "blue"][k],
            self.channels[k].range_text()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_map_onto_bytes_with_exact_ends() {
        assert_eq!(Channel::BYTE.quantize(0.0), Ok(0));
        assert_eq!(Channel::BYTE.quantize(17.0), Ok(17));
        assert_eq!(Channel::BYTE.quantize(255.0), Ok(255));
        assert_eq!(Channel::WORD.quantize(65535.0), Ok(255));
        assert_eq!(Channel::WORD.quantize(257.0 * 100.0), Ok(100));
        assert_eq!(Channel::WORD.quantize(128.0), Ok(0));
        assert_eq!(Channel::WORD.quantize(129.0), Ok(1));
        assert_eq!(Channel::UNIT.quantize(1.0), Ok(255));
        assert_eq!(Channel::UNIT.quantize(0.5), Ok(128));
        assert_eq!(Channel::UNIT.quantize(0.2), Ok(51));
        let c = Channel::new(100.0, 1123.0).unwrap();
        assert_eq!(c.quantize(100.0), Ok(0));
        assert_eq!(c.quantize(1123.0), Ok(255));
        assert_eq!(c.quantize(611.5), Ok(128));
        assert!(Channel::new(1.0, 1.0).is_none());
        assert!(Channel::new(0.0, f64::INFINITY).is_none());
    }

    #[test]
    fn bad_values_are_clamped_and_counted() {
        let mut q = Quantizer::uniform(Channel::UNIT);
        assert_eq!(q.rgb(0, [0.0, 0.5, 1.0]), [0, 128, 255]);
        assert!(q
            .warning(std::path::Path::new("a.ply"), |i| format!("row {i}"))
            .is_none());
        assert_eq!(q.rgb(1, [f64::NAN, 1.5, -0.1]), [0, 255, 0]);
        assert_eq!(q.bad, 3);
        assert_eq!(
            q.warning(std::path::Path::new("a.ply"), |i| format!("row {i}"))
                .unwrap(),
            "a.ply: row 1: 3 colour value(s) NaN or outside their range, clamped (first: red NaN, range 0..1)"
        );
    }
}
