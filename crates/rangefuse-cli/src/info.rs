//! `rangefuse info`: what a set of range maps holds (the library's
//! [`rangefuse::pipeline::summary`], printed).

use std::io::Write;

use anyhow::Result;
use rangefuse::pipeline::summary::{summarize, RangeMapSummary, ScanSetSummary};

use crate::args::{Cli, InfoArgs};
use crate::progress::Bars;
use crate::report::{thousands, triple, Timings};

/// Runs `rangefuse info`.
pub fn run(a: &InfoArgs, cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    let bars = Bars::new(cli.quiet);
    let mut timings = Timings::default();
    let set = crate::inputs::load_scans(&a.inputs, cli, &bars, &mut timings, err, false)?;
    let s = if a.no_spacing {
        summarize(&set, false, &bars)
    } else {
        timings.time("spacing", || summarize(&set, true, &bars))
    };
    for rm in &s.range_maps {
        print_range_map(out, rm)?;
    }
    print_union(out, &s)?;
    if !cli.quiet {
        timings.print(err)?;
    }
    Ok(())
}

fn print_range_map(out: &mut dyn Write, rm: &RangeMapSummary) -> std::io::Result<()> {
    writeln!(out, "{}  ({})", rm.name, rm.path)?;
    let dropped = if rm.dropped_nonfinite > 0 {
        format!("  ({} NaN/inf dropped)", thousands(rm.dropped_nonfinite))
    } else {
        String::new()
    };
    writeln!(out, "  samples     {}{dropped}", thousands(rm.samples))?;
    match rm.grid {
        Some((w, h, valid)) => writeln!(
            out,
            "  grid        {w} x {h} ({} valid cells)",
            thousands(valid)
        )?,
        None => writeln!(out, "  grid        none")?,
    }
    writeln!(out, "  normals     {}", rm.normals)?;
    writeln!(out, "  faces       {}", thousands(rm.faces))?;
    writeln!(
        out,
        "  confidence  {}",
        if rm.confidence { "yes" } else { "no" }
    )?;
    writeln!(
        out,
        "  colour      {}",
        if rm.colors { "rgb" } else { "none" }
    )?;
    if !rm.attributes.is_empty() {
        writeln!(out, "  attributes  {}", rm.attributes.join(" "))?;
    }
    if let Some(b) = rm.bounds {
        writeln!(out, "  bounds      min {}", triple(b.min))?;
        writeln!(out, "              max {}", triple(b.max))?;
    }
    match rm.spacing {
        Some(s) => writeln!(
            out,
            "  spacing     {s:.6} (median nearest-neighbour distance)"
        )?,
        None => writeln!(out, "  spacing     -")?,
    }
    if rm.transform == rangefuse::Transform::identity().m {
        writeln!(out, "  transform   identity")?;
    } else {
        for (i, row) in rm.transform.iter().enumerate() {
            let label = if i == 0 { "transform" } else { "" };
            writeln!(
                out,
                "  {label:<10}  {:>11.7} {:>11.7} {:>11.7} {:>11.7}",
                row[0], row[1], row[2], row[3]
            )?;
        }
    }
    Ok(())
}

fn print_union(out: &mut dyn Write, s: &ScanSetSummary) -> std::io::Result<()> {
    writeln!(out, "union")?;
    writeln!(out, "  range maps  {}", s.range_maps.len())?;
    writeln!(out, "  samples     {}", thousands(s.samples))?;
    if let Some(b) = s.bounds {
        writeln!(out, "  bounds      min {}", triple(b.min))?;
        writeln!(out, "              max {}", triple(b.max))?;
        writeln!(
            out,
            "  extent      {}  (diagonal {:.6})",
            triple(b.extent()),
            b.diagonal()
        )?;
    }
    if let Some(sp) = s.spacing {
        writeln!(out, "  spacing     {sp:.6} (median over range maps)")?;
    }
    if s.origin != [0.0; 3] {
        writeln!(
            out,
            "  origin      {}  (subtracted from stored coordinates)",
            triple(s.origin)
        )?;
    }
    Ok(())
}
