//! `rangefuse.render`: the picture `rangefuse render` draws, of a file, a `Mesh` or
//! range maps, as a numpy array (and a PNG file with `output`).
//!
//! The options become the command line's [`PictureArgs`] and go through its own
//! checks, parameters and drawing ([`rangefuse_cli::render`]); this file only converts
//! the inputs.

use std::path::PathBuf;

use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyString;
use rangefuse::render::{write_png, RenderError};
use rangefuse::ScanSet;
use rangefuse_cli::args::{PictureArgs, RampArg};
use rangefuse_cli::render::{check_options, draw, params, read_input, Input};

use crate::errors::{self, Keywords};
use crate::mesh::PyMesh;
use crate::mesh_input::MeshInput;
use crate::range_map::PyRangeMap;
use crate::scan_set::PyScanSet;

/// An image size: `"WxH"`, one number (a square) or `(width, height)`.
#[derive(FromPyObject)]
pub enum SizeArg {
    /// As the command line writes it.
    Text(String),
    /// A square.
    Side(usize),
    /// `(width, height)`.
    Pair(usize, usize),
}

/// A direction or range: the command line's text, or numbers.
#[derive(FromPyObject)]
pub enum Numbers {
    /// As the command line writes it (`"-z"`, `"0,0,1"`, `"0,1.5"`).
    Text(String),
    /// The numbers.
    Values(Vec<f64>),
}

impl Numbers {
    fn text(self) -> String {
        match self {
            Numbers::Text(s) => s,
            Numbers::Values(v) => v
                .iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(","),
        }
    }
}

/// What to draw, converted with the GIL held (files are read later, without it).
enum Source {
    /// A file, read as `rangefuse render` reads it.
    File(PathBuf),
    /// Already in memory.
    Ready(Input),
    /// `(vertices, faces)` arrays.
    Mesh(MeshInput),
}

