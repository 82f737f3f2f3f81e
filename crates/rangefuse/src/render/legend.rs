//! The colour bar beside a picture coloured by an attribute: the ramp from the low end
//! (bottom) to the high end (top), five labelled ticks and the attribute's name.

use super::font::{draw_text, text_height, text_width, ADVANCE};
use super::image::Image;
use super::ramp::Ramp;

/// Ticks on the bar.
const TICKS: usize = 5;

/// What the legend shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Legend {
    /// Attribute name, drawn above the bar.
    pub title: String,
    /// Value at the bottom of the bar.
    pub lo: f32,
    /// Value at the top of the bar.
    pub hi: f32,
    /// The ramp.
    pub ramp: Ramp,
}

impl Legend {
    /// The tick labels, bottom to top.
    pub fn labels(&self) -> Vec<String> {
        (0..TICKS)
            .map(|k| {
                let t = k as f32 / (TICKS - 1) as f32;
                format_value(self.lo + (self.hi - self.lo) * t, self.lo, self.hi)
            })
            .collect()
    }

    /// Width in pixels the legend needs at font `scale`.
    pub fn width(&self, scale: usize) -> usize {
        let s = scale.max(1);
        let label = self
            .labels()
            .iter()
            .map(|l| text_width(l, s))
            .max()
            .unwrap_or(0);
        let body = 4 * s + bar_width(s) + 4 * s + label + 6 * s;
        body.max(text_width(&self.title, s) + 10 * s)
    }

    /// Draws the legend into the rectangle at `(x0, y0)` of `w x h` pixels.
    pub fn draw(&self, img: &mut Image, x0: i64, y0: i64, w: usize, h: usize, scale: usize) {
        let s = scale.max(1);
        let ink = [20, 20, 20];
        let pad = (4 * s) as i64;
        let th = text_height(s) as i64;
        // Title, cut to the panel's width.
        let room = (w.saturating_sub(2 * pad as usize) / (ADVANCE * s)).max(1);
        let title: String = self.title.chars().take(room).collect();
        draw_text(img, x0 + pad, y0 + pad, &title, s, ink);
        let top = y0 + 2 * pad + th + th / 2;
        let bottom = y0 + h as i64 - pad - th / 2;
        if bottom - top < 8 {
            return;
        }
        let bx = x0 + pad + 3 * s as i64;
        let bw = bar_width(s) as i64;
        for y in top..=bottom {
            let t = (bottom - y) as f32 / (bottom - top) as f32;
            img.fill_rect(bx, y, bx + bw, y + 1, self.ramp.color(t));
        }
        img.stroke_rect(bx - 1, top - 1, bx + bw + 1, bottom + 2, ink);
        for (k, label) in self.labels().iter().enumerate() {
            let t = k as f32 / (TICKS - 1) as f32;
            let y = bottom - ((bottom - top) as f32 * t).round() as i64;
            // Tick marks left of the bar, so that they do not read as minus signs.
            img.fill_rect(bx - 3 * s as i64, y, bx, y + s as i64, ink);
            draw_text(img, bx + bw + 4 * s as i64, y - th / 2, label, s, ink);
        }
    }
}

fn bar_width(s: usize) -> usize {
    10 * s
}

/// `v` with as many digits as the span `[lo, hi]` needs: fixed notation for magnitudes
/// from 1e-3 to 1e5, else scientific.
pub fn format_value(v: f32, lo: f32, hi: f32) -> String {
    let mag = lo.abs().max(hi.abs());
    if !v.is_finite() {
        return format!("{v}");
    }
    if mag >= 1e5 || (mag > 0.0 && mag < 1e-3) {
        return format!("{v:.2e}");
    }
    let step = ((hi - lo) / (TICKS - 1) as f32).abs();
    let d = if step > 0.0 {
        (1.0 - step.log10().floor()).clamp(0.0, 6.0) as usize
    } else {
        3
    };
    let d = d.min(6);
    let s = format!("{v:.d$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_read_well() {
        let l = Legend {
            title: "geodesic_weight".into(),
            lo: 0.0,
            hi: 1.0,
            ramp: Ramp::Viridis,
        };
        assert_eq!(l.labels(), vec!["0.00", "0.25", "0.50", "0.75", "1.00"]);
        assert_eq!(format_value(0.00012, 0.0, 0.0004), "1.20e-4");
        assert_eq!(format_value(1234.0, 0.0, 4000.0), "1234");
        assert_eq!(format_value(-0.0001, -0.1, 0.1), "0.000");
        let mut img = Image::new(200, 300, [255; 3]);
        l.draw(&mut img, 0, 0, l.width(2), 300, 2);
        // The bar's bottom is the ramp's low end, its top the high end.
        let bottom = img.get(18, 300 - 8 - 7).unwrap();
        let top = img.get(18, 8 + 14 + 7 + 8 + 2).unwrap();
        assert_eq!(bottom, Ramp::Viridis.color(0.0));
        assert!(top[1] > 200, "{top:?}");
    }
}
