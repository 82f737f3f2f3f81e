//! `rangefuse render`: a PNG picture of a point cloud or mesh.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rangefuse::io::ply::{parse_ply_with, Header, PlyData};
use rangefuse::io::read_mesh;
use rangefuse::options::{OptionError, Setting, Spelling};
use rangefuse::render::{
    render, write_png, Image, Orientation, Ramp, RenderError, RenderParams, Scene, Shading, View,
};

use crate::args::{Cli, PictureArgs, RampArg, RenderArgs, ShadingArg};
use crate::flags::Flags;
use crate::report::{thousands, Timings};

/// `WxH` or `N` (a square) as pixels; the reason when not (the caller names the
/// option).
fn size(s: &str) -> Result<(usize, usize), &'static str> {
    let t = s.trim().to_ascii_lowercase();
    let parts: Vec<&str> = t.split('x').collect();
    let nums: Option<Vec<usize>> = parts.iter().map(|p| p.trim().parse().ok()).collect();
    match nums.as_deref() {
        Some([n]) => Ok((*n, *n)),
        Some([w, h]) => Ok((*w, *h)),
        _ => Err("expected WxH in pixels, e.g. 1024x768"),
    }
}

/// An up axis: `x`, `-z`, ... or `ux,uy,uz`.
fn up(s: &str) -> Result<[f64; 3], &'static str> {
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
                _ => return Err("expected x, y, z, -x, -y, -z or 'ux,uy,uz'"),
            }
        }
    };
    Ok(v)
}

