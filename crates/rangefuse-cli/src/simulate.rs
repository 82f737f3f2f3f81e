//! `rangefuse simulate`: a mesh scanned by the virtual range scanner.

use std::io::Write;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rangefuse::io::read_mesh;
use rangefuse::simulate::{read_viewpoints, simulate, write_simulation, Layout, SimulateParams};

use crate::args::{Cli, LayoutArg, SimulateArgs};
use crate::progress::Bars;
use crate::report::{thousands, Timings};

/// An axis name (`x`, `-z`, ...) or three comma-separated numbers.
pub fn parse_axis(text: &str) -> Result<[f64; 3]> {
    let t = text.trim();
    let (sign, name) = match t.strip_prefix('-') {
        Some(rest) if !rest.contains(',') => (-1.0, rest),
        _ => (1.0, t),
    };
    let axis = match name {
        "x" | "X" => Some([1.0, 0.0, 0.0]),
        "y" | "Y" => Some([0.0, 1.0, 0.0]),
        "z" | "Z" => Some([0.0, 0.0, 1.0]),
        _ => None,
    };
    if let Some(a) = axis {
        return Ok(a.map(|c| sign * c));
    }
    let v: Vec<f64> = t
        .split(',')
        .map(|w| w.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .ok()
        .filter(|v: &Vec<f64>| v.len() == 3)
        .with_context(|| {
            format!("parameter up = {text}: expected x, y, z, -x, -y, -z or 'ux,uy,uz'")
        })?;
    Ok([v[0], v[1], v[2]])
}

/// The library's parameters from the flags (unset flags keep the defaults).
pub fn params(a: &SimulateArgs) -> Result<SimulateParams> {
    let d = SimulateParams::default();
    let views = a.views.unwrap_or(d.views);
    let layout = if let Some(file) = &a.viewpoints {
        Layout::Given(read_viewpoints(file)?)
    } else {
        match a.layout {
            LayoutArg::Sphere => {
                if a.elevation.is_some() || a.top.is_some() || a.top_elevation.is_some() {
                    bail!("--elevation, --top and --top-elevation need --layout turntable");
                }
                Layout::Sphere
            }
            LayoutArg::Turntable => {
                let Layout::Turntable {
                    elevation,
                    top,
                    top_elevation,
                } = Layout::turntable(views)
                else {
                    unreachable!()
                };
                Layout::Turntable {
                    elevation: a.elevation.unwrap_or(elevation),
                    top: a.top.unwrap_or(top),
                    top_elevation: a.top_elevation.unwrap_or(top_elevation),
                }
            }
        }
    };
    Ok(SimulateParams {
        views,
        layout,
        up: match &a.up {
            Some(u) => parse_axis(u)?,
            None => d.up,
        },
        width: a.width.unwrap_or(d.width),
        height: a.height.unwrap_or(d.height),
        fov: a.fov.unwrap_or(d.fov),
        distance: a.distance,
        noise: a.noise,
        noise_distance_power: a.noise_distance_power.unwrap_or(d.noise_distance_power),
        noise_grazing: a.noise_grazing.unwrap_or(d.noise_grazing),
        max_angle: a.max_angle.unwrap_or(d.max_angle),
        discontinuity: a.discontinuity.unwrap_or(d.discontinuity),
        discontinuity_width: a.discontinuity_width.unwrap_or(d.discontinuity_width),
        rotation: a.rotation.unwrap_or(d.rotation),
        translation: a.translation,
        anchor_first: !a.no_anchor,
        resolution_spread: a.resolution_spread.unwrap_or(d.resolution_spread),
        noise_spread: a.noise_spread.unwrap_or(d.noise_spread),
        outliers: a.outliers.unwrap_or(d.outliers),
        outlier_range: a.outlier_range,
        scale: a.scale.unwrap_or(d.scale),
        seed: a.seed.unwrap_or(d.seed),
    })
}

/// Runs `rangefuse simulate`.
pub fn run(a: &SimulateArgs, cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    let params = params(a)?;
    params.validate()?;
    let bars = Bars::new(cli.quiet);
    let mut timings = Timings::default();
    let mesh = timings.time("read mesh", || read_mesh(&a.mesh))?;
    let t = Instant::now();
    let sim = simulate(&mesh, &params, &bars).with_context(|| a.mesh.display().to_string())?;
    timings.push("scan", t.elapsed());
    let t = Instant::now();
    let files = write_simulation(&a.output, &sim, &mesh, Some(&a.mesh), &bars)?;
    timings.push("write", t.elapsed());

    writeln!(
        out,
        "{:<10} {:>11} {:>10} {:>9} {:>9} {:>9} {:>10} {:>12}",
        "view", "grid", "samples", "grazing", "masked", "outliers", "rot. deg", "translation"
    )?;
    for s in &sim.scans {
        let m = &s.misalignment;
        let tr = m.translation.iter().map(|v| v * v).sum::<f64>().sqrt();
        writeln!(
            out,
            "{:<10} {:>11} {:>10} {:>9} {:>9} {:>9} {:>10.4} {:>12.3e}",
            s.name,
            format!("{}x{}", s.camera.width, s.camera.height),
            thousands(s.stats.samples),
            thousands(s.stats.dropped_grazing),
            thousands(s.stats.masked_discontinuity),
            thousands(s.stats.outliers),
            m.angle,
            tr
        )?;
    }
    let total: usize = sim.scans.iter().map(|s| s.stats.samples).sum();
    let p = &sim.params;
    writeln!(
        out,
        "{} views, {} samples of {} ({} triangles, diagonal {:.6}); distance {:.6}, noise {:.3e}, seed {}",
        sim.scans.len(),
        thousands(total),
        a.mesh.display(),
        thousands(mesh.faces.len()),
        sim.diagonal,
        p.distance.unwrap_or(0.0),
        p.noise.unwrap_or(0.0),
        p.seed
    )?;
    writeln!(
        out,
        "written to {}: {} scan PLYs, {}, {}, {}, {}, {}",
        a.output.display(),
        files.scans.len(),
        name(&files.conf),
        name(&files.aln),
        name(&files.true_conf),
        name(&files.truth),
        name(&files.json)
    )?;
    if !cli.quiet {
        timings.print(err)?;
    }
    Ok(())
}

fn name(p: &std::path::Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes() {
        assert_eq!(parse_axis("y").unwrap(), [0.0, 1.0, 0.0]);
        assert_eq!(parse_axis("-Z").unwrap(), [0.0, 0.0, -1.0]);
        assert_eq!(parse_axis("1, 2,-3").unwrap(), [1.0, 2.0, -3.0]);
        assert_eq!(parse_axis("-1,0,0").unwrap(), [-1.0, 0.0, 0.0]);
        let e = parse_axis("w").unwrap_err().to_string();
        assert!(e.contains("parameter up = w"), "{e}");
        assert!(parse_axis("1,2").is_err());
    }
}
