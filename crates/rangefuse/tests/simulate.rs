//! The virtual range scanner end to end: samples on the true surface within the noise
//! model, files that agree with the JSON, poses that put the samples back, determinism.

use std::path::Path;

use rangefuse::io::ply::read_ply;
use rangefuse::io::{read_aln, read_conf, MeshData};
use rangefuse::metrics::{MeshDistance, MeshView};
use rangefuse::scan::{Transform, Viewpoint};
use rangefuse::shapes::{cuboid, icosphere};
use rangefuse::simulate::{
    simulate, write_simulation, Layout, SimulateError, SimulateParams, Simulation, ViewSpec,
};
use rangefuse::{load, parallel, LoadOptions, NoProgress};
use serde_json::Value;

/// Small, exact campaigns: no noise, no misalignment.
fn exact(views: usize) -> SimulateParams {
    SimulateParams {
        views,
        width: 120,
        height: 90,
        noise: Some(0.0),
        rotation: 0.0,
        translation: Some(0.0),
        ..Default::default()
    }
}

fn run(mesh: &MeshData, p: &SimulateParams, dir: &Path) -> Simulation {
    let sim = simulate(mesh, p, &NoProgress).unwrap();
    write_simulation(dir, &sim, mesh, None, &NoProgress).unwrap();
    sim
}

/// World positions of every sample of the range maps named by `conf` (f64).
fn loaded(conf: &Path) -> Vec<Vec<[f64; 3]>> {
    let set = load(&[conf.to_path_buf()], &LoadOptions::default(), &NoProgress).unwrap();
    set.range_maps
        .iter()
        .map(|rm| rm.points.iter().map(|p| set.to_world(*p)).collect())
        .collect()
}

#[test]
fn noiseless_sphere_samples_lie_on_the_mesh_at_float_precision() {
    let mesh = icosphere(5, 1.0);
    let dir = tempfile::tempdir().unwrap();
    let sim = run(&mesh, &exact(6), dir.path());
    let md = MeshDistance::new(&mesh).unwrap();
    let mut n = 0;
    for scan in loaded(&dir.path().join("true_poses.conf")) {
        for p in scan {
            // f32 scan-frame coordinates at ~3.8 radii from the scanner: ~2e-7 rounding.
            let d = md.distance(&p);
            assert!(d < 1e-6, "{p:?}: {d}");
            n += 1;
        }
    }
    let expected: usize = sim.scans.iter().map(|s| s.stats.samples).sum();
    assert_eq!(n, expected);
    assert!(n > 6 * 1500, "{n}");
    // With no misalignment the registered poses are the true ones.
    for s in &sim.scans {
        assert_eq!(s.registered_pose, s.camera.pose);
        assert_eq!(s.stats.outliers, 0);
        assert!(s.stats.dropped_grazing > 0, "the sphere's rim is grazing");
    }
}

#[test]
fn noiseless_cube_samples_lie_on_its_faces() {
    let mesh = cuboid([1.0, 1.0, 1.0], 2);
    let dir = tempfile::tempdir().unwrap();
    let p = SimulateParams {
        layout: Layout::Turntable {
            elevation: 30.0,
            top: 1,
            top_elevation: 80.0,
        },
        ..exact(5)
    };
    run(&mesh, &p, dir.path());
    let mut n = 0;
    for scan in loaded(&dir.path().join("scans.conf")) {
        for q in scan {
            // On the surface of the cube: the largest coordinate is 1 in absolute value.
            let m = q.iter().fold(0.0f64, |a, c| a.max(c.abs()));
            assert!((m - 1.0).abs() < 1e-6, "{q:?}");
            n += 1;
        }
    }
    assert!(n > 5 * 1000, "{n}");
}

