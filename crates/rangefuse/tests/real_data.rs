//! Tests on the real Stanford scans: alignment convention, sample counts, stray header
//! lines, missing files, normal orientation.

mod common;

use rangefuse::io::ply::{read_ply, Header};
use rangefuse::io::read_conf;
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::scan::Transform;
use rangefuse::spatial::KdTree;
use rangefuse::{load, LoadError, LoadOptions, NoProgress};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Median distance from `points` (world) to the nearest vertex of the reference.
fn median_to_reference(tree: &KdTree, points: impl Iterator<Item = [f64; 3]>) -> f64 {
    median(
        points
            .map(|p| {
                let q = [p[0] as f32, p[1] as f32, p[2] as f32];
                (tree.nearest(&q, 1)[0].dist2 as f64).sqrt()
            })
            .collect(),
    )
}

#[test]
fn conf_convention_matches_reference_reconstruction() {
    let zipper = common::zipper();
    let conf = common::demo_conf();
    let reference = read_ply(&zipper).unwrap();
    let ref_pts: Vec<[f32; 3]> = reference
        .points
        .iter()
        .map(|p| p.map(|v| v as f32))
        .collect();
    let tree = KdTree::new(&ref_pts);

    let set = load(
        std::slice::from_ref(&conf),
        &LoadOptions::default(),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(set.origin, [0.0; 3]);
    let mut all = Vec::new();
    for rm in &set.range_maps {
        let d = median_to_reference(&tree, rm.points.iter().map(|p| set.to_world(*p)));
        println!(
            "{:>10}: median distance to bun_zipper.ply = {:.3} mm",
            rm.name,
            d * 1000.0
        );
        assert!(
            d < 1e-3,
            "{} is {:.3} mm off the reference",
            rm.name,
            d * 1000.0
        );
        all.push(d);
    }
    let overall = median(all);
    println!(
        "overall median distance (conf convention R(q)^T p + t): {:.3} mm",
        overall * 1000.0
    );
    assert!(overall < 0.7e-3);

    // The obvious reading, R(q) p + t, is far off for every scan that is rotated.
    let text = std::fs::read_to_string(&conf).unwrap();
    let align = read_conf(&conf).unwrap();
    let mut worst_obvious: f64 = 0.0;
    for (scan, line) in align
        .scans
        .iter()
        .zip(text.lines().filter(|l| l.starts_with("bmesh")))
    {
        let v: Vec<f64> = line
            .split_whitespace()
            .skip(2)
            .map(|w| w.parse().unwrap())
            .collect();
        let q = [v[3], v[4], v[5], v[6]];
        // R(q)^T = R(q) for rotations of (almost) 0 or 180 degrees: both readings agree.
        if q[3].abs() > 0.999 || q[3].abs() < 0.05 {
            continue;
        }
        let obvious = Transform::from_rotation_translation(
            Transform::quaternion_matrix(q),
            [v[0], v[1], v[2]],
        );
        let raw = read_ply(&scan.path).unwrap();
        let d = median_to_reference(&tree, raw.points.iter().map(|p| obvious.apply_point(*p)));
        println!(
            "{:>10}: with R(q) p + t instead: {:.1} mm",
            scan.path.file_name().unwrap().to_string_lossy(),
            d * 1000.0
        );
        worst_obvious = worst_obvious.max(d);
        assert!(d > 5e-3, "the obvious convention should be far off");
    }
    assert!(worst_obvious > 10e-3);
}

#[test]
fn demo_sample_counts_match_the_ply_headers() {
    let conf = common::demo_conf();
    let set = load(
        std::slice::from_ref(&conf),
        &LoadOptions::default(),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(set.range_maps.len(), 10);
    assert_eq!(set.num_samples(), 362_272);
    for rm in &set.range_maps {
        let bytes = std::fs::read(rm.path.as_ref().unwrap()).unwrap();
        let h = Header::parse(&bytes, rm.path.as_ref().unwrap()).unwrap();
        let announced = h
            .elements
            .iter()
            .find(|e| e.name == "vertex")
            .unwrap()
            .count as usize;
        assert_eq!(rm.len(), announced, "{}", rm.name);
        let g = rm.grid.as_ref().expect("Stanford scans have a range grid");
        assert_eq!((g.width, g.height), (512, 400));
        assert_eq!(g.valid_cells(), rm.len());
        assert_eq!(rm.dropped_nonfinite, 0);
    }
    let b = set.world_bounds().unwrap();
    // The aligned bunny is about 15 x 15 x 12 cm.
    let e = b.extent();
    assert!(
        e[0] > 0.14 && e[0] < 0.2 && e[1] > 0.14 && e[1] < 0.2 && e[2] > 0.1 && e[2] < 0.16,
        "{e:?}"
    );
    assert!(set.warnings.is_empty(), "{:?}", set.warnings);
}

#[test]
fn grid_normals_of_real_scans_face_outward() {
    // The reference mesh's faces are consistently oriented outward; the grid normals,
    // oriented toward each scan's scanner, must agree with them.
    let zipper = common::zipper();
    let reference = read_ply(&zipper).unwrap();
    let ref_pts: Vec<[f32; 3]> = reference
        .points
        .iter()
        .map(|p| p.map(|v| v as f32))
        .collect();
    let ref_normals = rangefuse::normals::faces::face_normals(&ref_pts, &reference.faces);
    let tree = KdTree::new(&ref_pts);
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    for rm in &set.range_maps {
        assert_eq!(rm.normal_source, rangefuse::NormalSource::Grid);
        let dots: Vec<f64> = rm
            .points
            .iter()
            .zip(&rm.normals)
            .step_by(7)
            .map(|(p, n)| {
                let r = ref_normals[tree.nearest(p, 1)[0].index as usize];
                (n[0] * r[0] + n[1] * r[1] + n[2] * r[2]) as f64
            })
            .collect();
        let agree = dots.iter().filter(|d| **d > 0.0).count() as f64 / dots.len() as f64;
        let med = median(dots);
        println!(
            "{:>10}: median cos to reference normal {med:.3}, {:.1}% agree in sign",
            rm.name,
            agree * 100.0
        );
        assert!(med > 0.9, "{}: median cos {med}", rm.name);
        assert!(agree > 0.95, "{}: {agree}", rm.name);
    }
}

#[test]
fn happy_buddha_five_scans_with_stray_header_lines() {
    let dir = common::data("happy");
    let set = load(
        &[dir.join("happy5.conf")],
        &LoadOptions::default(),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(set.range_maps.len(), 5);
    let names: Vec<&str> = set.range_maps.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "happyStandRight_0",
            "happyStandRight_24",
            "happyStandRight_48",
            "happyStandRight_312",
            "happyStandRight_336"
        ]
    );
    let counts: Vec<usize> = set.range_maps.iter().map(|r| r.len()).collect();
    assert_eq!(counts, [78056, 75582, 69158, 76166, 79087]);
    // The two files with `bye` lines in their headers load, with one warning each.
    let bye: Vec<&String> = set
        .warnings
        .iter()
        .filter(|w| w.contains("'bye'"))
        .collect();
    assert_eq!(bye.len(), 2, "{:?}", set.warnings);
    assert!(bye.iter().any(|w| w.contains("happyStandRight_0.ply")));
    assert!(bye.iter().any(|w| w.contains("happyStandRight_48.ply")));
    assert!(set.range_maps[0]
        .grid
        .as_ref()
        .is_some_and(|g| g.width == 371 && g.height == 660));
}

#[test]
fn full_happy_conf_names_its_first_missing_scan() {
    let dir = common::data("happy");
    let conf = dir.join("happyStandRight.conf");
    let e = load(
        std::slice::from_ref(&conf),
        &LoadOptions::default(),
        &NoProgress,
    )
    .unwrap_err();
    match &e {
        LoadError::MissingFile {
            list,
            line,
            missing,
        } => {
            assert_eq!(list, &conf);
            assert_eq!(*line, 6);
            assert!(missing.ends_with("happyStandRight_72.ply"));
        }
        other => panic!("{other}"),
    }
    let msg = e.to_string();
    println!("{msg}");
    assert!(!msg.contains('\n'));
    assert!(
        msg.contains("happyStandRight.conf: line 6: ")
            && msg.contains("happyStandRight_72.ply does not exist"),
        "{msg}"
    );
}
