//! `rangefuse weights`: per-sample weights of each range map, one PLY each.

use std::io::Write;
use std::time::Instant;

use anyhow::{Context, Result};
use rangefuse::weights::{
    attach_misalignment, compute_weights, BorderMode, DensityMode, WeightParams,
};
use rangefuse::weights::{write_weights_folder, ColorBy};

use crate::args::{BorderArg, Cli, ColorArg, DensityArg, WeightsArgs};
use crate::progress::Bars;
use crate::report::{thousands, Timings};

/// The library's parameters from the flags (unset flags keep the defaults).
pub fn params(a: &WeightsArgs) -> WeightParams {
    let mut p = WeightParams {
        border: match a.border {
            BorderArg::Auto => BorderMode::Auto,
            BorderArg::Topology => BorderMode::Topology,
            BorderArg::Points => BorderMode::Points,
        },
        density: match a.density {
            DensityArg::Paper => DensityMode::Paper,
            DensityArg::Area => DensityMode::Area,
            DensityArg::None => DensityMode::None,
        },
        blend_world: a.blend_world,
        use_confidence: !a.no_confidence,
        ..Default::default()
    };
    if let Some(v) = a.k {
        p.k = v;
    }
    if let Some(v) = a.epsilon {
        p.epsilon = v;
    }
    if let Some(v) = a.border_threshold {
        p.point_border.threshold = v;
    }
    p.point_border.coherence = !a.no_coherence;
    if let Some(v) = a.depth_jump {
        p.topology_border.depth_jump = v;
    }
    if let Some(v) = a.blend {
        p.blend = v;
    }
    if let Some(v) = a.floor {
        p.geodesic_floor = v;
    }
    if let Some(v) = a.density_h {
        p.density_h = v;
    }
    p
}

/// Runs `rangefuse weights`.
pub fn run(a: &WeightsArgs, cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    let params = params(a);
    let m = &a.misalign;
    let given = [
        ("misalign_fraction", m.misalign_fraction.is_some()),
        ("misalign_seed", m.misalign_seed.is_some()),
        ("misalign_neighbors", m.misalign_neighbors.is_some()),
        ("misalign_iterations", m.misalign_iterations.is_some()),
        ("density_h", a.density_h.is_some()),
        ("border_threshold", a.border_threshold.is_some()),
    ];
    let given: Vec<&str> = given.iter().filter(|(_, g)| *g).map(|(n, _)| *n).collect();
    rangefuse::options::check_weight_options(&params, !a.no_misalignment, &given)?;
    params.validate()?;
    let misalign = a.misalign.params();
    misalign.validate()?;
    if a.no_misalignment && matches!(a.color, ColorArg::Misalignment) {
        anyhow::bail!("--color misalignment needs the measure: drop --no-misalignment");
    }
    let color = match a.color {
        ColorArg::Geodesic => ColorBy::Geodesic,
        ColorArg::Sampling => ColorBy::Sampling,
        ColorArg::Border => ColorBy::Border,
        ColorArg::Weight => ColorBy::Weight,
        ColorArg::Misalignment => ColorBy::Misalignment,
    };
    // The output folder is made and tried before the work.
    std::fs::create_dir_all(&a.output)
        .with_context(|| format!("{}: cannot create the output folder", a.output.display()))?;
    rangefuse::io::atomic::check_writable(&a.output.join("weights.ply"))?;
    let bars = Bars::new(cli.quiet);
    let mut timings = Timings::default();
    let set = crate::inputs::load_scans(&a.inputs, cli, &bars, &mut timings, err, true)?;
    let t = Instant::now();
    let mut weights = compute_weights(&set, &params, &bars);
    let weights_wall = t.elapsed().as_secs_f64();
    timings.push("weights", t.elapsed());
    let measure = if a.no_misalignment {
        None
    } else {
        let t = Instant::now();
        let m = attach_misalignment(&set, &mut weights, &misalign, &bars)?;
        timings.push("misalignment", t.elapsed());
        Some(m)
    };

    let t = Instant::now();
    write_weights_folder(&a.output, &set, &weights, color, &bars)?;
    timings.push("write", t.elapsed());

    writeln!(
        out,
        "{:<16} {:>10} {:>9} {:>11} {:>11} {:>8}",
        "range map", "samples", "graph s", "geodesic s", "sampling s", "border"
    )?;
    let (mut g, mut d, mut s) = (0.0, 0.0, 0.0);
    for (rm, w) in set.range_maps.iter().zip(&weights) {
        let nb = w.is_border.iter().filter(|b| **b).count();
        let how = if w.topological_border {
            "topo"
        } else {
            "points"
        };
        writeln!(
            out,
            "{:<16} {:>10} {:>9.3} {:>11.3} {:>11.3} {:>8}",
            rm.name,
            thousands(rm.len()),
            w.timings.graph,
            w.timings.geodesic,
            w.timings.sampling,
            format!("{} {how}", thousands(nb))
        )?;
        g += w.timings.graph;
        d += w.timings.geodesic;
        s += w.timings.sampling;
    }
    writeln!(
        out,
        "{:<16} {:>10} {:>9.3} {:>11.3} {:>11.3}",
        "sum",
        thousands(set.num_samples()),
        g,
        d,
        s
    )?;
    writeln!(
        out,
        "weights of {} range maps in {weights_wall:.3} s wall time; written to {}",
        set.range_maps.len(),
        a.output.display()
    )?;
    if let Some(m) = measure {
        let mut all = m.flat();
        all.sort_by(|a, b| a.total_cmp(b));
        let at = |q: f64| {
            all.get(((all.len().max(1) - 1) as f64 * q) as usize)
                .copied()
                .unwrap_or(0.0)
        };
        writeln!(
            out,
            "misalignment (world units): median {:.6}, p90 {:.6}, max {:.6}; {} samples projected in {:.3} s",
            at(0.5),
            at(0.9),
            at(1.0),
            thousands(m.measured),
            m.seconds
        )?;
    }
    if !cli.quiet {
        timings.print(err)?;
    }
    Ok(())
}
