//! `smoothing auto` (docs/design.md section 6, "Support from the data"): the noise
//! estimated from the pairs' residuals after their own alignment, on simulated
//! campaigns of known noise, and h from it.

mod common;

use rangefuse::io::read_mesh;
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::support_rule::{smoothing_for_noise, FLOOR};
use rangefuse::pipeline::{register_step, support_from_evidence, AlignMode, NoiseSupport};
use rangefuse::register::AlignParams;
use rangefuse::simulate::{simulate, write_simulation, SimulateParams};
use rangefuse::weights::WeightParams;
use rangefuse::{load, LoadOptions, NoProgress, ScanSet};

/// The simulated bunny of the calibration (10 views of 400 x 300, true poses) with
/// range noise `noise`, but another seed (2; the constants were fitted on seed 1),
/// loaded with normals.
fn bunny(noise: f64) -> ScanSet {
    let mesh = read_mesh(&common::zipper()).unwrap();
    let p = SimulateParams {
        views: 10,
        width: 400,
        height: 300,
        noise: Some(noise),
        rotation: 0.0,
        translation: Some(0.0),
        seed: 2,
        ..Default::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let sim = simulate(&mesh, &p, &NoProgress).unwrap();
    write_simulation(dir.path(), &sim, &mesh, None, &NoProgress).unwrap();
    let mut set = load(
        &[dir.path().join("true_poses.conf")],
        &LoadOptions::default(),
        &NoProgress,
    )
    .unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    set
}

/// `smoothing auto`'s choice on `set` with `align off` (the check run for the noise
/// alone; the poses not moved).
fn measured(set: &ScanSet) -> NoiseSupport {
    let mut moved = set.clone();
    let (r, w) = register_step(
        &mut moved,
        AlignMode::Off,
        true,
        &AlignParams::default(),
        &WeightParams::default(),
        &NoProgress,
    )
    .unwrap();
    assert!(r.assessment.is_none() && r.refined.is_none() && w.is_some());
    assert!(r.noise_check.is_some());
    support_from_evidence(r.evidence())
}

#[test]
fn the_noise_is_measured_and_h_follows_it() {
    let mut last_h = 0.0;
    for (noise, tolerance) in [(0.0, 0.0), (5e-5, 0.05), (2e-4, 0.05)] {
        let s = measured(&bunny(noise));
        println!("noise {noise:e}: {}", s.reason);
        let estimate = s.noise.unwrap();
        assert!(s.pairs > 10, "{}", s.reason);
        if noise == 0.0 {
            // Below the floor of the residual: no noise, the smallest h.
            assert!(estimate < 0.005 * s.spacing, "{}", s.reason);
            assert_eq!(s.smoothing, FLOOR);
        } else {
            let error = (estimate / noise - 1.0).abs();
            assert!(error < tolerance, "{error}: {}", s.reason);
        }
        assert_eq!(s.smoothing, smoothing_for_noise(estimate / s.spacing));
        assert!(s.smoothing > last_h, "{}", s.reason);
        last_h = s.smoothing;
    }
}

#[test]
fn one_range_map_falls_back_to_the_default() {
    let mut set = bunny(5e-5);
    set.range_maps.truncate(1);
    let s = measured(&set);
    assert_eq!((s.smoothing, s.noise, s.pairs), (1.5, None, 0));
    assert!(s.reason.contains("the default"), "{}", s.reason);
}
