//! Vertex colour blended from the samples with the weights of the geometry: two
//! overlapping scans of one plane, one red and one blue, noisier toward their borders.

use rangefuse::mesh::TriMesh;
use rangefuse::mls::vertex_colors::NO_COLOR;
use rangefuse::pipeline::{
    reconstruct, reconstruct_tiled, ColorSource, ReconstructParams, TileParams, WeightUse,
};
use rangefuse::scan::{Grid, RangeMap, ScanSet, Viewpoint};
use rangefuse::NoProgress;

const SPACING: f32 = 0.01;
const RED: [u8; 3] = [255, 0, 0];
const BLUE: [u8; 3] = [0, 0, 255];

/// A value in [-1, 1] from two integers (a fixed hash: the test needs no seed).
fn jitter(a: usize, b: usize) -> f32 {
    let mut x = (a as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (b as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    x ^= x >> 29;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 32;
    (x % 20_001) as f32 / 10_000.0 - 1.0
}

/// A grid scan of the plane z = 0 over `x0..x1` x `0..0.5`, coloured `color`, its
/// noise growing from 0.02 spacings inside to 0.6 spacings at its border (within 8
/// spacings of it), as a scanner's grazing border samples are.
fn scan(name: &str, x0: f32, x1: f32, color: Option<[u8; 3]>, salt: usize) -> RangeMap {
    let w = ((x1 - x0) / SPACING).round() as usize + 1;
    let h = (0.5 / SPACING).round() as usize + 1;
    let mut pts = Vec::new();
    let mut cells = Vec::new();
    for row in 0..h {
        for col in 0..w {
            let border = col.min(w - 1 - col).min(row).min(h - 1 - row) as f32;
            let amplitude = 0.02 + 0.58 * (1.0 - border / 8.0).max(0.0);
            cells.push(pts.len() as u32);
            let z = amplitude * SPACING * jitter(salt * 100_000 + row, col);
            pts.push([x0 + col as f32 * SPACING, row as f32 * SPACING, z]);
        }
    }
    let n = pts.len();
    let mut rm = RangeMap::from_points(name, pts);
    rm.grid = Some(Grid {
        width: w,
        height: h,
        cells,
    });
    rm.viewpoint = Some(Viewpoint::Direction([0.0, 0.0, 1.0]));
    if let Some(c) = color {
        rm.colors = vec![c; n];
    }
    rm
}

fn campaign(blue: Option<[u8; 3]>) -> ScanSet {
    let mut set = ScanSet {
        range_maps: vec![
            scan("red", 0.0, 0.6, Some(RED), 1),
            scan("blue", 0.4, 1.0, blue, 2),
        ],
        ..Default::default()
    };
    rangefuse::normals::estimate_all(&mut set, &Default::default(), &NoProgress);
    set
}

/// The share of blue, b / (r + b), averaged over the vertices away from the y borders
/// in bins of 0.02 along x from `x0`, one per bin.
fn blue_profile(m: &TriMesh, x0: f32, bins: usize) -> Vec<f64> {
    let mut sum = vec![0.0f64; bins];
    let mut count = vec![0usize; bins];
    for (v, c) in m.vertices.iter().zip(&m.colors) {
        if v[1] < 0.1 || v[1] > 0.4 || v[0] < x0 {
            continue;
        }
        let b = ((v[0] - x0) / 0.02) as usize;
        if b < bins {
            sum[b] += c[2] as f64 / (c[0] as f64 + c[2] as f64).max(1.0);
            count[b] += 1;
        }
    }
    assert!(count.iter().all(|&n| n > 0), "{count:?}");
    sum.iter().zip(&count).map(|(s, &n)| s / n as f64).collect()
}

/// The share of blue over the vertices with x in `x0..x1` away from the y borders.
fn blue_share(m: &TriMesh, x0: f32, x1: f32) -> f64 {
    let v: Vec<f64> = m
        .vertices
        .iter()
        .zip(&m.colors)
        .filter(|(v, _)| v[0] >= x0 && v[0] < x1 && v[1] > 0.1 && v[1] < 0.4)
        .map(|(_, c)| c[2] as f64 / (c[0] as f64 + c[2] as f64).max(1.0))
        .collect();
    assert!(!v.is_empty());
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn red_and_blue_scans_blend_by_their_weights() {
    let set = campaign(Some(BLUE));
    let (mesh, report) = reconstruct(&set, &ReconstructParams::default(), &NoProgress).unwrap();
    assert_eq!(mesh.colors.len(), mesh.vertices.len());
    let c = report
        .color
        .as_ref()
        .expect("the default colours a coloured campaign");
    assert_eq!(
        (c.source, c.range_maps, c.uncoloured_vertices),
        (ColorSource::Rgb, 2, 0)
    );
    // Where one scan alone reaches (beyond the other's border by more than the
    // kernel's reach of 3 h = 4.5 spacings), its colour, exactly.
    for (v, col) in mesh.vertices.iter().zip(&mesh.colors) {
        if v[0] < 0.35 {
            assert_eq!(*col, RED, "at {v:?}");
        } else if v[0] > 0.65 {
            assert_eq!(*col, BLUE, "at {v:?}");
        }
        assert_eq!(col[1], 0, "no green anywhere: {v:?} {col:?}");
    }
    // Across the overlap the share of blue rises monotonically.
    let profile = blue_profile(&mesh, 0.30, 20);
    println!("blue share from x = 0.30 by 0.02: {profile:.3?}");
    for w in profile.windows(2) {
        assert!(w[1] >= w[0] - 1e-9, "{profile:?}");
    }
    assert!(profile[0] < 0.01 && profile[19] > 0.99, "{profile:?}");
    // The weights decide it: within a few spacings of the red scan's border its
    // weight is near zero, so the blue scan's colour dominates there although both
    // scans have samples; unweighted, the two count alike.
    let weighted = blue_share(&mesh, 0.57, 0.59);
    let (plain, _) = reconstruct(
        &set,
        &ReconstructParams {
            weights: WeightUse::None,
            ..Default::default()
        },
        &NoProgress,
    )
    .unwrap();
    let unweighted = blue_share(&plain, 0.57, 0.59);
    let middle = blue_share(&mesh, 0.49, 0.51);
    println!("blue share at x 0.57-0.59: weighted {weighted:.3}, unweighted {unweighted:.3}; middle {middle:.3}");
    // Measured: weighted 0.796, unweighted 0.507.
    assert!(weighted > 0.75, "{weighted}");
    assert!((unweighted - 0.5).abs() < 0.05, "{unweighted}");
    assert!((middle - 0.5).abs() < 0.1, "{middle}");
    // The same colours on any number of threads.
    let (one, _) = rangefuse::parallel::with_threads(1, || {
        reconstruct(&set, &ReconstructParams::default(), &NoProgress).unwrap()
    });
    assert_eq!(one.colors, mesh.colors);
}

#[test]
fn a_scan_without_colour_leaves_its_own_part_grey() {
    let set = campaign(None);
    let (mesh, report) = reconstruct(&set, &ReconstructParams::default(), &NoProgress).unwrap();
    let c = report.color.unwrap();
    assert_eq!(c.range_maps, 1);
    let grey = mesh.colors.iter().filter(|&&c| c == NO_COLOR).count();
    assert_eq!(grey, c.uncoloured_vertices);
    assert!(
        grey > mesh.vertices.len() / 4,
        "{grey} of {}",
        mesh.vertices.len()
    );
    for (v, col) in mesh.vertices.iter().zip(&mesh.colors) {
        if v[0] < 0.55 {
            // The red scan alone is coloured: where it reaches, it is red.
            assert_eq!(*col, RED, "at {v:?}");
        }
        if v[0] > 0.65 {
            assert_eq!(*col, NO_COLOR, "at {v:?}");
        }
    }
}

#[test]
fn colour_sources_by_choice() {
    let mut set = campaign(Some(BLUE));
    // An intensity rising along x on both scans, as grey.
    for rm in &mut set.range_maps {
        let i: Vec<f32> = rm.points.iter().map(|p| 1000.0 * p[0]).collect();
        rm.attributes.push(("intensity".into(), i));
    }
    let with = |color| ReconstructParams {
        color,
        ..Default::default()
    };
    let (mesh, report) = reconstruct(&set, &with(ColorSource::Intensity), &NoProgress).unwrap();
    let c = report.color.unwrap();
    assert_eq!(c.source, ColorSource::Intensity);
    let (lo, hi) = c.intensity_range.unwrap();
    // Each end column holds 0.8 % of the samples, more than the 0.5 % the stretch
    // leaves out at each end: the range is the whole one.
    assert_eq!((lo, hi), (0.0, 1000.0));
    for (v, col) in mesh.vertices.iter().zip(&mesh.colors) {
        assert!(col[0] == col[1] && col[1] == col[2], "grey: {col:?}");
        if v[0] > 0.1 && v[0] < 0.9 {
            let expected = (1000.0 * v[0] - lo) / (hi - lo) * 255.0;
            assert!(
                (col[0] as f32 - expected).abs() < 6.0,
                "{v:?} {col:?} {expected}"
            );
        }
    }
    let (mesh, report) = reconstruct(&set, &with(ColorSource::None), &NoProgress).unwrap();
    assert!(mesh.colors.is_empty() && report.color.is_none());
    // Asked for what no range map has: one error naming the option, before any work.
    let bare = ScanSet {
        range_maps: set
            .range_maps
            .iter()
            .map(|rm| RangeMap {
                colors: Vec::new(),
                attributes: Vec::new(),
                ..rm.clone()
            })
            .collect(),
        ..Default::default()
    };
    for (source, says) in [
        (ColorSource::Rgb, "color=rgb: no range map has colour"),
        (
            ColorSource::Intensity,
            "color=intensity: no range map has an intensity",
        ),
    ] {
        let e = reconstruct(&bare, &with(source), &NoProgress)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(says), "{e}");
    }
    let (mesh, report) = reconstruct(&bare, &ReconstructParams::default(), &NoProgress).unwrap();
    assert!(mesh.colors.is_empty() && report.color.is_none());
}

/// The tiled path in memory colours the vertices as the in-core path does, bit for bit,
/// for every source, with a scan without colour among the coloured ones (grey vertices
/// on seams and off them), and reports the same figures.
#[test]
fn tiled_colours_are_the_in_core_colours() {
    let mut set = campaign(None);
    for rm in &mut set.range_maps {
        let i: Vec<f32> = rm.points.iter().map(|p| 1000.0 * p[1]).collect();
        rm.attributes.push(("intensity".into(), i));
    }
    let tiles = TileParams {
        memory_limit: 1 << 30,
        tile_bricks: Some(1),
    };
    for color in [
        ColorSource::Auto,
        ColorSource::Rgb,
        ColorSource::Intensity,
        ColorSource::None,
    ] {
        let params = ReconstructParams {
            color,
            ..Default::default()
        };
        let (a, ra) = reconstruct(&set, &params, &NoProgress).unwrap();
        let (b, rb) = reconstruct_tiled(&set, &params, &tiles, &NoProgress).unwrap();
        assert!(rb.tiles_with_faces >= 8, "{}", rb.tiles_with_faces);
        assert_eq!(rb.merge.mismatched, 0);
        assert_eq!(a.vertices, b.vertices, "{color:?}");
        assert_eq!(a.colors, b.colors, "{color:?}");
        assert_eq!(ra.color, rb.color, "{color:?}");
        if color == ColorSource::None {
            assert!(b.colors.is_empty());
        } else {
            assert_eq!(b.colors.len(), b.vertices.len());
        }
        if matches!(color, ColorSource::Auto | ColorSource::Rgb) {
            // The blue scan has none: its own part is grey, in several tiles.
            let grey = rb.color.as_ref().unwrap().uncoloured_vertices;
            assert!(grey > 100, "{grey}");
            assert_eq!(grey, b.colors.iter().filter(|&&c| c == NO_COLOR).count());
        }
    }
}