/// `low,high`.
fn range(s: &str) -> Result<(f32, f32), &'static str> {
    let nums: Option<Vec<f32>> = s.split(',').map(|p| p.trim().parse().ok()).collect();
    match nums.as_deref() {
        Some([lo, hi]) => Ok((*lo, *hi)),
        _ => Err("expected 'low,high'"),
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

/// What is drawn: positions, optional normals, faces, optional values (of the
/// attribute); read from a file by [`read_input`], or built by the Python binding from
/// a mesh or range maps in memory.
pub struct Input {
    /// `#V by 3` positions, world units.
    pub positions: Vec<[f64; 3]>,
    /// `#V by 3` unit normals, when known.
    pub normals: Option<Vec<[f32; 3]>>,
    /// `#F by 3` triangles (empty: a point cloud).
    pub faces: Vec<[u32; 3]>,
    /// `#V` values of the attribute, when one is asked for.
    pub values: Option<Vec<f32>>,
    /// `#V` RGB vertex colours, when the input has them (drawn without an attribute).
    pub colors: Option<Vec<[u8; 3]>>,
}

/// Reads the picture's input: a PLY (with the vertex property `attribute` as values),
/// OFF or OBJ file (options named by `spelling` in messages).
pub fn read_input(path: &Path, attribute: Option<&str>, spelling: &dyn Spelling) -> Result<Input> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "ply" {
        if let Some(a) = attribute {
            bail!(
                "{}: {} {a} needs a PLY file (OFF and OBJ have no vertex properties)",
                path.display(),
                spelling.name("attribute")
            );
        }
        let m = read_mesh(path)?;
        return Ok(Input {
            positions: m.vertices,
            normals: None,
            faces: m.faces,
            values: None,
            colors: None,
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
        colors: data.colors,
    })
}

/// The library's parameters from the picture's options, with option names spelt by
/// `spelling` in messages (`--size` on the command line, `size` in Python).
pub fn params(a: &PictureArgs, spelling: &dyn Spelling) -> Result<RenderParams> {
    let bad = |name: &str, value: &str, why: &str| {
        anyhow::anyhow!("{} '{value}': {why}", spelling.name(name))
    };
    let (width, height) = size(&a.size).map_err(|why| bad("size", &a.size, why))?;
    let first = View::parse(&a.view)?;
    if a.views == 0 || a.views > 64 {
        bail!("{} {}: must be 1 to 64", spelling.name("views"), a.views);
    }
    let range = match &a.range {
        Some(r) => Some(range(r).map_err(|why| bad("range", r, why))?),
        None => None,
    };
    let up = up(&a.up).map_err(|why| bad("up", &a.up, why))?;
    Ok(RenderParams {
        width,
        height,
        views: View::grid(a.views, first),
        orientation: Orientation::with_up(up)?,
        supersample: a.supersample,
        shading: match a.shading {
            ShadingArg::Smooth => Shading::Smooth,
            ShadingArg::Flat => Shading::Flat,
        },
        point_size: a.point_size,
        range,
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
pub fn check_options(a: &PictureArgs) -> Result<(), OptionError> {
    let given = [("range", a.range.is_some()), ("ramp", a.ramp.is_some())];
    match given.into_iter().find(|(_, g)| *g) {
        Some((option, _)) if a.attribute.is_none() => Err(OptionError::Needs {
            option,
            needs: Setting::given("attribute"),
        }),
        _ => Ok(()),
    }
}

/// The picture of `input` (its vertices only with `--points`) with `params` (from
/// [`params`] on the same options).
pub fn draw(a: &PictureArgs, params: &RenderParams, input: &Input) -> Result<Image, RenderError> {
    let faces: &[[u32; 3]] = if a.points { &[] } else { &input.faces };
    let scene = Scene {
        positions: &input.positions,
        normals: input.normals.as_deref(),
        faces,
        values: input.values.as_deref(),
        colors: input.colors.as_deref(),
    };
    render(&scene, params)
}

/// Runs `rangefuse render`.
pub fn run(a: &RenderArgs, cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    let pa = &a.picture;
    check_options(pa)?;
    let params = params(pa, &Flags)?;
    params.validate()?;
    let mut timings = Timings::default();
    let input = timings.time("read", || {
        read_input(&a.input, pa.attribute.as_deref(), &Flags)
    })?;
    let t = Instant::now();
    let img = draw(pa, &params, &input).with_context(|| format!("{}", a.input.display()))?;
    let seconds = t.elapsed();
    timings.push("render", seconds);
    timings.time("write", || write_png(&a.output, &img))?;
    let what = if pa.points || input.faces.is_empty() {
        format!("{} points", thousands(input.positions.len()))
    } else {
        format!("{} triangles", thousands(input.faces.len()))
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
        assert_eq!(size("800x600").unwrap(), (800, 600));
        assert_eq!(size("512").unwrap(), (512, 512));
        assert!(size("big").is_err());
        assert_eq!(up("-z").unwrap(), [0.0, 0.0, -1.0]);
        assert_eq!(up("0,0,2").unwrap(), [0.0, 0.0, 2.0]);
        assert!(up("w").is_err());
        assert_eq!(range("-1, 2.5").unwrap(), (-1.0, 2.5));
        assert!(range("1").is_err());
    }

    #[test]
    fn values_may_start_with_a_minus() {
        use clap::Parser;
        // `--up -z` as the help writes it, not only `--up=-z`.
        let cli = Cli::try_parse_from([
            "rangefuse",
            "render",
            "a.ply",
            "-o",
            "a.png",
            "--up",
            "-z",
            "--range",
            "-1,2",
            "--view",
            "-30,10",
            "--attribute",
            "q",
        ])
        .unwrap();
        let crate::args::Command::Render(a) = cli.command else {
            panic!("not render")
        };
        assert_eq!(
            (
                a.picture.up.as_str(),
                a.picture.range.as_deref(),
                a.picture.view.as_str()
            ),
            ("-z", Some("-1,2"), "-30,10")
        );
        let p = params(&a.picture, &Flags).unwrap();
        assert_eq!(p.range, Some((-1.0, 2.0)));
        assert!(
            Cli::try_parse_from(["rangefuse", "simulate", "m.ply", "-o", "d", "--up", "-z"])
                .is_ok()
        );
    }
}
