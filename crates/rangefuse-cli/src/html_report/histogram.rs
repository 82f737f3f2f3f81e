//! The histogram of the report (vertex quality), as a small SVG with axes.

use std::fmt::Write as _;

use super::html_doc::escape;

/// An SVG histogram of `values` (40 bins over their 0.5th to 99.5th percentile, the
/// rest counted in the end bins), with axes. Returns the SVG, its width and height.
pub fn histogram(values: &[f32], label: &str) -> (String, usize, usize) {
    let (w, h) = (720usize, 280usize);
    let (l, r, t, b) = (64.0, 16.0, 16.0, 48.0);
    let mut v: Vec<f32> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(|a, b| a.total_cmp(b));
    let at = |q: f64| {
        v.get(((v.len().max(1) - 1) as f64 * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    let (lo, mut hi) = (at(0.005), at(0.995));
    if hi <= lo {
        hi = lo + 1.0;
    }
    const BINS: usize = 40;
    let mut counts = [0usize; BINS];
    for x in &v {
        let k = (((x - lo) / (hi - lo)) * BINS as f32).floor();
        counts[(k.max(0.0) as usize).min(BINS - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(0).max(1);
    let (pw, ph) = (w as f64 - l - r, h as f64 - t - b);
    let mut s = String::new();
    let _ = write!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         font-family=\"sans-serif\" font-size=\"12\"><rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>"
    );
    for (k, c) in counts.iter().enumerate() {
        let bh = ph * *c as f64 / top as f64;
        let x = l + pw * k as f64 / BINS as f64;
        let col = rangefuse::color::viridis((k as f32 + 0.5) / BINS as f32);
        let _ = write!(
            s,
            "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"rgb({},{},{})\"/>",
            t + ph - bh,
            pw / BINS as f64 - 1.0,
            col[0],
            col[1],
            col[2]
        );
    }
    let _ = write!(
        s,
        "<line x1=\"{l}\" y1=\"{y}\" x2=\"{x2}\" y2=\"{y}\" stroke=\"#333\"/>\
         <line x1=\"{l}\" y1=\"{t}\" x2=\"{l}\" y2=\"{y}\" stroke=\"#333\"/>",
        y = t + ph,
        x2 = l + pw
    );
    for k in 0..=4 {
        let f = k as f64 / 4.0;
        let x = l + pw * f;
        let val = lo as f64 + (hi - lo) as f64 * f;
        let _ = write!(
            s,
            "<text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{val:.3}</text>",
            t + ph + 16.0
        );
        let y = t + ph * (1.0 - f);
        let _ = write!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            l - 6.0,
            y + 4.0,
            (top as f64 * f).round() as usize
        );
    }
    let _ = write!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text></svg>",
        l + pw / 2.0,
        h as f64 - 10.0,
        escape(label)
    );
    (s, w, h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_counts_every_value() {
        let v: Vec<f32> = (0..1000).map(|i| i as f32 / 1000.0).collect();
        let (svg, w, h) = histogram(&v, "q");
        assert_eq!((w, h), (720, 280));
        assert_eq!(svg.matches("<rect").count(), 41);
        assert!(svg.ends_with("</svg>"));
    }
}
