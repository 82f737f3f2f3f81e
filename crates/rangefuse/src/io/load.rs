//! The one entry point that turns input paths into a [`ScanSet`].
//!
//! Inputs: PLY files (already aligned, or with a sibling `.xf` holding their
//! transform), Stanford `.conf` files, MeshLab `.aln` files, in any mix. Every named file
//! is checked to exist before anything is read, so a campaign with a missing scan fails
//! at once, naming the first missing file. Files are read in parallel.

use std::path::{Path, PathBuf};

use super::align::{read_aln, read_conf, read_xf};
use super::error::LoadError;
use super::ply::{read_ply, PlyData};
use crate::parallel;
use crate::progress::Progress;
use crate::scan::{
    choose_origin, Aabb, NormalSource, RangeMap, RigidCheck, ScanSet, Transform, Viewpoint,
};

/// Options of [`load`].
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// World position subtracted from every coordinate; `None` picks one with
    /// [`choose_origin`] from the union of the aligned scans (zero for ordinary data).
    pub origin: Option<[f64; 3]>,
}

/// One scan to read and how to place it.
#[derive(Debug, Clone)]
struct ScanSpec {
    path: PathBuf,
    transform: Transform,
    /// Where the transform came from, for messages: (file, "line N").
    transform_from: Option<(PathBuf, String)>,
}

/// Loads the range maps named by `inputs`.
pub fn load(
    inputs: &[PathBuf],
    opts: &LoadOptions,
    progress: &dyn Progress,
) -> Result<ScanSet, LoadError> {
    if inputs.is_empty() {
        return Err(LoadError::NoInput);
    }
    let mut warnings = Vec::new();
    let specs = resolve_inputs(inputs, &mut warnings)?;
    for s in &specs {
        match s.transform.check_rigid() {
            Ok(RigidCheck::Rigid) => {}
            Ok(RigidCheck::NotRigid(msg)) => {
                let (f, at) = s
                    .transform_from
                    .clone()
                    .unwrap_or((s.path.clone(), "transform".into()));
                warnings.push(format!("{}: {at}: {msg}", f.display()));
            }
            Err(message) => {
                let (path, location) = s
                    .transform_from
                    .clone()
                    .unwrap_or((s.path.clone(), "transform".into()));
                return Err(LoadError::Transform {
                    path,
                    location,
                    message,
                });
            }
        }
    }

    // Read and place each scan in the world frame (f64, non-finite samples dropped),
    // scans in parallel.
    progress.start("reading scans", specs.len() as u64);
    let read: Vec<Result<Placed, LoadError>> = parallel::map_slice(&specs, |s| {
        let r = read_ply(&s.path).and_then(|data| place(s, data));
        progress.advance(1);
        r
    });
    progress.finish();
    let mut placed = Vec::with_capacity(specs.len());
    for r in read {
        let p = r?;
        warnings.extend(p.warnings.iter().cloned());
        placed.push(p);
    }
    let origin = match opts.origin {
        Some(o) => o,
        None => {
            let b = placed
                .iter()
                .filter_map(|p| Aabb::of_f64(&p.world))
                .reduce(|a, b| a.union(&b))
                .expect("non-empty scans");
            choose_origin(&b)
        }
    };
    let mut set = ScanSet::with_origin(origin);
    parallel::for_each_mut(&mut placed, |p| {
        let rm = &mut p.range_map;
        rm.points = p
            .world
            .iter()
            .map(|q| [0, 1, 2].map(|i| (q[i] - origin[i]) as f32))
            .collect();
        if let Some(Viewpoint::Position(c)) = rm.viewpoint {
            rm.viewpoint = Some(Viewpoint::Position([0, 1, 2].map(|i| c[i] - origin[i])));
        }
        p.world = Vec::new();
    });
    set.range_maps = placed.into_iter().map(|p| p.range_map).collect();
    set.warnings = warnings;
    Ok(set)
}