#[test]
fn noisy_samples_stay_within_the_noise_model() {
    let mesh = icosphere(5, 1.0);
    let sigma = 2e-3;
    let p = SimulateParams {
        noise: Some(sigma),
        ..exact(4)
    };
    let sim = simulate(&mesh, &p, &NoProgress).unwrap();
    let md = MeshDistance::new(&mesh).unwrap();
    let (mut sum2, mut n, mut worst) = (0.0, 0usize, 0.0f64);
    for s in &sim.scans {
        for q in &s.points {
            let w = s.camera.pose.apply_point(q.map(f64::from));
            let d = md.distance(&w);
            worst = worst.max(d);
            sum2 += d * d;
            n += 1;
        }
    }
    let rms = (sum2 / n as f64).sqrt();
    // The range error is normal with sigma along the ray; the distance to the surface is
    // its component along the normal, |cos| in [cos 75 deg, 1] times it: rms between
    // about 0.6 sigma and sigma. No sample beyond 5.5 sigma (p < 4e-8 each).
    assert!(worst < 5.5 * sigma, "{worst}");
    assert!(rms > 0.6 * sigma && rms < 1.02 * sigma, "{rms}");
}

/// `noise_spread F`: each view's noise is `noise F^(u - 1/2)`, within `[noise /
/// sqrt(F), noise sqrt(F)]`, drawn from the seed (the same campaign again), and the
/// samples' spread follows each view's own noise.
#[test]
fn noise_spread_varies_the_noise_between_views_by_up_to_its_factor() {
    let mesh = icosphere(5, 1.0);
    let sigma = 2e-3;
    let p = SimulateParams {
        noise: Some(sigma),
        noise_spread: 10.0,
        seed: 4,
        ..exact(6)
    };
    let sim = simulate(&mesh, &p, &NoProgress).unwrap();
    let again = simulate(&mesh, &p, &NoProgress).unwrap();
    let md = MeshDistance::new(&mesh).unwrap();
    let sigmas: Vec<f64> = sim.scans.iter().map(|s| s.noise_sigma).collect();
    println!("per-view noise: {sigmas:?}");
    let lo = sigma / 10f64.sqrt();
    assert!(
        sigmas.iter().all(|&s| s >= lo && s <= sigma * 10f64.sqrt()),
        "{sigmas:?}"
    );
    let (min, max) = sigmas
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &s| (a.min(s), b.max(s)));
    assert!(max / min > 2.0, "{sigmas:?}");
    for (s, t) in sim.scans.iter().zip(&again.scans) {
        assert_eq!(s.noise_sigma, t.noise_sigma);
        assert_eq!(s.points, t.points);
        let rms = (s
            .points
            .iter()
            .map(|q| {
                md.distance(&s.camera.pose.apply_point(q.map(f64::from)))
                    .powi(2)
            })
            .sum::<f64>()
            / s.points.len() as f64)
            .sqrt();
        // As above, between about 0.6 and 1 times the view's own sigma.
        assert!(
            rms > 0.6 * s.noise_sigma && rms < 1.02 * s.noise_sigma,
            "{rms} {}",
            s.noise_sigma
        );
    }
}

