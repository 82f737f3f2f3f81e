//! `rangefuse render`: a PNG picture of a point cloud or mesh.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rangefuse::io::ply::{parse_ply_with, Header, PlyData};
use rangefuse::io::read_mesh;
use rangefuse::options::{OptionError, Setting};
use rangefuse::render::{render, write_png, Orientation, Ramp, RenderParams, Scene, Shading, View};

use crate::args::{Cli, RampArg, RenderArgs, ShadingArg};
use crate::report::{thousands, Timings};

/// `WxH` or `N` (a square) as pixels.
pub fn parse_size(s: &str) -> Result<(usize, usize)> {
    let t = s.trim().to_ascii_lowercase();
    let parts: Vec<&str> = t.split('x').collect();
    let nums: Option<Vec<usize>> = parts.iter().map(|p| p.trim().parse().ok()).collect();
    match nums.as_deref() {
        Some([n]) => Ok((*n, *n)),
        Some([w, h]) => Ok((*w, *h)),
        _ => bail!("--size '{s}': expected WxH in pixels, e.g. 1024x768"),
    }
}

/// An up axis: `x`, `-z`, ... or `ux,uy,uz`.
pub fn parse_up(s: &str) -> Result<[f64; 3]> {
    let t = s.trim().to_ascii_lowercase();
    let (neg, axis) = match t.strip_prefix('-') {
        Some(rest) => (-1.0, rest),
        None => (1.0, t.strip_prefix('+').unwrap_or(&t)),
    };
    let v = match axis {
        "x" => [neg, 0.0, 0.0],
        "y" => [0.0, neg, 0.0],
        "z" => [0.0, 0.0, neg],
        _ => {
            let nums: Option<Vec<f64>> = t.split(',').map(|p| p.trim().parse().ok()).collect();
            match nums.as_deref() {
                Some([a, b, c]) => [*a, *b, *c],
                _ => bail!("--up '{s}': expected x, y, z, -x, -y, -z or 'ux,uy,uz'"),
            }
        }
    };
    Ok(v)
}

/// `low,high`.
fn parse_range(s: &str) -> Result<(f32, f32)> {
    let nums: Option<Vec<f32>> = s.split(',').map(|p| p.trim().parse().ok()).collect();
    match nums.as_deref() {
        Some([lo, hi]) => Ok((*lo, *hi)),
        _ => bail!("--range '{s}': expected 'low,high'"),
    }
}

/// The scalar vertex properties of a PLY header (for messages).
fn vertex_properties(bytes: &[u8], path: &Path) -> Vec<String> {
    Header::parse(bytes, path)
        .ok()
        .and_then(|h| h.elements.into_iter().find(|e| e.name == "vertex"))
        .map(|e| {
            e.properties
                .into_iter()
                .filter(|p| matches!(p.ty, rangefuse::io::ply::header::PropertyType::Scalar(_)))
                .map(|p| p.name)
                .filter(|n| !["x", "y", "z", "nx", "ny", "nz"].contains(&n.as_str()))
                .collect()
        })
        .unwrap_or_default()
}

/// What was read: positions, optional normals, faces, optional values.
struct Input {
    positions: Vec<[f64; 3]>,
    normals: Option<Vec<[f32; 3]>>,
    faces: Vec<[u32; 3]>,
    values: Option<Vec<f32>>,
}

fn read_input(path: &Path, attribute: Option<&str>) -> Result<Input> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "ply" {
        if let Some(a) = attribute {
            bail!(
                "{}: --attribute {a} needs a PLY file (OFF and OBJ have no vertex properties)",
                path.display()
            );
        }
        let m = read_mesh(path)?;
        return Ok(Input {
            positions: m.vertices,
            normals: None,
            faces: m.faces,
            values: None,
        });
    }
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let extra: Vec<&str> = attribute.into_iter().collect();
    let data: PlyData = parse_ply_with(&bytes, path, &extra)?;
    let values = match attribute {
        None => None,
        Some(a) => match data.attributes.iter().find(|(n, _)| n == a) {
            Some((_, v)) => Some(v.clone()),
            None => {
                let have = vertex_properties(&bytes, path);
                bail!(
                    "{}: no vertex property '{a}' (it has: {})",
                    path.display(),
                    if have.is_empty() {
                        "none".to_string()
                    } else {
                        have.join(", ")
                    }
                );
            }
        },
    };
    Ok(Input {
        positions: data.points,
        normals: data.normals,
        faces: data.faces,
        values,
    })
}

