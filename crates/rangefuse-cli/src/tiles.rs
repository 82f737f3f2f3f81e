//! The tiled path: `rangefuse reconstruct --memory-limit`, `rangefuse plan`,
//! `rangefuse tile`, `rangefuse merge`.

use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use rangefuse::io::MeshFormat;
use rangefuse::pipeline::{
    merge, plan, read_plan, reconstruct_out_of_core, run_tile as library_tile, OutOfCoreParams,
    PlanSummary, ReconstructOptions, TileParams, WorkDir,
};

use crate::args::{Cli, MergeArgs, PlanArgs, ReconstructArgs, TileArgs};
use crate::progress::Bars;
use crate::report::{cleanup_lines, color_line, peak_memory_mib, thousands, Timings};

fn mib(bytes: u64) -> f64 {
    bytes as f64 / (1024.0 * 1024.0)
}

/// The work folder of a plan argument: the folder itself, or the folder of plan.txt.
fn work_of(plan: &Path) -> WorkDir {
    if plan.is_dir() {
        WorkDir::new(plan)
    } else {
        WorkDir::new(plan.parent().unwrap_or(Path::new(".")))
    }
}

/// The out-of-core parameters: the reconstruction options as the flags gave them (the
/// library builds the parameters from them and records them in the plan file).
fn ooc_params(
    options: ReconstructOptions,
    limit: u64,
    tile_bricks: Option<i32>,
) -> OutOfCoreParams {
    OutOfCoreParams {
        options,
        tiles: TileParams {
            memory_limit: limit,
            tile_bricks,
        },
        ..Default::default()
    }
}

fn print_plan(s: &PlanSummary, limit: u64, out: &mut dyn Write) -> Result<()> {
    let p = &s.stored.plan;
    writeln!(
        out,
        "plan: {} tiles of {}^3 bricks ({:.6} world units), halo {:.6}; {} samples of {} range maps; largest tile about {:.0} MiB (limit {:.0} MiB){}",
        thousands(p.tiles.len()),
        p.tile_bricks,
        p.tile_size(),
        p.halo,
        thousands(s.stored.samples as usize),
        s.stored.range_maps,
        mib(p.estimated_bytes),
        mib(limit),
        if s.reused { "; reused the existing plan" } else { "" }
    )?;
    if let Some(support) = &s.stored.support {
        writeln!(out, "support: {}", support.reason)?;
    }
    if let Some(m) = &s.stored.misalignment {
        writeln!(
            out,
            "adaptive support: misalignment measured in {} boxes of at most {} samples ({} samples proved in a second box), largest radius {:.6} ({:.2} h)",
            thousands(m.blocks),
            thousands(m.largest),
            thousands(m.retried),
            s.stored.h_max,
            f64::from(s.stored.h_max) / s.stored.h.max(f64::MIN_POSITIVE)
        )?;
    }
    Ok(())
}