#[test]
fn json_matches_the_files_and_the_poses_put_the_samples_back() {
    let mesh = icosphere(4, 0.5);
    let dir = tempfile::tempdir().unwrap();
    let p = SimulateParams {
        views: 5,
        width: 80,
        height: 60,
        resolution_spread: 0.3,
        rotation: 0.5,
        translation: Some(0.01),
        seed: 11,
        ..Default::default()
    };
    let sim = run(&mesh, &p, dir.path());
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("simulation.json")).unwrap())
            .unwrap();
    let views = json["views"].as_array().unwrap();
    let plys: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("scan_") && n.ends_with(".ply"))
        .collect();
    assert_eq!(views.len(), 5);
    assert_eq!(plys.len(), 5);
    assert_eq!(json["parameters"]["seed"], 11);
    assert_eq!(json["parameters"]["views"], 5);
    assert_eq!(json["parameters"]["translation"], 0.01);
    // The default noise, resolved: 1e-4 of the diagonal.
    let diag = json["mesh"]["diagonal"].as_f64().unwrap();
    assert!((json["parameters"]["noise"].as_f64().unwrap() - 1e-4 * diag).abs() < 1e-15);
    let conf = read_conf(&dir.path().join("scans.conf")).unwrap();
    let aln = read_aln(&dir.path().join("scans.aln")).unwrap();
    let truth = read_conf(&dir.path().join("true_poses.conf")).unwrap();
    assert_eq!(
        (conf.scans.len(), aln.scans.len(), truth.scans.len()),
        (5, 5, 5)
    );
    let mat = |v: &Value| -> Transform {
        let a: Vec<f64> = v
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        Transform::from_row_major(&a.try_into().unwrap())
    };
    let close = |a: &Transform, b: &Transform, tol: f64| {
        a.to_row_major()
            .iter()
            .zip(b.to_row_major())
            .all(|(x, y)| (x - y).abs() <= tol)
    };
    let mut sizes = std::collections::HashSet::new();
    let sets: Vec<Vec<Vec<[f64; 3]>>> = ["scans.conf", "scans.aln", "true_poses.conf"]
        .iter()
        .map(|f| loaded(&dir.path().join(f)))
        .collect();
    for (i, v) in views.iter().enumerate() {
        let file = dir.path().join(v["file"].as_str().unwrap());
        let ply = read_ply(&file).unwrap();
        let grid = ply.grid.as_ref().unwrap();
        assert_eq!(grid.width as u64, v["width"].as_u64().unwrap());
        assert_eq!(grid.height as u64, v["height"].as_u64().unwrap());
        assert_eq!(
            ply.points.len() as u64,
            v["counts"]["samples"].as_u64().unwrap()
        );
        assert_eq!(grid.valid_cells(), ply.points.len());
        assert_eq!(
            ply.viewpoint,
            Some([0.0; 3]),
            "the scanner sits at the origin"
        );
        sizes.insert((grid.width, grid.height));
        let c = &v["counts"];
        assert_eq!(
            c["hits"].as_u64().unwrap(),
            c["samples"].as_u64().unwrap()
                + c["dropped_grazing"].as_u64().unwrap()
                + c["masked_discontinuity"].as_u64().unwrap()
        );
        // Registered = misalignment * true, in the JSON and in the alignment files.
        let t = mat(&v["true_pose"]);
        let r = mat(&v["registered_pose"]);
        let m = mat(&v["misalignment"]["matrix"]);
        assert!(close(&r, &m.compose(&t), 1e-12));
        assert!(close(&conf.scans[i].transform, &r, 1e-12));
        assert!(close(&aln.scans[i].transform, &r, 1e-12));
        assert!(close(&truth.scans[i].transform, &t, 1e-12));
        assert!(conf.scans[i].path.ends_with(v["file"].as_str().unwrap()));
        // The misalignment recorded is the motion between the two loads of each sample.
        let angle = v["misalignment"]["rotation_degrees"].as_f64().unwrap();
        let tr: Vec<f64> = v["misalignment"]["translation"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        if i == 0 {
            assert_eq!(angle, 0.0, "the first view is the anchor");
            assert_eq!(tr, vec![0.0; 3]);
        } else {
            assert!(angle != 0.0 && tr.iter().all(|&x| x != 0.0));
        }
        let s = &sim.scans[i];
        assert_eq!(s.misalignment.angle, angle);
        for (k, q) in s.points.iter().enumerate().step_by(37) {
            let p = q.map(f64::from);
            let want_r = r.apply_point(p);
            let want_t = t.apply_point(p);
            for (set, want) in [(&sets[0], want_r), (&sets[1], want_r), (&sets[2], want_t)] {
                let got = set[i][k];
                assert!(
                    (0..3).all(|a| (got[a] - want[a]).abs() < 1e-6),
                    "{got:?} {want:?}"
                );
            }
            let moved = m.apply_point(want_t);
            assert!((0..3).all(|a| (moved[a] - want_r[a]).abs() < 1e-9));
        }
    }
    assert!(
        sizes.len() > 1,
        "resolution spread gives different sizes: {sizes:?}"
    );
    // The scanner's position reaches the loaded range maps.
    let set = load(
        &[dir.path().join("true_poses.conf")],
        &LoadOptions::default(),
        &NoProgress,
    )
    .unwrap();
    for (rm, v) in set.range_maps.iter().zip(views) {
        let Some(Viewpoint::Position(c)) = rm.viewpoint else {
            panic!("{:?}", rm.viewpoint)
        };
        let want: Vec<f64> = v["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!((0..3).all(|a| (c[a] + set.origin[a] - want[a]).abs() < 1e-9));
    }
    // truth.ply is the mesh, in its frame.
    let t = read_ply(&dir.path().join("truth.ply")).unwrap();
    assert_eq!(t.faces, mesh.faces);
    assert!(t
        .points
        .iter()
        .zip(&mesh.vertices)
        .all(|(a, b)| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-7)));
    // No temporary file is left behind.
    assert!(std::fs::read_dir(dir.path()).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .starts_with('.')));
}

