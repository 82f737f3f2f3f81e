//! Plain-text reports: number formatting and the per-stage timing table.

use std::io::Write;
use std::time::{Duration, Instant};

/// Wall time of each named stage, printed as a table at the end of a command.
#[derive(Debug, Default)]
pub struct Timings {
    stages: Vec<(String, Duration)>,
}

impl Timings {
    /// Runs `f` as stage `name` and records its wall time.
    pub fn time<T>(&mut self, name: &str, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let v = f();
        self.stages.push((name.to_string(), t.elapsed()));
        v
    }

    /// Records a stage timed elsewhere.
    pub fn push(&mut self, name: &str, d: Duration) {
        self.stages.push((name.to_string(), d));
    }

    /// The stages recorded so far, in order.
    pub fn stages(&self) -> &[(String, Duration)] {
        &self.stages
    }

    /// Prints the table.
    pub fn print(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let total: Duration = self.stages.iter().map(|s| s.1).sum();
        writeln!(w, "{:<20} {:>10}", "stage", "seconds")?;
        for (n, d) in &self.stages {
            writeln!(w, "{:<20} {:>10.3}", n, d.as_secs_f64())?;
        }
        writeln!(w, "{:<20} {:>10.3}", "total", total.as_secs_f64())
    }
}

/// Peak resident memory of this process in MiB (Linux `VmHWM`), when known.
pub fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// An integer with thousands separators: `362,272`.
pub fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// The weights' parameters used, one line (the library's names, as the flags spell
/// them without `--`): `weights all: border auto, k 16, ...`.
pub fn weight_parameters(p: &rangefuse::pipeline::ReconstructParams) -> String {
    use rangefuse::pipeline::WeightUse;
    use rangefuse::weights::{BorderMode, DensityMode};
    let w = &p.weight_params;
    let uses = match p.weights {
        WeightUse::All => "all",
        WeightUse::Geodesic => "geodesic",
        WeightUse::Sampling => "sampling",
        WeightUse::None => "none",
    };
    let border = match w.border {
        BorderMode::Auto => "auto",
        BorderMode::Topology => "topology",
        BorderMode::Points => "points",
    };
    let density = match w.density {
        DensityMode::Paper => "paper",
        DensityMode::Area => "area",
        DensityMode::None => "none",
    };
    let blend = match w.blend_world {
        Some(b) => format!("blend_world {b}"),
        None => format!("blend {} spacings", w.blend),
    };
    format!(
        "weights {uses}: border {border}, k {}, epsilon {}, border_threshold {}, coherence {}, depth_jump {}, {blend}, floor {}, density {density}, density_h {}, confidence {}",
        w.k,
        w.epsilon,
        w.point_border.threshold,
        w.point_border.coherence,
        w.topology_border.depth_jump,
        w.geodesic_floor,
        w.density_h,
        w.use_confidence
    )
}

/// Where the vertex colours came from, one line.
pub fn color_line(c: &rangefuse::pipeline::report::ColorReport) -> String {
    let what = match c.intensity_range {
        Some((lo, hi)) => format!("intensity as grey ({lo} to {hi} stretched onto 0 to 255)"),
        None => "the scanner's RGB".to_string(),
    };
    let mut line = format!(
        "colour: {what} of {} samples in {} range maps, blended with the MLS weights",
        thousands(c.samples),
        c.range_maps
    );
    if c.uncoloured_vertices > 0 {
        line += &format!(
            "; {} vertices no coloured sample reaches are grey",
            thousands(c.uncoloured_vertices)
        );
    }
    line
}

/// What the clean-up did, one line per step run (none without clean-up).
pub fn cleanup_lines(r: &rangefuse::mesh::CleanupReport) -> Vec<String> {
    let mut lines = Vec::new();
    if let Some(t) = &r.trim {
        lines.push(format!(
            "trim: support below the {} percentile ({:.6}) dropped {} triangles and {} vertices",
            t.percent,
            t.threshold,
            thousands(t.faces_removed),
            thousands(t.vertices_removed)
        ));
    }
    if let Some((c, _)) = &r.components {
        lines.push(format!(
            "components: {} pieces, {} with less than {} of the largest's area ({:.6e}) dropped with {} triangles; {} left",
            thousands(c.before),
            thousands(c.removed),
            c.fraction,
            c.largest_area,
            thousands(c.faces_removed),
            thousands(c.before - c.removed)
        ));
    }
    if let Some(s) = &r.simplify {
        lines.push(format!(
            "simplification: {} -> {} triangles (target {}) in {:.3} s; {} vertices locked (boundary, features), largest error {:.3e}; {} duplicate triangles dropped, {} vertices split",
            thousands(s.faces_before),
            thousands(s.faces_after),
            thousands(s.target),
            s.seconds,
            thousands(s.locked),
            s.error,
            thousands(s.duplicates),
            thousands(s.split.vertices)
        ));
    }
    lines
}

/// A coordinate triple with 6 decimals.
pub fn triple(v: [f64; 3]) -> String {
    format!("{:.6} {:.6} {:.6}", v[0], v[1], v[2])
}

/// The feature marking's line of the summary (`operator auto`, `extractor auto`).
pub fn feature_summary(
    f: &rangefuse::mls::FeatureReport,
    operator: rangefuse::mls::OperatorKind,
) -> String {
    let p = f.spread_percentiles;
    let robust = if operator == rangefuse::mls::OperatorKind::Auto {
        format!(
            "; rimls at {} corners, surfel at the others; step where they meet {:.3} voxels median, {:.3} largest ({} corners)",
            thousands(f.robust_corners),
            f.seam_step.0,
            f.seam_step.1,
            thousands(f.seam_step.2)
        )
    } else {
        String::new()
    };
    format!(
        "features: {} corners with normal spread > {} and a two-plane split leaving <= {} of it and plane residuals <= {} h (of {} above the spread; split share p10 {:.3}, p50 {:.3}, p90 {:.3}; residual p10 {:.3}, p50 {:.3}, p90 {:.3}), dilated by {} cells: {} corners, {} cells, {} vertices{robust}; spread near the surface p50 {:.4}, p90 {:.4}, p99 {:.4}, p99.9 {:.4}, max {:.4} ({} corners)",
        thousands(f.seeds),
        f.spread,
        f.split,
        f.residual,
        thousands(f.above),
        f.split_percentiles[0],
        f.split_percentiles[1],
        f.split_percentiles[2],
        f.residual_percentiles[0],
        f.residual_percentiles[1],
        f.residual_percentiles[2],
        f.dilation,
        thousands(f.marked),
        thousands(f.feature_cells),
        thousands(f.marked_vertices),
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        thousands(f.near_corners)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thousands_separators() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(362272), "362,272");
        assert_eq!(thousands(1234567), "1,234,567");
    }
}
