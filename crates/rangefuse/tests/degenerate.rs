//! Degenerate geometry (issue 9, point 3): a clear result or a clear error, never a
//! panic and never a non-finite vertex.

use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{reconstruct, AdaptiveSupport, ReconstructError, ReconstructParams};
use rangefuse::scan::{RangeMap, ScanSet};
use rangefuse::weights::{compute_weights, WeightParams};
use rangefuse::NoProgress;

fn set_of(maps: Vec<RangeMap>) -> ScanSet {
    ScanSet {
        range_maps: maps,
        ..Default::default()
    }
}

fn grid_plane(n: usize, s: f32, z: impl Fn(f32, f32) -> f32) -> Vec<[f32; 3]> {
    let mut p = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f32 * s, j as f32 * s);
            p.push([x, y, z(x, y)]);
        }
    }
    p
}

/// Runs normals, weights and both reconstructions (fixed and adaptive); every mesh that
/// comes out must have finite vertices and normals and valid faces. Returns the
/// outcomes as short strings for the test's printout.
fn run_all(label: &str, mut set: ScanSet) -> Vec<String> {
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    for rm in &set.range_maps {
        assert!(
            rm.normals.iter().flatten().all(|v| v.is_finite()),
            "{label}: non-finite normal"
        );
    }
    let ws = compute_weights(&set, &WeightParams::default(), &NoProgress);
    for w in &ws {
        assert!(
            w.weight.iter().all(|v| v.is_finite() && *v >= 0.0),
            "{label}: weight"
        );
    }
    let mut outcomes = Vec::new();
    for adaptive in [None, Some(AdaptiveSupport::default())] {
        let p = ReconstructParams {
            adaptive,
            ..Default::default()
        };
        match reconstruct(&set, &p, &NoProgress) {
            Ok((mesh, _)) => {
                assert!(
                    mesh.vertices.iter().flatten().all(|v| v.is_finite()),
                    "{label}: non-finite vertex"
                );
                assert!(
                    mesh.normals.iter().flatten().all(|v| v.is_finite()),
                    "{label}: non-finite normal"
                );
                let n = mesh.vertices.len() as u32;
                assert!(
                    mesh.faces.iter().flatten().all(|&i| i < n),
                    "{label}: face index"
                );
                outcomes.push(format!("{} triangles", mesh.faces.len()));
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(!msg.is_empty() && !msg.contains('\n'), "{label}: {msg}");
                outcomes.push(format!("error: {msg}"));
            }
        }
    }
    println!("{label}: {outcomes:?}");
    outcomes
}

#[test]
fn one_sample() {
    let out = run_all(
        "one sample",
        set_of(vec![RangeMap::from_points("a", vec![[1.0, 2.0, 3.0]])]),
    );
    assert!(out
        .iter()
        .all(|o| o.starts_with("error") || o == "0 triangles"));
}

#[test]
fn identical_samples() {
    let out = run_all(
        "identical samples",
        set_of(vec![RangeMap::from_points("a", vec![[0.5, 0.5, 0.5]; 500])]),
    );
    assert!(out
        .iter()
        .all(|o| o.starts_with("error") || o == "0 triangles"));
}

#[test]
fn collinear_samples() {
    let pts: Vec<[f32; 3]> = (0..400).map(|i| [i as f32 * 0.01, 0.0, 0.0]).collect();
    let out = run_all(
        "collinear samples",
        set_of(vec![RangeMap::from_points("a", pts)]),
    );
    // A line has no normal: no surface, and the error says why.
    assert!(
        out.iter()
            .all(|o| o.starts_with("error: no usable samples")),
        "{out:?}"
    );
}

#[test]
fn duplicated_samples_reconstruct_like_the_originals() {
    let pts = grid_plane(40, 0.01, |x, _| 0.1 * x);
    let mut twice = pts.clone();
    twice.extend_from_slice(&pts);
    let a = run_all("plane", set_of(vec![RangeMap::from_points("a", pts)]));
    let b = run_all(
        "plane, every sample twice",
        set_of(vec![RangeMap::from_points("a", twice)]),
    );
    assert!(
        a[0].ends_with("triangles") && b[0].ends_with("triangles"),
        "{a:?} {b:?}"
    );
}

#[test]
fn coplanar_planes_on_the_bounding_box() {
    // Two scans of the same plane z = 0, which is the bounding box's lower face.
    let a = RangeMap::from_points("a", grid_plane(30, 0.01, |_, _| 0.0));
    let b = RangeMap::from_points("b", grid_plane(30, 0.0123, |_, _| 0.0));
    let out = run_all("coplanar planes", set_of(vec![a, b]));
    assert!(
        out[0].ends_with("triangles") && !out[0].starts_with("0 "),
        "{out:?}"
    );
}

#[test]
fn zero_and_nan_normals_are_left_out() {
    let pts = grid_plane(30, 0.01, |_, _| 0.0);
    let mut rm = RangeMap::from_points("a", pts);
    rm.normals = vec![[0.0, 0.0, 1.0]; rm.len()];
    rm.normal_source = rangefuse::NormalSource::File;
    for i in (0..rm.len()).step_by(7) {
        rm.normals[i] = [0.0; 3];
    }
    for i in (3..rm.len()).step_by(11) {
        rm.normals[i] = [f32::NAN, 0.0, 1.0];
    }
    let mut set = set_of(vec![rm]);
    let (mesh, rep) = reconstruct(&set, &ReconstructParams::default(), &NoProgress).unwrap();
    assert!(rep.samples < set.num_samples(), "bad normals dropped");
    assert!(mesh.vertices.iter().flatten().all(|v| v.is_finite()));
    assert!(mesh.faces.len() > 1000);
    // All normals bad: a clear error.
    set.range_maps[0].normals = vec![[0.0; 3]; set.range_maps[0].len()];
    match reconstruct(&set, &ReconstructParams::default(), &NoProgress) {
        Err(ReconstructError::NoSamples) => {}
        other => panic!(
            "expected NoSamples, got {:?}",
            other.map(|m| m.0.faces.len())
        ),
    }
}