#[test]
fn same_seed_same_campaign_for_any_thread_count() {
    let mesh = icosphere(4, 1.0);
    let p = SimulateParams {
        views: 3,
        width: 64,
        height: 48,
        outliers: 0.05,
        resolution_spread: 0.2,
        seed: 5,
        ..Default::default()
    };
    let a = simulate(&mesh, &p, &NoProgress).unwrap();
    let b = parallel::with_threads(1, || simulate(&mesh, &p, &NoProgress).unwrap());
    let c = parallel::with_threads(3, || simulate(&mesh, &p, &NoProgress).unwrap());
    for (x, y) in a
        .scans
        .iter()
        .zip(b.scans.iter().chain(c.scans.iter()).take(3))
    {
        assert_eq!(x.points, y.points);
        assert_eq!(x.grid, y.grid);
        assert_eq!(x.registered_pose, y.registered_pose);
    }
    for (x, y) in a.scans.iter().zip(&c.scans) {
        assert_eq!(x.points, y.points);
    }
    let d = simulate(
        &mesh,
        &SimulateParams {
            seed: 6,
            ..p.clone()
        },
        &NoProgress,
    )
    .unwrap();
    assert_ne!(a.scans[1].points, d.scans[1].points);
}

#[test]
fn outliers_lie_on_their_rays_and_count_as_asked() {
    let mesh = icosphere(4, 1.0);
    let p = SimulateParams {
        outliers: 0.1,
        outlier_range: Some(0.3),
        ..exact(2)
    };
    let sim = simulate(&mesh, &p, &NoProgress).unwrap();
    let md = MeshDistance::new(&mesh).unwrap();
    for s in &sim.scans {
        let frac = s.stats.outliers as f64 / s.stats.samples as f64;
        assert!((frac - 0.1).abs() < 0.02, "{frac}");
        for (q, &o) in s.points.iter().zip(&s.is_outlier) {
            let d = md.distance(&s.camera.pose.apply_point(q.map(f64::from)));
            if o {
                assert!(d < 0.3 + 1e-6);
            } else {
                assert!(d < 1e-6);
            }
        }
        assert_eq!(
            s.is_outlier.iter().filter(|&&o| o).count(),
            s.stats.outliers
        );
    }
}