/// The library's parameters from the flags.
pub fn params(a: &RenderArgs) -> Result<RenderParams> {
    let (width, height) = parse_size(&a.size)?;
    let first = View::parse(&a.view)?;
    if a.views == 0 || a.views > 64 {
        bail!("--views {}: must be 1 to 64", a.views);
    }
    Ok(RenderParams {
        width,
        height,
        views: View::grid(a.views, first),
        orientation: Orientation::with_up(parse_up(&a.up)?)?,
        supersample: a.supersample,
        shading: match a.shading {
            ShadingArg::Smooth => Shading::Smooth,
            ShadingArg::Flat => Shading::Flat,
        },
        point_size: a.point_size,
        range: a.range.as_deref().map(parse_range).transpose()?,
        ramp: match a.ramp.unwrap_or(RampArg::Viridis) {
            RampArg::Viridis => Ramp::Viridis,
            RampArg::Grey => Ramp::Grey,
        },
        title: a.attribute.clone().unwrap_or_else(|| "value".into()),
        legend: !a.no_legend,
        ..Default::default()
    })
}

/// The attribute's range and ramp only with an attribute (without one the picture is
/// shaded, not coloured).
fn check_options(a: &RenderArgs) -> Result<(), OptionError> {
    let given = [("range", a.range.is_some()), ("ramp", a.ramp.is_some())];
    match given.into_iter().find(|(_, g)| *g) {
        Some((option, _)) if a.attribute.is_none() => Err(OptionError::Needs {
            option,
            needs: Setting::given("attribute"),
        }),
        _ => Ok(()),
    }
}

/// Runs `rangefuse render`.
pub fn run(a: &RenderArgs, cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    check_options(a)?;
    let params = params(a)?;
    params.validate()?;
    let mut timings = Timings::default();
    let input = timings.time("read", || read_input(&a.input, a.attribute.as_deref()))?;
    let faces: &[[u32; 3]] = if a.points { &[] } else { &input.faces };
    let scene = Scene {
        positions: &input.positions,
        normals: input.normals.as_deref(),
        faces,
        values: input.values.as_deref(),
        colors: None,
    };
    let t = Instant::now();
    let img = render(&scene, &params).with_context(|| format!("{}", a.input.display()))?;
    let seconds = t.elapsed();
    timings.push("render", seconds);
    timings.time("write", || write_png(&a.output, &img))?;
    let what = if faces.is_empty() {
        format!("{} points", thousands(input.positions.len()))
    } else {
        format!("{} triangles", thousands(faces.len()))
    };
    writeln!(
        out,
        "{}: {}x{} picture of {what} ({} view{}) rendered in {:.3} s",
        a.output.display(),
        img.width,
        img.height,
        params.views.len(),
        if params.views.len() == 1 { "" } else { "s" },
        seconds.as_secs_f64()
    )?;
    if !cli.quiet {
        timings.print(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_axes_ranges() {
        assert_eq!(parse_size("800x600").unwrap(), (800, 600));
        assert_eq!(parse_size("512").unwrap(), (512, 512));
        assert!(parse_size("big").is_err());
        assert_eq!(parse_up("-z").unwrap(), [0.0, 0.0, -1.0]);
        assert_eq!(parse_up("0,0,2").unwrap(), [0.0, 0.0, 2.0]);
        assert!(parse_up("w").is_err());
        assert_eq!(parse_range("-1, 2.5").unwrap(), (-1.0, 2.5));
        assert!(parse_range("1").is_err());
    }
}