/// The registration step's lines: what it found when the plan ran it now
/// ([`crate::align::print_registration`]), or the plan file's record of it when the plan
/// was reused.
fn print_plan_registration(
    s: &PlanSummary,
    cli: &Cli,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<()> {
    if let Some(run) = &s.registration {
        // `align off`: the check ran for the noise alone (`smoothing auto`), which the
        // `support:` line reports; there is no registration to report.
        if run.record.mode == rangefuse::pipeline::AlignMode::Off {
            return Ok(());
        }
        crate::align::print_registration(out, err, cli.quiet, &run.registration)?;
        writeln!(
            out,
            "registration memory: the surfaces of at most {} of the {} samples held at once ({} read from the spools)",
            thousands(run.most_held_samples as usize),
            thousands(run.total_samples as usize),
            thousands(run.surface_loads)
        )?;
        return Ok(());
    }
    let r = &s.stored.registration;
    if r.mode != rangefuse::pipeline::AlignMode::Off {
        let moved = r
            .motions
            .iter()
            .filter(|m| **m != rangefuse::register::Motion::identity())
            .count();
        writeln!(
            out,
            "registration {} (align {}, from the plan: {moved} range maps moved, {} pairs dropped)",
            r.decision(),
            r.mode.name(),
            r.dropped.len()
        )?;
    }
    Ok(())
}

fn print_footer(cli: &Cli, timings: &Timings, err: &mut dyn Write) -> Result<()> {
    if !cli.quiet {
        timings.print(err)?;
        if let Some(m) = peak_memory_mib() {
            writeln!(err, "peak memory {m:.0} MiB")?;
        }
    }
    Ok(())
}

/// `rangefuse reconstruct --memory-limit`: plan, every tile, merge, in a work folder
/// (the given one, kept; or a temporary one, removed at the end); then the report when
/// asked for ([`crate::html_report::write_tiled_report`]).
pub fn run_reconstruct(
    a: &ReconstructArgs,
    options: ReconstructOptions,
    limit: u64,
    format: MeshFormat,
    cli: &Cli,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<()> {
    let bars = Bars::new(cli.quiet);
    let mut timings = Timings::default();
    // The reference is read first, so that a bad one fails before the long work.
    let reference = crate::inputs::read_reference(a, &mut timings)?;
    let root = match &a.work_dir {
        Some(d) => d.clone(),
        None => {
            let nanos = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.subsec_nanos())
                .unwrap_or(0);
            std::env::temp_dir().join(format!("rangefuse-work-{}-{nanos}", std::process::id()))
        }
    };
    // A temporary work folder is registered so that a signal removes it too, and
    // removed when this returns, whether the run succeeded or not.
    let made = match &a.work_dir {
        Some(_) => std::fs::create_dir_all(&root).map(|()| None),
        None => rangefuse::io::atomic::TemporaryFolder::create(&root).map(Some),
    };
    // The work folder is made and tried before the work (the output was tried already).
    let _temporary =
        made.with_context(|| format!("{}: cannot create the work folder", root.display()))?;
    rangefuse::io::atomic::check_writable(&root.join("plan.txt"))?;
    let work = WorkDir::new(&root);
    let p = ooc_params(options, limit, a.tile_bricks);
    let result = reconstruct_out_of_core(&a.inputs, &p, &work, &a.output, format, &bars);
    let r = result?;
    let mut params = p.reconstruct_params()?;
    // `smoothing auto`: the h the plan chose.
    if let Some(s) = &r.plan.stored.support {
        params.smoothing = s.smoothing;
    }
    if !cli.quiet {
        for w in &r.plan.warnings {
            writeln!(err, "warning: {w}")?;
        }
        for why in &r.tiles_replaced {
            writeln!(err, "warning: {why}; reconstructed anew")?;
        }
    }
    print_plan_registration(&r.plan, cli, out, err)?;
    for (name, s) in &r.stages {
        timings.push(name, Duration::from_secs_f64(*s));
    }
    writeln!(
        out,
        "{}: {} vertices, {} triangles from {} samples of {} range maps",
        a.output.display(),
        thousands(r.merge.mesh_vertices),
        thousands(r.merge.mesh_faces),
        thousands(r.plan.stored.samples as usize),
        r.plan.stored.range_maps
    )?;
    print_plan(&r.plan, limit, out)?;
    writeln!(
        out,
        "tiles: {} reconstructed, {} reused from an earlier run; largest tile {} samples; {} seam vertices welded",
        thousands(r.tiles_run),
        thousands(r.tiles_reused),
        thousands(r.max_tile_samples),
        thousands(r.merge.seam_vertices)
    )?;
    features_line(&r.merge, out)?;
    for line in cleanup_lines(&r.cleanup) {
        writeln!(out, "{line}")?;
    }
    if let Some(c) = &r.color {
        writeln!(out, "{}", color_line(c))?;
    }
    if let Some(path) = &a.report {
        let summary = crate::html_report::write_tiled_report(
            path,
            &crate::html_report::TiledReportInput {
                inputs: &a.inputs,
                output: &a.output,
                params: &params,
                run: &r,
                memory_limit: limit,
                stages: timings.stages(),
                peak_mib: peak_memory_mib(),
                reference: a.reference.as_deref().zip(reference.as_ref()),
            },
        )?;
        for (n, d) in &summary.stages {
            timings.push(n, *d);
        }
        writeln!(
            out,
            "{}: report with {} pictures ({} KiB)",
            path.display(),
            summary.pictures,
            summary.bytes / 1024
        )?;
    }
    print_footer(cli, &timings, err)
}

/// `rangefuse plan`, with `options` the reconstruction options of `a.params`, mapped
/// by the caller (as for [`run_reconstruct`]).
pub fn run_plan(
    a: &PlanArgs,
    options: ReconstructOptions,
    cli: &Cli,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<()> {
    let bars = Bars::new(cli.quiet);
    let work = WorkDir::new(&a.work_dir);
    let s = plan(
        &a.inputs,
        &ooc_params(options, a.memory_limit, a.tile_bricks),
        &work,
        &bars,
    )?;
    if !cli.quiet {
        for w in &s.warnings {
            writeln!(err, "warning: {w}")?;
        }
    }
    writeln!(out, "{}", work.plan().display())?;
    print_plan(&s, a.memory_limit, out)?;
    print_plan_registration(&s, cli, out, err)?;
    let mut timings = Timings::default();
    for (name, t) in &s.stages {
        timings.push(name, Duration::from_secs_f64(*t));
    }
    print_footer(cli, &timings, err)
}

/// `rangefuse tile`.
pub fn run_tile(a: &TileArgs, cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    let bars = Bars::new(cli.quiet);
    let work = work_of(&a.plan);
    let stored = read_plan(&work)?;
    let t = Instant::now();
    let o = library_tile(&work, &stored, a.index, &bars)?;
    let count = stored.plan.tiles.len();
    if let Some(why) = &o.replaced {
        if !cli.quiet {
            writeln!(err, "warning: {why}; reconstructed anew")?;
        }
    }
    if o.reused {
        writeln!(
            out,
            "tile {} of {count}: reused ({} triangles, done before)",
            a.index,
            thousands(o.faces)
        )?;
    } else {
        writeln!(
            out,
            "tile {} of {count}: {} triangles from {} samples",
            a.index,
            thousands(o.faces),
            thousands(o.samples)
        )?;
    }
    let mut timings = Timings::default();
    timings.push("tile", t.elapsed());
    print_footer(cli, &timings, err)
}

/// The feature vertices of Extended Marching Cubes the merge welded, when there are
/// any: how many, and how many a seam shares (a flip across it).
fn features_line(m: &rangefuse::pipeline::MergeReport, out: &mut dyn Write) -> Result<()> {
    if m.features > 0 {
        writeln!(
            out,
            "extended marching cubes: {} feature vertices ({} on tile seams)",
            thousands(m.features),
            thousands(m.seam_features)
        )?;
    }
    Ok(())
}

/// `rangefuse merge`.
pub fn run_merge(a: &MergeArgs, cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    let format = MeshFormat::from_path(&a.output, a.ascii)?;
    rangefuse::io::atomic::check_writable(&a.output)?;
    let work = work_of(&a.plan);
    let stored = read_plan(&work)?;
    let t = Instant::now();
    let r = merge(&work, &stored, &a.output, format)?;
    writeln!(
        out,
        "{}: {} vertices, {} triangles from {} tiles ({} seam vertices welded)",
        a.output.display(),
        thousands(r.mesh_vertices),
        thousands(r.mesh_faces),
        thousands(stored.plan.tiles.len()),
        thousands(r.seam_vertices)
    )?;
    features_line(&r, out)?;
    let cleanup = rangefuse::mesh::CleanupReport {
        trim: r.trim,
        ..Default::default()
    };
    for line in cleanup_lines(&cleanup) {
        writeln!(out, "{line}")?;
    }
    if let Some(c) = stored.color_report(r.uncoloured) {
        writeln!(out, "{}", color_line(&c))?;
    }
    let mut timings = Timings::default();
    timings.push("merge", t.elapsed());
    print_footer(cli, &timings, err)
}