#[test]
fn grazing_dropout_and_discontinuity_mask() {
    // A square seen at 80 degrees from its normal: gone at max_angle 75, kept at 85.
    let square = MeshData {
        vertices: vec![
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
        ],
        faces: vec![[0, 1, 2], [0, 2, 3]],
        degenerate_faces: 0,
    };
    let a = 80f64.to_radians();
    let view = ViewSpec {
        position: [0.0, -3.0 * a.sin(), 3.0 * a.cos()],
        target: Some([0.0; 3]),
        up: Some([0.0, 0.0, 1.0]),
    };
    // A narrow field of view: every ray meets the square at 80 +- 3 degrees.
    let p = SimulateParams {
        layout: Layout::Given(vec![view]),
        fov: 5.0,
        ..exact(1)
    };
    let e = simulate(&square, &p, &NoProgress).unwrap_err();
    assert!(matches!(e, SimulateError::EmptyView { view: 0, .. }), "{e}");
    assert!(e.to_string().starts_with("view 0 at ["), "{e}");
    let kept = simulate(
        &square,
        &SimulateParams {
            max_angle: 85.0,
            ..p.clone()
        },
        &NoProgress,
    )
    .unwrap();
    assert!(kept.scans[0].stats.samples > 100);

    // A small square 0.5 in front of a big one, seen head on: its outline is masked on
    // both sides, one pixel each (two with width 2).
    let mut scene = square.clone();
    scene.vertices.extend([
        [-0.3, -0.3, 0.5],
        [0.3, -0.3, 0.5],
        [0.3, 0.3, 0.5],
        [-0.3, 0.3, 0.5],
    ]);
    scene.faces.extend([[4, 5, 6], [4, 6, 7]]);
    let front = ViewSpec {
        position: [0.0, 0.0, 4.0],
        target: Some([0.0; 3]),
        up: Some([0.0, 1.0, 0.0]),
    };
    let p = SimulateParams {
        layout: Layout::Given(vec![front]),
        width: 200,
        height: 200,
        ..exact(1)
    };
    let s1 = simulate(&scene, &p, &NoProgress).unwrap().scans.remove(0);
    let s2 = simulate(
        &scene,
        &SimulateParams {
            discontinuity_width: 2,
            ..p.clone()
        },
        &NoProgress,
    )
    .unwrap()
    .scans
    .remove(0);
    let s0 = simulate(
        &scene,
        &SimulateParams {
            discontinuity: 0.0,
            ..p.clone()
        },
        &NoProgress,
    )
    .unwrap()
    .scans
    .remove(0);
    assert_eq!(s0.stats.masked_discontinuity, 0);
    // The front square spans about 0.6 / (3.5 tan 20) * 100 = 47 pixels a side: its
    // outline, inside and out, is about 4 * 2 * 47 pixels.
    let m1 = s1.stats.masked_discontinuity;
    assert!((300..=450).contains(&m1), "{m1}");
    let m2 = s2.stats.masked_discontinuity;
    assert!(m2 > 2 * m1 - 40 && m2 < 2 * m1 + 60, "{m1} {m2}");
    // Every kept sample is on one of the two planes (no sample bridges the jump).
    for q in &s1.points {
        let w = s1.camera.pose.apply_point(q.map(f64::from));
        assert!(w[2].abs() < 1e-6 || (w[2] - 0.5).abs() < 1e-6);
    }
}

#[test]
fn scaled_mesh_is_scanned_and_written_scaled() {
    let mesh = icosphere(3, 1.0);
    let dir = tempfile::tempdir().unwrap();
    let sim = run(
        &mesh,
        &SimulateParams {
            scale: 2.0,
            ..exact(2)
        },
        dir.path(),
    );
    assert!((sim.diagonal - 2.0 * 2.0 * 3f64.sqrt()).abs() < 0.1);
    let t = read_ply(&dir.path().join("truth.ply")).unwrap();
    assert!(t
        .points
        .iter()
        .all(|p| ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 2.0).abs() < 1e-6));
    let md = MeshDistance::new(&MeshView::new(&t.points, &t.faces)).unwrap();
    for scan in loaded(&dir.path().join("scans.conf")) {
        assert!(scan.iter().all(|p| md.distance(p) < 2e-6));
    }
}