/// Draws `input` as `rangefuse render` does and returns the picture as a uint8
/// `(height, width, 3)` RGB array (rows from the top); with `output`, also writes it
/// there as a PNG.
///
/// `input`: a path (PLY, whose scalar vertex properties can colour it and whose faces
/// make a mesh; OFF; OBJ), a `Mesh` (from `reconstruct`; its attribute is `quality`), a
/// `ScanSet` or `RangeMap` (their samples splatted as points in world coordinates, with
/// their normals; attributes: those of their files, e.g. `confidence`), or a
/// `(vertices, faces)` pair of arrays. The options are the command's, same names:
/// `attribute` (a vertex property colouring the picture through the ramp, with a
/// legend), `view` (`"front"`, `"back"`, `"left"`, `"side"`, `"top"`, `"bottom"` or
/// `"azimuth,elevation"` in degrees), `views` (1 to 64 pictures in one image), `size`
/// (`"WxH"`, one number or `(width, height)`; default 1024 x 1024), `shading`
/// (`"smooth"` or `"flat"`), `points` (a mesh's vertices as points), `point_size`
/// (splat radius, pixels; default from the point density), `range` (`(low, high)` or
/// `"low,high"` of the attribute on the ramp; default the 2nd to 98th percentile),
/// `ramp` (`"viridis"` default, `"grey"`), `supersample` (1 to 4), `up` (`"y"`
/// default, an axis name or 3 numbers), `legend` (False: `--no-legend`), `threads`.
///
/// Raises `ParameterError` for a bad option (`range` or `ramp` without `attribute`,
/// naming both) or an attribute the input does not have, the load errors for a file
/// that cannot be read, `OSError` when the PNG cannot be written. The GIL is released.
#[pyfunction]
#[pyo3(signature = (input, *, output = None, attribute = None, view = "front", views = 1,
    size = None, shading = "smooth", points = false, point_size = None, range = None,
    ramp = None, supersample = 2, up = None, legend = true, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn render<'py>(
    py: Python<'py>,
    input: &Bound<'py, PyAny>,
    output: Option<PathBuf>,
    attribute: Option<String>,
    view: &str,
    views: usize,
    size: Option<SizeArg>,
    shading: &str,
    points: bool,
    point_size: Option<f64>,
    range: Option<Numbers>,
    ramp: Option<&str>,
    supersample: usize,
    up: Option<Numbers>,
    legend: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let choice = |name: &str, value: &str, expected: &str| {
        errors::parameter_message(
            py,
            format!("parameter {name} = '{value}': expected {expected}"),
        )
    };
    let args = PictureArgs {
        attribute,
        view: view.to_string(),
        views,
        size: match size {
            None => "1024x1024".into(),
            Some(SizeArg::Text(s)) => s,
            Some(SizeArg::Side(n)) => n.to_string(),
            Some(SizeArg::Pair(w, h)) => format!("{w}x{h}"),
        },
        shading: clap::ValueEnum::from_str(shading, false)
            .map_err(|_| choice("shading", shading, "'smooth' or 'flat'"))?,
        points,
        point_size,
        range: range.map(Numbers::text),
        ramp: ramp
            .map(|r| {
                <RampArg as clap::ValueEnum>::from_str(r, false)
                    .map_err(|_| choice("ramp", r, "'viridis' or 'grey'"))
            })
            .transpose()?,
        supersample,
        up: up.map_or_else(|| "y".into(), Numbers::text),
        no_legend: !legend,
    };
    check_options(&args).map_err(|e| errors::option_error(py, &e))?;
    let p = params(&args, &Keywords).map_err(|e| picture_error(py, &e))?;
    p.validate().map_err(|e| render_error(py, &e))?;
    let source = source(py, input, args.attribute.as_deref())?;
    let result = py.detach(|| {
        let run = || -> anyhow::Result<_> {
            let input = match source {
                Source::File(path) => read_input(&path, args.attribute.as_deref(), &Keywords)?,
                Source::Ready(input) => input,
                Source::Mesh(m) => {
                    let m = m.into_mesh()?;
                    Input {
                        positions: m.vertices,
                        normals: None,
                        faces: m.faces,
                        values: None,
                        colors: None,
                    }
                }
            };
            let img = draw(&args, &p, &input)?;
            if let Some(path) = &output {
                write_png(path, &img)?;
            }
            Ok(img)
        };
        match threads {
            Some(n) => rangefuse::parallel::with_threads(n, run),
            None => run(),
        }
    });
    let img = result.map_err(|e| picture_error(py, &e))?;
    let flat: Vec<u8> = img.pixels.into_flattened();
    PyArray1::from_vec(py, flat).reshape([img.height, img.width, 3])
}

/// The input argument as something to draw; an attribute it lacks is refused here.
fn source(py: Python<'_>, obj: &Bound<'_, PyAny>, attribute: Option<&str>) -> PyResult<Source> {
    if obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__")? {
        return Ok(Source::File(obj.extract::<PathBuf>()?));
    }
    let missing = |have: Vec<&str>| {
        let a = attribute.unwrap_or_default();
        errors::parameter_message(
            py,
            format!(
                "input has no vertex property '{a}' (it has: {})",
                if have.is_empty() {
                    "none".to_string()
                } else {
                    have.join(", ")
                }
            ),
        )
    };
    if let Ok(m) = obj.cast::<PyMesh>() {
        let m = m.get();
        let values = match attribute {
            None => None,
            Some("quality") => Some(m.quality_values().to_vec()),
            Some(_) => return Err(missing(vec!["quality"])),
        };
        let data = m.to_mesh_data();
        return Ok(Source::Ready(Input {
            positions: data.vertices,
            normals: m.normal_values(),
            faces: data.faces,
            values,
            colors: m.color_values(),
        }));
    }
    if let Ok(s) = obj.cast::<PyScanSet>() {
        let set = s.get().inner();
        return points(set, 0..set.range_maps.len(), attribute).map_err(missing);
    }
    if let Ok(r) = obj.cast::<PyRangeMap>() {
        let r = r.get();
        return points(r.set(), r.index()..r.index() + 1, attribute).map_err(missing);
    }
    if attribute.is_some() {
        return Err(missing(Vec::new()));
    }
    MeshInput::extract(py, obj, "input")
        .map(Source::Mesh)
        .map_err(|_| {
            let ty = obj
                .get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "?".into());
            pyo3::exceptions::PyTypeError::new_err(format!(
                "input: expected a path (str or os.PathLike), a rangefuse.Mesh, ScanSet or RangeMap, or a (vertices, faces) pair of arrays, got {ty}"
            ))
        })
}

