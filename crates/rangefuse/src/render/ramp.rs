//! Colour ramps for attribute pictures: perceptually ordered, so that equal steps of the
//! value look like equal steps of colour.

use crate::color::viridis;

/// A colour ramp over `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ramp {
    /// Viridis (van der Walt and Smith 2015), tabulated in [`crate::color`]: dark blue
    /// to yellow, monotone in lightness, readable by colour-blind viewers and in grey.
    #[default]
    Viridis,
    /// Grey from near black to near white (linear in sRGB), for print.
    Grey,
}

impl Ramp {
    /// Parses `viridis` or `grey` / `gray`.
    pub fn parse(s: &str) -> Option<Ramp> {
        match s.to_ascii_lowercase().as_str() {
            "viridis" => Some(Ramp::Viridis),
            "grey" | "gray" => Some(Ramp::Grey),
            _ => None,
        }
    }

    /// The colour at `t` (clamped to `[0, 1]`; NaN gives the low end).
    pub fn color(&self, t: f32) -> [u8; 3] {
        match self {
            Ramp::Viridis => viridis(t),
            Ramp::Grey => {
                let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
                [(30.0 + 200.0 * t).round() as u8; 3]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_are_monotone_in_lightness() {
        for r in [Ramp::Viridis, Ramp::Grey] {
            let lum =
                |c: [u8; 3]| 0.2126 * c[0] as f32 + 0.7152 * c[1] as f32 + 0.0722 * c[2] as f32;
            let l: Vec<f32> = (0..=50).map(|i| lum(r.color(i as f32 / 50.0))).collect();
            assert!(l.windows(2).all(|w| w[1] >= w[0]), "{r:?}");
            assert!(l[50] - l[0] > 150.0);
        }
        assert_eq!(Ramp::parse("Gray"), Some(Ramp::Grey));
        assert_eq!(Ramp::parse("jet"), None);
    }
}
