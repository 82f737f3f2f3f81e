//! `rangefuse align`: the registration refined, written as `.aln` and `.conf`; also the
//! `--align` step of `rangefuse reconstruct`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use rangefuse::io::{aln_text, conf_text, AtomicFile};
use rangefuse::register::{align_with_weights, AlignParams, AlignReport, PairStatus};
use rangefuse::weights::{compute_weights, WeightParams};
use rangefuse::ScanSet;

use crate::args::{AlignArgs, Cli};
use crate::pose_names::named_poses;
use crate::progress::Bars;
use crate::report::Timings;

/// Refines `set`'s poses in place, timed as the `align weights` and `align` stages.
pub fn refine(
    set: &mut ScanSet,
    params: &AlignParams,
    bars: &Bars,
    timings: &mut Timings,
) -> Result<AlignReport> {
    params.validate()?;
    let weights = timings.time("align weights", || {
        compute_weights(set, &WeightParams::default(), bars)
    });
    let rep = timings.time("align", || align_with_weights(set, &weights, params, bars))?;
    Ok(rep)
}

/// The `.aln` and `.conf` paths for an output named `x.aln` or `x.conf`.
fn outputs(output: &Path) -> Result<(PathBuf, PathBuf)> {
    let ext = output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("aln") | Some("conf") => {
            Ok((output.with_extension("aln"), output.with_extension("conf")))
        }
        _ => bail!("{}: the output must end in .aln or .conf", output.display()),
    }
}

/// Writes `set`'s poses as `x.aln` and `x.conf` beside `output`, naming the scan
/// files relative to the output's folder; returns the two paths.
pub fn write_poses(set: &ScanSet, output: &Path) -> Result<(PathBuf, PathBuf)> {
    let (aln, conf) = outputs(output)?;
    let scans = named_poses(set, output)?;
    let mut files = Vec::new();
    for (path, text) in [(&aln, aln_text(&scans)), (&conf, conf_text(&scans))] {
        let mut f = AtomicFile::create(path)?;
        f.write_all(text.as_bytes())?;
        files.push((f, path));
    }
    // Both or neither: commit only once both are written.
    for (f, path) in files {
        f.commit()
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    Ok((aln, conf))
}

fn um(v: f64, unit: f64) -> String {
    format!("{:.3e}", v * unit)
}

/// Prints the pair and range map tables.
pub fn print_report(out: &mut dyn Write, rep: &AlignReport) -> std::io::Result<()> {
    let name = |k: usize| rep.scans[k].name.as_str();
    let w = rep
        .scans
        .iter()
        .map(|r| r.name.len())
        .max()
        .unwrap_or(4)
        .max(4);
    writeln!(
        out,
        "{:<w$} {:<w$} {:>8} {:>12} {:>12} {:>5}  status",
        "scan", "scan", "overlap", "before", "after", "iters"
    )?;
    for p in &rep.pairs {
        let r = |x: &Option<rangefuse::register::ResidualSummary>| {
            x.map_or("-".to_string(), |r| um(r.median, 1.0))
        };
        let status = match &p.status {
            PairStatus::Used => "used".to_string(),
            PairStatus::Excluded(why) => format!("left out: {why}"),
        };
        writeln!(
            out,
            "{:<w$} {:<w$} {:>8.3} {:>12} {:>12} {:>5}  {status}",
            name(p.a),
            name(p.b),
            p.overlap,
            r(&p.before),
            r(&p.after),
            p.iterations
        )?;
    }
    writeln!(out)?;
    writeln!(
        out,
        "{:<w$} {:>12} {:>10}  pose",
        "scan", "moved by", "rot. deg"
    )?;
    for s in &rep.scans {
        let pose = match &s.held {
            Some(why) => format!("held: {why}"),
            None => "refined".to_string(),
        };
        writeln!(
            out,
            "{:<w$} {:>12} {:>10.4}  {pose}",
            s.name,
            um(s.displacement, 1.0),
            s.rotation_deg
        )?;
    }
    writeln!(
        out,
        "\nmedian pair residual {} -> {} (mean {} -> {}), {} pairs, {} rounds, spacing {:.3e}, {:.2} s",
        um(rep.residual_before.median, 1.0),
        um(rep.residual_after.median, 1.0),
        um(rep.residual_before.mean, 1.0),
        um(rep.residual_after.mean, 1.0),
        rep.pairs.len(),
        rep.rounds,
        rep.spacing,
        rep.seconds
    )
}

/// Runs `rangefuse align`.
pub fn run(a: &AlignArgs, cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    outputs(&a.output)?;
    let params = crate::options::align_params(&a.align)?;
    let bars = Bars::new(cli.quiet);
    let mut timings = Timings::default();
    let mut set = crate::inputs::load_scans(&a.inputs, cli, &bars, &mut timings, err, true)?;
    let rep = refine(&mut set, &params, &bars, &mut timings)?;
    let (aln, conf) = timings.time("write", || write_poses(&set, &a.output))?;
    if a.json {
        let names: Vec<String> = set.range_maps.iter().map(|r| r.name.clone()).collect();
        writeln!(out, "{}", rep.to_json(&names).pretty())?;
    } else {
        print_report(out, &rep)?;
        print_poses_written(out, &aln, &conf)?;
    }
    if !cli.quiet {
        for w in &rep.warnings {
            writeln!(err, "warning: {w}")?;
        }
        timings.print(err)?;
    }
    Ok(())
}

/// The registration step's lines on stdout (`reconstruct`, in core and tiled): the
/// check's decision, the refinement's residuals and largest motion, and the pairs it
/// dropped from the pose graph; with the tables and the warnings on `err` unless
/// `quiet`.
pub fn print_registration(
    out: &mut dyn Write,
    err: &mut dyn Write,
    quiet: bool,
    r: &rangefuse::pipeline::Registration,
) -> Result<()> {
    if let Some(check) = &r.assessment {
        writeln!(out, "registration: {}", check.reason)?;
    }
    let Some(rep) = &r.refined else {
        return Ok(());
    };
    if !quiet {
        print_report(err, rep)?;
        for w in &rep.warnings {
            writeln!(err, "warning: {w}")?;
        }
    }
    writeln!(
        out,
        "registration refined: median pair residual {:.3e} -> {:.3e}, largest motion {:.3e}",
        rep.residual_before.median,
        rep.residual_after.median,
        rep.scans.iter().map(|s| s.displacement).fold(0.0, f64::max)
    )?;
    let dropped = r.dropped();
    if !dropped.is_empty() {
        let names: Vec<String> = dropped
            .iter()
            .map(|(a, b, _)| format!("{} - {}", rep.scans[*a].name, rep.scans[*b].name))
            .collect();
        writeln!(
            out,
            "registration: {} of {} pairs dropped from the pose graph: {}",
            dropped.len(),
            rep.pairs.len(),
            names.join(", ")
        )?;
    }
    Ok(())
}

/// The line saying where the refined poses went.
pub fn print_poses_written(
    out: &mut dyn Write,
    aln: &std::path::Path,
    conf: &std::path::Path,
) -> Result<()> {
    writeln!(
        out,
        "refined poses written to {} and {}",
        aln.display(),
        conf.display()
    )?;
    Ok(())
}
