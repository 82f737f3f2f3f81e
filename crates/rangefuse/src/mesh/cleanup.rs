//! Clean-up of a reconstructed mesh before it is used: the quality trim relative to
//! the mesh's own support (`trim`, a percentile), dropping small pieces
//! (`min_component`, by area against the largest) and decimation (`target_faces`,
//! quadric-error simplification keeping boundaries). The parameters, their checks and
//! what each step did; the reconstruction runs the steps in this order: trim, manifold
//! split, components, simplification (whose own split keeps the result manifold).

use std::time::Instant;

use super::compact::compose_kept;
use super::components::{remove_small_components, ComponentFilter};
use super::simplify::{simplify, Simplification};
use super::trim::PercentileTrim;
use super::TriMesh;
use crate::params::{check, ParamError};

/// Parameters of the clean-up. Every step is off by default.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CleanupParams {
    /// Drop the triangles with a vertex whose support (quality: the kernel weight sum)
    /// is below this percentile of the mesh vertices' support values, in percent
    /// (`0 <= trim < 100`; [`super::support_percentile`] defines the rank). The
    /// relative form of `min_quality`, which it cannot be used with. Default off.
    pub trim: Option<f64>,
    /// Drop the connected pieces whose area is below this fraction of the largest
    /// piece's area (`0 <= min_component <= 1`; [`super::remove_small_components`]).
    /// Default off.
    pub min_component: Option<f64>,
    /// Simplify to this many triangles (at least 1; [`super::simplify`]), keeping the
    /// boundary edges and the mesh manifold. Default off.
    pub target_faces: Option<usize>,
}

impl CleanupParams {
    /// True when some step is on.
    pub fn any(&self) -> bool {
        self.trim.is_some() || self.min_component.is_some() || self.target_faces.is_some()
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        if let Some(p) = self.trim {
            check(
                "trim",
                p,
                p.is_finite() && (0.0..100.0).contains(&p),
                "must be a percentile, at least 0 and below 100",
            )?;
        }
        if let Some(f) = self.min_component {
            check(
                "min_component",
                f,
                f.is_finite() && (0.0..=1.0).contains(&f),
                "must be a fraction of the largest piece's area, between 0 and 1",
            )?;
        }
        if let Some(n) = self.target_faces {
            check(
                "target_faces",
                n as f64,
                n >= 1,
                "must be a whole number of triangles >= 1",
            )?;
        }
        Ok(())
    }
}

/// What the clean-up did, step by step (`None`: the step was off).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CleanupReport {
    /// The percentile trim.
    pub trim: Option<PercentileTrim>,
    /// The small pieces dropped, with the time of the step (seconds).
    pub components: Option<(ComponentFilter, f64)>,
    /// The simplification.
    pub simplify: Option<Simplification>,
}

/// The steps after the manifold split: small pieces, then the simplification (the
/// pieces go first, so that the triangle budget is spent on what stays). `locked`
/// (`#V` or empty) marks vertices the simplification keeps. Fills `report`'s
/// `components` and `simplify`; returns for each vertex before whether it was kept.
pub fn clean_up_split(
    mesh: &mut TriMesh,
    params: &CleanupParams,
    locked: &[bool],
    report: &mut CleanupReport,
) -> Vec<bool> {
    let mut kept = vec![true; mesh.vertices.len()];
    let mut locked = locked.to_vec();
    if let Some(f) = params.min_component {
        let t = Instant::now();
        let (r, k) = remove_small_components(mesh, f);
        report.components = Some((r, t.elapsed().as_secs_f64()));
        if locked.len() == k.len() {
            locked = locked
                .iter()
                .zip(&k)
                .filter(|(_, k)| **k)
                .map(|(l, _)| *l)
                .collect();
        }
        kept = compose_kept(&kept, &k);
    }
    if let Some(n) = params.target_faces {
        let (s, k) = simplify(mesh, n, &locked);
        report.simplify = Some(s);
        // The split's copies come after the kept vertices: `k` covers the vertices
        // before the simplification.
        kept = compose_kept(&kept, &k);
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_values_name_the_parameter() {
        assert!(CleanupParams::default().validate().is_ok());
        assert!(!CleanupParams::default().any());
        for (p, name) in [
            (
                CleanupParams {
                    trim: Some(100.0),
                    ..Default::default()
                },
                "trim",
            ),
            (
                CleanupParams {
                    trim: Some(-1.0),
                    ..Default::default()
                },
                "trim",
            ),
            (
                CleanupParams {
                    trim: Some(f64::NAN),
                    ..Default::default()
                },
                "trim",
            ),
            (
                CleanupParams {
                    min_component: Some(1.5),
                    ..Default::default()
                },
                "min_component",
            ),
            (
                CleanupParams {
                    min_component: Some(-0.1),
                    ..Default::default()
                },
                "min_component",
            ),
            (
                CleanupParams {
                    target_faces: Some(0),
                    ..Default::default()
                },
                "target_faces",
            ),
        ] {
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, name);
            let m = e.to_string();
            assert!(
                m.starts_with(&format!("parameter {name} = ")) && !m.contains('\n'),
                "{m}"
            );
        }
        for p in [
            CleanupParams {
                trim: Some(0.0),
                min_component: Some(0.0),
                target_faces: Some(1),
            },
            CleanupParams {
                trim: Some(99.9),
                min_component: Some(1.0),
                target_faces: None,
            },
        ] {
            assert!(p.validate().is_ok() && p.any());
        }
    }
}
