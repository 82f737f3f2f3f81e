//! `ScanSet.from_arrays`: range maps handed over as numpy arrays (a scanner's SDK, a
//! photogrammetry tool, a test), placed by the same code as files
//! ([`rangefuse::io::from_raw`]).

use numpy::{PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rangefuse::io::raw_scan::RawScan;
use rangefuse::scan::{Grid, Viewpoint};
use rangefuse::Transform;

use crate::errors;

/// The keys a scan's dict may hold.
pub const KEYS: [&str; 8] = [
    "points",
    "normals",
    "confidence",
    "intensity",
    "colors",
    "pose",
    "viewpoint",
    "name",
];

/// One scan's dict as (name, raw scan); `k` is its place in the list, for messages.
pub fn raw_scan(py: Python<'_>, k: usize, obj: &Bound<'_, PyAny>) -> PyResult<(String, RawScan)> {
    let bad = |what: String| errors::parameter_message(py, format!("scan {k}: {what}"));
    let d = obj
        .cast::<PyDict>()
        .map_err(|_| bad(format!("expected a dict with the keys {}", KEYS.join(", "))))?;
    for key in d.keys() {
        let key: String = key
            .extract()
            .map_err(|_| bad("keys must be strings".into()))?;
        if !KEYS.contains(&key.as_str()) {
            return Err(bad(format!(
                "unknown key '{key}' (expected {})",
                KEYS.join(", ")
            )));
        }
    }
    let np = py.import("numpy")?;
    let array = |key: &str| -> PyResult<Option<(Vec<usize>, Vec<f64>)>> {
        let Some(v) = d.get_item(key)? else {
            return Ok(None);
        };
        if v.is_none() {
            return Ok(None);
        }
        let not_numbers = || bad(format!("{key} must be an array of numbers"));
        let a = np
            .call_method1("ascontiguousarray", (v, "float64"))
            .map_err(|_| not_numbers())?;
        let a: PyReadonlyArrayDyn<'_, f64> = a.extract().map_err(|_| not_numbers())?;
        Ok(Some((a.shape().to_vec(), a.as_slice()?.to_vec())))
    };
    let (shape, flat) = array("points")?.ok_or_else(|| bad("no 'points'".into()))?;
    // (n, 3) points, or (rows, columns, 3): an organised scan whose raster is kept,
    // non-finite cells being holes.
    let (n, grid) = match shape.as_slice() {
        [n, 3] => (*n, None),
        [rows, cols, 3] => (
            rows * cols,
            Some(Grid {
                width: *cols,
                height: *rows,
                cells: (0..(rows * cols) as u32).collect(),
            }),
        ),
        s => {
            return Err(bad(format!(
                "points have shape {s:?}, expected (n, 3) or (rows, columns, 3)"
            )))
        }
    };
    let points: Vec<[f64; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    // In a raster, a non-finite cell is a hole (no measurement there), not a dropped
    // sample: the samples are the finite cells, in raster order.
    let keep: Option<Vec<bool>> = grid.as_ref().map(|_| {
        points
            .iter()
            .map(|p| p.iter().all(|c| c.is_finite()))
            .collect()
    });
    let kept = |v: Vec<[f64; 3]>| -> Vec<[f64; 3]> {
        match &keep {
            Some(k) => v
                .into_iter()
                .zip(k)
                .filter(|(_, k)| **k)
                .map(|(p, _)| p)
                .collect(),
            None => v,
        }
    };
    let grid = grid.map(|mut g| {
        let k = keep.as_ref().expect("a raster has its cells' flags");
        let mut next = 0u32;
        for (c, &valid) in g.cells.iter_mut().zip(k) {
            *c = if valid {
                next += 1;
                next - 1
            } else {
                Grid::HOLE
            };
        }
        g
    });
    let mut raw = RawScan::from_points(kept(points));
    raw.grid = grid;
    if let Some((s, v)) = array("normals")? {
        if s != shape {
            return Err(bad(format!(
                "normals have shape {s:?}, the points {shape:?}"
            )));
        }
        let normals = kept(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect());
        raw.normals = Some(normals.iter().map(|c| c.map(|x| x as f32)).collect());
    }
    // One value per point of the raster or list, the holes' dropped.
    let per_point = |v: &[f64]| -> Vec<f32> {
        match &keep {
            Some(k) => v
                .iter()
                .zip(k)
                .filter(|(_, k)| **k)
                .map(|(&c, _)| c as f32)
                .collect(),
            None => v.iter().map(|&c| c as f32).collect(),
        }
    };
    for key in ["confidence", "intensity"] {
        if let Some((s, v)) = array(key)? {
            if s.iter().product::<usize>() != n || s.len() != shape.len() - 1 {
                return Err(bad(format!(
                    "{key} has shape {s:?}, expected one value per point ({:?})",
                    &shape[..shape.len() - 1]
                )));
            }
            if key == "confidence" && v.iter().any(|c| !c.is_finite() || *c < 0.0) {
                return Err(bad("confidence must be finite and not negative".into()));
            }
            if v.iter().any(|c| !c.is_finite()) {
                return Err(bad(format!("{key} must be finite")));
            }
            raw.attributes.push((key.into(), per_point(&v)));
        }
    }
    if let Some((s, v)) = array("colors")? {
        if s != shape {
            return Err(bad(format!(
                "colors have shape {s:?}, the points {shape:?} (RGB per point)"
            )));
        }
        if v.iter()
            .any(|c| !(0.0..=255.0).contains(c) || c.fract() != 0.0)
        {
            return Err(bad(
                "colors must be whole numbers from 0 to 255 (8 bits a channel)".into(),
            ));
        }
        let rgb: Vec<[f64; 3]> = v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        raw.colors = Some(kept(rgb).iter().map(|c| c.map(|x| x as u8)).collect());
    }
    if let Some((s, v)) = array("pose")? {
        let m: [f64; 16] = v
            .as_slice()
            .try_into()
            .ok()
            .filter(|_| s == [4, 4])
            .ok_or_else(|| bad(format!("pose has shape {s:?}, expected (4, 4)")))?;
        raw.pose = Transform::from_row_major(&m);
        raw.pose_location = "pose".into();
    }
    raw.viewpoint = match array("viewpoint")? {
        Some((s, v)) if s == [3] && v.iter().all(|c| c.is_finite()) => {
            Some(Viewpoint::Position([v[0], v[1], v[2]]))
        }
        Some((s, _)) => {
            return Err(bad(format!(
                "viewpoint has shape {s:?}, expected (3,) finite"
            )))
        }
        // The scanner at the scan frame's zero, as E57 and PTX scans have it.
        None => Some(Viewpoint::Position([0.0; 3])),
    };
    let name = match d.get_item("name")? {
        Some(v) if !v.is_none() => v
            .extract::<String>()
            .map_err(|_| bad("name must be a string".into()))?,
        _ => format!("scan{k}"),
    };
    Ok((name, raw))
}
