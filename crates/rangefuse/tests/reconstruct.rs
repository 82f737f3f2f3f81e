//! Reconstruction on analytic surfaces and on the paper's two-plane experiments.

use rangefuse::mesh::TriMesh;
use rangefuse::metrics::{check_mesh, MeshView};
use rangefuse::mls::OperatorKind;
use rangefuse::pipeline::{reconstruct, ReconstructParams, WeightUse};
use rangefuse::scan::{Grid, RangeMap, ScanSet, Viewpoint};
use rangefuse::NoProgress;

/// Edge use counts: (boundary edges, non-manifold edges, Euler characteristic).
fn topology(m: &TriMesh) -> (usize, usize, i64) {
    let mut edges: Vec<(u32, u32)> = m
        .faces
        .iter()
        .flat_map(|f| (0..3).map(move |k| (f[k].min(f[(k + 1) % 3]), f[k].max(f[(k + 1) % 3]))))
        .collect();
    edges.sort_unstable();
    let (mut boundary, mut nonmanifold, mut unique) = (0, 0, 0);
    let mut i = 0;
    while i < edges.len() {
        let mut j = i;
        while j < edges.len() && edges[j] == edges[i] {
            j += 1;
        }
        unique += 1;
        match j - i {
            1 => boundary += 1,
            2 => {}
            _ => nonmanifold += 1,
        }
        i = j;
    }
    (
        boundary,
        nonmanifold,
        m.vertices.len() as i64 - unique as i64 + m.faces.len() as i64,
    )
}

/// True when every vertex has one fan and every edge one or two triangles.
fn manifold(m: &TriMesh) -> bool {
    check_mesh(&MeshView::new(&m.vertices, &m.faces))
        .unwrap()
        .is_manifold()
}