fn ext_of(p: &Path) -> String {
    p.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

fn resolve_inputs(
    inputs: &[PathBuf],
    warnings: &mut Vec<String>,
) -> Result<Vec<ScanSpec>, LoadError> {
    let mut specs = Vec::new();
    for input in inputs {
        if std::fs::metadata(input).is_err() || input.is_dir() {
            let source = std::fs::metadata(input)
                .err()
                .unwrap_or_else(|| std::io::Error::from(std::io::ErrorKind::IsADirectory));
            return Err(LoadError::Read {
                path: input.clone(),
                source,
            });
        }
        match ext_of(input).as_str() {
            "conf" | "aln" => {
                let a = if ext_of(input) == "conf" {
                    read_conf(input)?
                } else {
                    read_aln(input)?
                };
                warnings.extend(a.warnings);
                for s in a.scans {
                    if !s.path.is_file() {
                        return Err(LoadError::MissingFile {
                            list: input.clone(),
                            line: s.line,
                            missing: s.path,
                        });
                    }
                    if let Some(w) = s.weight {
                        if w != 1.0 {
                            warnings.push(format!(
                                "{}: line {}: mesh weight {w} is not used yet",
                                input.display(),
                                s.line
                            ));
                        }
                    }
                    specs.push(ScanSpec {
                        path: s.path,
                        transform: s.transform,
                        transform_from: Some((input.clone(), format!("line {}", s.line))),
                    });
                }
            }
            "ply" => {
                let xf = input.with_extension("xf");
                let (transform, from) = if xf.is_file() {
                    (read_xf(&xf)?, Some((xf, "matrix".to_string())))
                } else {
                    (Transform::identity(), None)
                };
                specs.push(ScanSpec {
                    path: input.clone(),
                    transform,
                    transform_from: from,
                });
            }
            _ => {
                return Err(LoadError::Unsupported {
                    path: input.clone(),
                })
            }
        }
    }
    Ok(specs)
}

/// A scan read and placed in the world frame, before the origin is known.
struct Placed {
    /// Everything but the points.
    range_map: RangeMap,
    /// `#P by 3` world-frame points (f64).
    world: Vec<[f64; 3]>,
    /// Problems found in this scan.
    warnings: Vec<String>,
}

/// Applies the transform and drops non-finite samples.
fn place(spec: &ScanSpec, data: PlyData) -> Result<Placed, LoadError> {
    let mut warnings = Vec::new();
    let warnings = &mut warnings;
    let path = &spec.path;
    if let Some((line, text)) = data.unknown_header_lines.first() {
        warnings.push(format!(
            "{}: header line {line}: skipped {} unknown header line(s) (first: '{text}')",
            path.display(),
            data.unknown_header_lines.len()
        ));
    }
    if data.degenerate_faces > 0 {
        warnings.push(format!(
            "{}: skipped {} faces with fewer than 3 vertices",
            path.display(),
            data.degenerate_faces
        ));
    }
    let camera = data.viewpoint;
    let n = data.points.len();
    let keep: Vec<bool> = data
        .points
        .iter()
        .map(|p| p.iter().all(|v| v.is_finite()))
        .collect();
    let dropped = keep.iter().filter(|k| !**k).count();
    if n - dropped == 0 {
        return Err(LoadError::Empty {
            path: path.clone(),
            dropped,
        });
    }
    let mut remap = vec![u32::MAX; n];
    let mut next = 0u32;
    for i in 0..n {
        if keep[i] {
            remap[i] = next;
            next += 1;
        }
    }
    let pick = |v: &[f32]| -> Vec<f32> {
        v.iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(x, _)| *x)
            .collect()
    };
    let t = &spec.transform;
    let world: Vec<[f64; 3]> = data
        .points
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(p, _)| t.apply_point(*p))
        .collect();

    let mut normals = Vec::new();
    let mut normal_source = NormalSource::None;
    if let Some(ns) = &data.normals {
        let rotated: Vec<Option<[f32; 3]>> = ns
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(v, _)| crate::normals::normalize(t.apply_vector(v.map(f64::from))))
            .collect();
        let bad = rotated.iter().filter(|v| v.is_none()).count();
        if bad == 0 {
            normals = rotated.into_iter().map(|v| v.unwrap()).collect();
            normal_source = NormalSource::File;
        } else {
            warnings.push(format!(
                "{}: {bad} normals are zero or not finite; normals will be estimated instead",
                path.display()
            ));
        }
    }
    // Indices need remapping only when samples were dropped (the rare case).
    let (faces, grid) = if dropped == 0 {
        (data.faces, data.grid)
    } else {
        let faces: Vec<[u32; 3]> = data
            .faces
            .iter()
            .map(|f| f.map(|i| remap[i as usize]))
            .filter(|f| f.iter().all(|&i| i != u32::MAX))
            .collect();
        let grid = data.grid.map(|mut g| {
            for c in g.cells.iter_mut() {
                if *c != crate::scan::Grid::HOLE {
                    *c = remap[*c as usize];
                }
            }
            g
        });
        (faces, grid)
    };
    if dropped > 0 {
        warnings.push(format!(
            "{}: dropped {dropped} samples with NaN or infinite coordinates",
            path.display()
        ));
    }
    // The scanner's position when the file has a camera element. Else, for a range
    // grid: the scan frame's scanner looks down -z (Stanford / Cyberware convention,
    // checked on the real scans), so the direction toward it is the scan frame's +z, in
    // the world frame.
    let viewpoint = match camera {
        Some(c) => Some(Viewpoint::Position(t.apply_point(c))),
        None => grid.as_ref().map(|_| {
            let d = t.apply_vector([0.0, 0.0, 1.0]);
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            Viewpoint::Direction(d.map(|v| v / l))
        }),
    };
    let rm = RangeMap {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        path: Some(path.clone()),
        points: Vec::new(),
        normals,
        normal_source,
        grid,
        faces,
        attributes: data
            .attributes
            .iter()
            .map(|(k, v)| (k.clone(), pick(v)))
            .collect(),
        transform: *t,
        viewpoint,
        dropped_nonfinite: dropped,
    };
    Ok(Placed {
        range_map: rm,
        world,
        warnings: std::mem::take(warnings),
    })
}