/// The samples of range maps `which` of `set` as points in world coordinates, with
/// their normals (when every one has them) and the attribute's values; the attribute
/// names the range maps all have when one lacks it.
fn points<'a>(
    set: &'a ScanSet,
    which: std::ops::Range<usize>,
    attribute: Option<&str>,
) -> Result<Source, Vec<&'a str>> {
    let maps = &set.range_maps[which];
    let o = set.origin;
    let positions: Vec<[f64; 3]> = maps
        .iter()
        .flat_map(|rm| rm.points.iter())
        .map(|p| [0, 1, 2].map(|a| p[a] as f64 + o[a]))
        .collect();
    let normals = maps
        .iter()
        .all(|rm| rm.normals.len() == rm.points.len())
        .then(|| {
            maps.iter()
                .flat_map(|rm| rm.normals.iter().copied())
                .collect()
        });
    let values = match attribute {
        None => None,
        Some(a) => {
            let found: Option<Vec<&Vec<f32>>> = maps
                .iter()
                .map(|rm| rm.attributes.iter().find(|(n, _)| n == a).map(|(_, v)| v))
                .collect();
            match found {
                Some(vs) => Some(vs.into_iter().flatten().copied().collect()),
                None => {
                    let mut have: Vec<&str> = maps
                        .first()
                        .map(|rm| rm.attributes.iter().map(|(n, _)| n.as_str()).collect())
                        .unwrap_or_default();
                    have.retain(|n| {
                        maps.iter()
                            .all(|rm| rm.attributes.iter().any(|(m, _)| m == n))
                    });
                    return Err(have);
                }
            }
        }
    };
    // Colours when every range map drawn has them.
    let colors = maps.iter().all(|rm| rm.has_colors()).then(|| {
        maps.iter()
            .flat_map(|rm| rm.colors.iter().copied())
            .collect()
    });
    Ok(Source::Ready(Input {
        positions,
        normals,
        faces: Vec::new(),
        values,
        colors,
    }))
}

/// The Python exception of a renderer error.
pub fn render_error(py: Python<'_>, e: &RenderError) -> PyErr {
    match e {
        RenderError::Write(w) => errors::write_error(py, w),
        RenderError::Empty(_) => errors::RangefuseError::new_err(e.to_string()),
        _ => errors::parameter_message(py, e.to_string()),
    }
}

/// The Python exception of a failure of the command line's picture code: the load and
/// render errors by their kind, the rest (a malformed option, an attribute the file
/// lacks) as `ParameterError`.
fn picture_error(py: Python<'_>, e: &anyhow::Error) -> PyErr {
    if let Some(l) = e.downcast_ref::<rangefuse::LoadError>() {
        return errors::load_error(py, l);
    }
    if let Some(r) = e.downcast_ref::<RenderError>() {
        return render_error(py, r);
    }
    if let Some(io) = e.downcast_ref::<std::io::Error>() {
        if io.kind() == std::io::ErrorKind::NotFound {
            return pyo3::exceptions::PyFileNotFoundError::new_err(format!("{e:#}"));
        }
        return pyo3::exceptions::PyOSError::new_err(format!("{e:#}"));
    }
    errors::parameter_message(py, format!("{e:#}"))
}