/// A grid range map of a sphere of radius `r` seen from direction `dir` (orthographic).
fn sphere_view(r: f32, n: usize, dir: [f32; 3]) -> RangeMap {
    let l = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
    let d = dir.map(|v| v / l);
    // An orthonormal frame (u, v, d).
    let a = if d[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let cross = |a: [f32; 3], b: [f32; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let mut u = cross(a, d);
    let ul = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    u = u.map(|x| x / ul);
    let v = cross(d, u);
    let mut pts = Vec::new();
    let mut cells = vec![Grid::HOLE; n * n];
    for row in 0..n {
        for col in 0..n {
            let x = (col as f32 + 0.5) / n as f32 * 2.0 - 1.0;
            let y = 1.0 - (row as f32 + 0.5) / n as f32 * 2.0;
            let h2 = 1.0 - x * x - y * y;
            if h2 <= 0.02 {
                continue;
            }
            let z = h2.sqrt();
            cells[row * n + col] = pts.len() as u32;
            pts.push([0, 1, 2].map(|k| r * (x * u[k] + y * v[k] + z * d[k])));
        }
    }
    let mut rm = RangeMap::from_points("view", pts);
    rm.grid = Some(Grid {
        width: n,
        height: n,
        cells,
    });
    rm.viewpoint = Some(Viewpoint::Direction(d.map(f64::from)));
    rm
}

fn with_normals(mut set: ScanSet) -> ScanSet {
    rangefuse::normals::estimate_all(&mut set, &Default::default(), &NoProgress);
    set
}

#[test]
fn sphere_from_six_views_is_closed_and_accurate() {
    let r = 1.0f32;
    let views = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let set = with_normals(ScanSet {
        range_maps: views.iter().map(|d| sphere_view(r, 90, *d)).collect(),
        ..Default::default()
    });
    for op in [OperatorKind::Surfel, OperatorKind::Imls] {
        let p = ReconstructParams {
            operator: op,
            ..Default::default()
        };
        let (mesh, rep) = reconstruct(&set, &p, &NoProgress).unwrap();
        let worst = mesh
            .vertices
            .iter()
            .map(|v| ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() - r).abs())
            .fold(0.0f32, f32::max);
        let (boundary, nonmanifold, euler) = topology(&mesh);
        println!(
            "{op:?}: {} vertices, {} faces, spacing {:.4}, max |r - 1| = {worst:.5}, boundary {boundary}, non-manifold {nonmanifold}, euler {euler}",
            mesh.vertices.len(),
            mesh.faces.len(),
            rep.spacing
        );
        assert!(worst < 0.01 * r, "{op:?}: max error {worst}");
        assert_eq!((boundary, nonmanifold, euler), (0, 0, 2), "{op:?}");
        assert!(manifold(&mesh), "{op:?}");
        assert!(mesh.quality.iter().all(|q| *q > 0.0 && q.is_finite()));
        for (v, n) in mesh.vertices.iter().zip(&mesh.normals) {
            assert!(
                v[0] * n[0] + v[1] * n[1] + v[2] * n[2] > 0.9,
                "outward unit normals"
            );
        }
    }
}

#[test]
fn plane_is_flat_and_open() {
    // A tilted plane patch z = 0.2 x + 0.1 y as one grid scan.
    let n = 60;
    let s = 0.01f32;
    let mut pts = Vec::new();
    let mut cells = Vec::new();
    for row in 0..n {
        for col in 0..n {
            let (x, y) = (col as f32 * s, row as f32 * s);
            cells.push(pts.len() as u32);
            pts.push([x, y, 0.2 * x + 0.1 * y]);
        }
    }
    let mut rm = RangeMap::from_points("plane", pts);
    rm.grid = Some(Grid {
        width: n,
        height: n,
        cells,
    });
    rm.viewpoint = Some(Viewpoint::Direction([0.0, 0.0, 1.0]));
    let set = with_normals(ScanSet {
        range_maps: vec![rm],
        ..Default::default()
    });
    let (mesh, _) = reconstruct(&set, &ReconstructParams::default(), &NoProgress).unwrap();
    let norm = (1.0f32 + 0.04 + 0.01).sqrt();
    let worst = mesh
        .vertices
        .iter()
        .map(|v| ((v[2] - 0.2 * v[0] - 0.1 * v[1]) / norm).abs())
        .fold(0.0f32, f32::max);
    let (boundary, nonmanifold, _) = topology(&mesh);
    println!(
        "plane: {} faces, max distance {worst:.6}, boundary edges {boundary}",
        mesh.faces.len()
    );
    assert!(worst < 0.01 * 0.3, "{worst}");
    assert!(boundary > 0 && nonmanifold == 0 && manifold(&mesh));
    assert!(mesh.faces.len() > 2 * 50 * 50);
    // Unweighted too.
    let p = ReconstructParams {
        weights: WeightUse::None,
        ..Default::default()
    };
    assert!(reconstruct(&set, &p, &NoProgress).is_ok());
}

/// A flat grid range map at height `z` over `x0..x1` x `0..0.5` with spacing `s`.
fn sheet(name: &str, x0: f32, x1: f32, z: f32, s: f32) -> RangeMap {
    let (w, h) = (
        ((x1 - x0) / s).round() as usize + 1,
        (0.5 / s).round() as usize + 1,
    );
    let mut pts = Vec::new();
    let mut cells = Vec::new();
    for row in 0..h {
        for col in 0..w {
            cells.push(pts.len() as u32);
            pts.push([x0 + col as f32 * s, row as f32 * s, z]);
        }
    }
    let mut rm = RangeMap::from_points(name, pts);
    rm.grid = Some(Grid {
        width: w,
        height: h,
        cells,
    });
    rm.viewpoint = Some(Viewpoint::Direction([0.0, 0.0, 1.0]));
    rm
}

/// Height profile z(x) of the mesh along the line y = `y`, averaged in bins of `step`.
fn profile(m: &TriMesh, y: f32, x0: f32, x1: f32, step: f32) -> Vec<(f32, f32)> {
    let nb = ((x1 - x0) / step) as usize;
    let mut sum = vec![(0.0f64, 0usize); nb];
    for f in &m.faces {
        for k in 0..3 {
            let (a, b) = (
                m.vertices[f[k] as usize],
                m.vertices[f[(k + 1) % 3] as usize],
            );
            if (a[1] - y) * (b[1] - y) < 0.0 {
                let t = (y - a[1]) / (b[1] - a[1]);
                let x = a[0] + t * (b[0] - a[0]);
                let z = a[2] + t * (b[2] - a[2]);
                let i = ((x - x0) / step).floor();
                if i >= 0.0 && (i as usize) < nb {
                    sum[i as usize].0 += z as f64;
                    sum[i as usize].1 += 1;
                }
            }
        }
    }
    sum.iter()
        .enumerate()
        .filter(|(_, s)| s.1 > 0)
        .map(|(i, s)| (x0 + (i as f32 + 0.5) * step, (s.0 / s.1 as f64) as f32))
        .collect()
}

/// Largest |z(x + w) - z(x)| over the profile, and whether it is monotone (within `tol`).
fn steepest(p: &[(f32, f32)], w: f32, tol: f32) -> (f32, bool) {
    let mut worst: f32 = 0.0;
    for (i, a) in p.iter().enumerate() {
        for b in &p[i + 1..] {
            if b.0 - a.0 > w + 1e-6 {
                break;
            }
            worst = worst.max((b.1 - a.1).abs());
        }
    }
    let monotone = p.windows(2).all(|w| w[1].1 >= w[0].1 - tol);
    (worst, monotone)
}

fn z_at(p: &[(f32, f32)], x: f32) -> f32 {
    p.iter()
        .min_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()))
        .unwrap()
        .1
}

