//! The JSON description of a simulated campaign: the exact parameters and, per view, the
//! camera, the true and registered poses and the injected misalignment.
//!
//! Poses are 4x4 row-major scan-to-world matrices (`p_world = M [p_scan, 1]`), the
//! convention of `.aln` files; lengths are world units, angles degrees.

use std::path::Path;

use super::names;
use super::params::{Layout, SimulateParams};
use super::scanner::Simulation;
use crate::io::json::Json;
use crate::scan::Transform;

/// Version of the JSON layout.
pub const FORMAT_VERSION: i64 = 1;

/// The description of `sim`; `source` is the scanned mesh's file, `vertices` and `faces`
/// its counts.
pub fn simulation_json(
    sim: &Simulation,
    source: Option<&Path>,
    vertices: usize,
    faces: usize,
) -> Json {
    let mesh = Json::object()
        .with("path", source.map(|p| p.display().to_string()))
        .with("vertices", vertices)
        .with("faces", faces)
        .with("scale", sim.params.scale)
        .with(
            "bounds",
            Json::object()
                .with("min", sim.bounds[0])
                .with("max", sim.bounds[1]),
        )
        .with("diagonal", sim.diagonal);
    let views: Vec<Json> = sim
        .scans
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let c = &s.camera;
            let m = &s.misalignment;
            Json::object()
                .with("index", i)
                .with("name", s.name.as_str())
                .with("file", format!("{}.ply", s.name))
                .with("width", c.width)
                .with("height", c.height)
                .with(
                    "intrinsics",
                    Json::object()
                        .with("fx", c.focal)
                        .with("fy", c.focal)
                        .with("cx", c.cx)
                        .with("cy", c.cy),
                )
                .with("position", c.position())
                .with("target", s.target)
                .with("up", s.up)
                .with("true_pose", matrix(&c.pose))
                .with("registered_pose", matrix(&s.registered_pose))
                .with(
                    "misalignment",
                    Json::object()
                        .with("rotation_axis", m.axis)
                        .with("rotation_degrees", m.angle)
                        .with("center", m.center)
                        .with("translation", m.translation)
                        .with("matrix", matrix(&m.transform())),
                )
                .with("noise_sigma", s.noise_sigma)
                .with(
                    "counts",
                    Json::object()
                        .with("rays", s.stats.rays)
                        .with("hits", s.stats.hits)
                        .with("dropped_grazing", s.stats.dropped_grazing)
                        .with("masked_discontinuity", s.stats.masked_discontinuity)
                        .with("outliers", s.stats.outliers)
                        .with("samples", s.stats.samples),
                )
        })
        .collect();
    let samples: usize = sim.scans.iter().map(|s| s.stats.samples).sum();
    Json::object()
        .with("format", "rangefuse-simulation")
        .with("version", FORMAT_VERSION)
        .with("pose_convention", "4x4 row-major scan-to-world: p_world = M [p_scan, 1]; scan frame: scanner at the origin looking down -z, x right, y up, grid row 0 at the top")
        .with("mesh", mesh)
        .with("parameters", params_json(&sim.params))
        .with(
            "files",
            Json::object()
                .with("conf", names::CONF)
                .with("aln", names::ALN)
                .with("true_conf", names::TRUE_CONF)
                .with("truth", names::TRUTH),
        )
        .with("samples", samples)
        .with("views", Json::Array(views))
}

/// The parameters as JSON (every default resolved by the scanner).
pub fn params_json(p: &SimulateParams) -> Json {
    let layout = match &p.layout {
        Layout::Sphere => Json::object().with("kind", "sphere"),
        Layout::Turntable {
            elevation,
            top,
            top_elevation,
        } => Json::object()
            .with("kind", "turntable")
            .with("elevation", *elevation)
            .with("top", *top)
            .with("top_elevation", *top_elevation),
        Layout::Given(v) => Json::object().with("kind", "given").with("count", v.len()),
    };
    Json::object()
        .with("seed", p.seed)
        .with("views", p.views)
        .with("layout", layout)
        .with("up", p.up)
        .with("width", p.width)
        .with("height", p.height)
        .with("fov", p.fov)
        .with("distance", p.distance)
        .with("noise", p.noise)
        .with("noise_distance_power", p.noise_distance_power)
        .with("noise_grazing", p.noise_grazing)
        .with("max_angle", p.max_angle)
        .with("discontinuity", p.discontinuity)
        .with("discontinuity_width", p.discontinuity_width)
        .with("rotation", p.rotation)
        .with("translation", p.translation)
        .with("anchor_first", p.anchor_first)
        .with("resolution_spread", p.resolution_spread)
        .with("noise_spread", p.noise_spread)
        .with("outliers", p.outliers)
        .with("outlier_range", p.outlier_range)
        .with("scale", p.scale)
}

fn matrix(t: &Transform) -> Json {
    Json::from(t.to_row_major())
}