/// Paper section 6, Figures 4 to 7: two parallel planes shifted by delta in z,
/// overlapping over x in [0.6, 1.0]; case A with the right plane 1/3 denser, case B
/// with equal densities. Weighted, the merged profile has no step and (case A) does not
/// lean toward the denser plane.
#[test]
fn two_shifted_planes_merge_smoothly_with_weights() {
    let s = 0.01f32;
    let delta = 0.01f32;
    for (case, sb) in [
        ("A (right plane 1/3 denser)", s / (4.0f32 / 3.0).sqrt()),
        ("B (equal density)", s),
    ] {
        let set = with_normals(ScanSet {
            range_maps: vec![
                sheet("left", 0.0, 1.0, 0.0, s),
                sheet("right", 0.6, 1.6, delta, sb),
            ],
            ..Default::default()
        });
        let mut results = Vec::new();
        for (label, weights) in [
            ("none", WeightUse::None),
            ("geodesic", WeightUse::Geodesic),
            ("all", WeightUse::All),
        ] {
            let p = ReconstructParams {
                weights,
                ..Default::default()
            };
            let (mesh, rep) = reconstruct(&set, &p, &NoProgress).unwrap();
            let prof = profile(&mesh, 0.25, 0.2, 1.4, s / 2.0);
            let (step, monotone) = steepest(&prof, rep.h as f32, 0.02 * delta);
            let mid = z_at(&prof, 0.8);
            println!(
                "case {case}, weights {label}: steepest change over h = {:.3} delta, monotone {monotone}, z(0.8) = {:.3} delta",
                step / delta,
                mid / delta
            );
            results.push((label, step, monotone, mid));
        }
        let none = results[0];
        let all = results[2];
        assert!(
            all.1 <= 0.5 * none.1,
            "case {case}: weighted step {} vs unweighted {}",
            all.1,
            none.1
        );
        assert!(all.2, "case {case}: weighted profile not monotone");
        assert!(
            (all.3 - delta / 2.0).abs() <= delta / 10.0,
            "case {case}: weighted middle {} delta",
            all.3 / delta
        );
        if sb < s {
            assert!(
                none.3 > delta / 2.0,
                "case A: the unweighted surface leans toward the denser plane"
            );
        }
    }
}

/// Issue 5, synthetic acceptance: two overlapping planes shifted by delta. The
/// misalignment measure is high in the overlap and low away from it; with the default
/// weights in both runs, the adaptive support flattens the transition between the
/// sheets (largest height change over any x-window of width h).
#[test]
fn adaptive_support_flattens_the_step_between_shifted_planes() {
    use rangefuse::pipeline::AdaptiveSupport;
    use rangefuse::weights::{misalignment, MisalignParams};
    let s = 0.01f32;
    let delta = 0.01f32;
    let set = with_normals(ScanSet {
        range_maps: vec![
            sheet("left", 0.0, 1.0, 0.0, s),
            sheet("right", 0.6, 1.6, delta, s),
        ],
        ..Default::default()
    });
    let m = misalignment(&set, s as f64, &MisalignParams::default(), &NoProgress).unwrap();
    let (mut inside, mut outside) = (Vec::new(), Vec::new());
    for (rm, vals) in set.range_maps.iter().zip(&m.values) {
        assert_eq!(vals.len(), rm.len());
        for (p, v) in rm.points.iter().zip(vals) {
            assert!(v.is_finite() && *v >= 0.0);
            if (0.65..=0.95).contains(&p[0]) {
                inside.push(*v);
            } else if p[0] < 0.45 || p[0] > 1.15 {
                outside.push(*v);
            }
        }
    }
    let mean = |v: &[f32]| v.iter().map(|x| *x as f64).sum::<f64>() / v.len() as f64;
    let (mi, mo) = (mean(&inside), mean(&outside));
    println!(
        "misalignment: overlap mean {:.4} delta, away mean {:.2e} delta ({} measured, {} spread, {} leaf, {} nearest, {:.3} s)",
        mi / delta as f64,
        mo / delta as f64,
        m.measured,
        m.spread,
        m.from_leaf,
        m.from_nearest,
        m.seconds
    );
    assert!(mi >= 5.0 * mo, "overlap {mi} vs away {mo}");
    assert!(mi > 0.2 * delta as f64, "overlap measure {mi} too small");

    let mut out = Vec::new();
    // Noise-free sheets: the measure is exactly about delta/2 in the overlap and 0 away,
    // so a larger kappa than the default (chosen on noisy real scans) is safe here.
    let wide = AdaptiveSupport {
        kappa: 12.0,
        max_factor: 3.0,
        ..Default::default()
    };
    for adaptive in [None, Some(wide)] {
        let p = ReconstructParams {
            adaptive: adaptive.clone(),
            ..Default::default()
        };
        let (mesh, rep) = reconstruct(&set, &p, &NoProgress).unwrap();
        let prof = profile(&mesh, 0.25, 0.2, 1.4, s / 2.0);
        let (step, monotone) = steepest(&prof, rep.h as f32, 0.02 * delta);
        println!(
            "{}: steepest change over h = {:.3} delta, monotone {monotone}, z(0.8) = {:.3} delta, h_max {:.2} h, {} samples widened",
            if adaptive.is_some() { "adaptive" } else { "fixed" },
            step / delta,
            z_at(&prof, 0.8) / delta,
            rep.h_max / rep.h,
            rep.widened
        );
        assert!(mesh.vertices.iter().flatten().all(|v| v.is_finite()));
        out.push(step);
    }
    let (fixed, adaptive) = (out[0], out[1]);
    assert!(
        adaptive <= 0.7 * fixed,
        "adaptive {adaptive} not 30% below fixed {fixed}"
    );
    assert!(
        adaptive <= delta / 5.0,
        "adaptive step {} delta",
        adaptive / delta
    );
}
