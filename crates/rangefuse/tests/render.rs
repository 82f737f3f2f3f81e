//! The renderer on a known sphere: pixel statistics against the analytic picture.

use rangefuse::parallel::with_threads;
use rangefuse::render::{
    cameras, decode_png, render, write_png, Image, Legend, Ramp, RenderError, RenderParams, Scene,
    Shading, View,
};
use rangefuse::scan::Aabb;
use rangefuse::shapes::icosphere;

const WHITE: [u8; 3] = [255, 255, 255];

fn luminance(c: [u8; 3]) -> f64 {
    0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64
}

fn unit_bounds() -> Aabb {
    Aabb {
        min: [-1.0; 3],
        max: [1.0; 3],
    }
}

/// `n` points evenly on the unit sphere (Fibonacci lattice) and their normals.
fn sphere_points(n: usize) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let pts: Vec<[f32; 3]> = (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - y * y).sqrt();
            let a = golden * i as f64;
            [(r * a.cos()) as f32, y as f32, (r * a.sin()) as f32]
        })
        .collect();
    (pts.clone(), pts)
}

/// Pixels of `img` within `[x0, x1) x [y0, y1)` that are not white.
fn inked(img: &Image, x0: usize, x1: usize, y0: usize, y1: usize) -> usize {
    (y0..y1)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get(x, y) != Some(WHITE))
        .count()
}

#[test]
fn mesh_sphere_covers_the_analytic_disc_and_darkens_towards_the_limb() {
    let s = icosphere(5, 1.0);
    let params = RenderParams {
        width: 256,
        height: 256,
        light: [0.0, 0.0, 1.0],
        margin: 0.1,
        ..Default::default()
    };
    let scene = Scene {
        positions: &s.vertices,
        normals: None,
        faces: &s.faces,
        values: None,
        colors: None,
    };
    let img = render(&scene, &params).unwrap();
    let (cam, _) = cameras(&params, &unit_bounds(), None).unwrap()[0];
    let r_px = cam.scale;
    let disc = std::f64::consts::PI * r_px * r_px / (256.0 * 256.0);
    let cov = img.coverage(WHITE);
    assert!(
        (cov / disc - 1.0).abs() < 0.02,
        "coverage {cov} vs disc {disc}"
    );
    // Headlight: brightness falls monotonically from the centre to the limb (cosine).
    let cy = 128;
    let lum: Vec<f64> = (128..128 + r_px as usize - 2)
        .map(|x| luminance(img.get(x, cy).unwrap()))
        .collect();
    for w in lum.windows(2) {
        assert!(w[1] <= w[0] + 1.0, "not monotone: {lum:?}");
    }
    assert!(lum[0] > 195.0 && lum[lum.len() - 1] < 120.0, "{lum:?}");
    // Lambert: at 60 degrees from the centre the brightness is ambient + 0.8 cos 60.
    let x60 = 128 + (r_px * 60f64.to_radians().sin()) as usize;
    let want = luminance([205, 205, 200]) * (0.2 + 0.8 * 0.5);
    let got = luminance(img.get(x60, cy).unwrap());
    assert!((got - want).abs() < 6.0, "{got} vs {want}");
    // Corners stay background.
    assert_eq!(img.get(2, 2), Some(WHITE));
}

#[test]
fn flat_shading_shows_facets() {
    let s = icosphere(2, 1.0);
    let mk = |shading| {
        let params = RenderParams {
            width: 128,
            height: 128,
            shading,
            supersample: 1,
            ..Default::default()
        };
        let scene = Scene {
            positions: &s.vertices,
            normals: None,
            faces: &s.faces,
            values: None,
            colors: None,
        };
        render(&scene, &params).unwrap()
    };
    let (flat, smooth) = (mk(Shading::Flat), mk(Shading::Smooth));
    let distinct = |img: &Image| {
        let mut v: Vec<[u8; 3]> = img.pixels.iter().copied().filter(|p| *p != WHITE).collect();
        v.sort();
        v.dedup();
        v.len()
    };
    // 320 facets, about half visible: a flat picture has few distinct shades.
    assert!(distinct(&flat) <= 200, "{}", distinct(&flat));
    assert!(distinct(&smooth) > 2 * distinct(&flat));
}

#[test]
fn coloured_points_show_the_attribute_and_a_legend() {
    let (pts, nrm) = sphere_points(100_000);
    let values: Vec<f32> = pts.iter().map(|p| p[1]).collect();
    let params = RenderParams {
        width: 320,
        height: 256,
        range: Some((-1.0, 1.0)),
        title: "height".into(),
        value_shading: 0.0,
        ..Default::default()
    };
    let scene = Scene {
        positions: &pts,
        normals: Some(&nrm),
        faces: &[],
        values: Some(&values),
        colors: None,
    };
    let img = render(&scene, &params).unwrap();
    let legend = Legend {
        title: "height".into(),
        lo: -1.0,
        hi: 1.0,
        ramp: Ramp::Viridis,
    };
    let lw = legend.width(1).min(320 / 3);
    let (cam, _) = cameras(&params, &unit_bounds(), Some(&legend)).unwrap()[0];
    let area = inked(&img, 0, 320 - lw, 0, 256) as f64;
    let r = cam.scale;
    let disc = std::f64::consts::PI * r * r;
    // Splats reach a little beyond the limb.
    assert!(area > disc && area < disc * 1.06, "{area} vs {disc}");
    // Top of the sphere at the top of the ramp, bottom at the bottom (flat colours).
    let (cx, cy) = (cam.width / 2, cam.height / 2);
    let top = img.get(cx, cy - (0.9 * r) as usize).unwrap();
    let bottom = img.get(cx, cy + (0.9 * r) as usize).unwrap();
    let dist = |a: [u8; 3], b: [u8; 3]| {
        (0..3)
            .map(|k| (a[k] as i32 - b[k] as i32).abs())
            .max()
            .unwrap()
    };
    assert!(dist(top, Ramp::Viridis.color(0.95)) <= 12, "{top:?}");
    assert!(dist(bottom, Ramp::Viridis.color(0.05)) <= 12, "{bottom:?}");
    // The legend: a bar of the ramp from the bottom (low) to the top (high), with labels.
    let legend_ink = inked(&img, 320 - lw, 320, 0, 256);
    assert!(legend_ink > 2000, "{legend_ink}");
    let bar_x = 320 - lw + 7 + 5;
    let low = img.get(bar_x, 256 - 4 - 4).unwrap();
    assert!(dist(low, Ramp::Viridis.color(0.0)) <= 3, "{low:?}");
    let lum_bar: Vec<f64> = (40..248)
        .map(|y| luminance(img.get(bar_x, y).unwrap()))
        .collect();
    assert!(
        lum_bar.windows(2).all(|w| w[1] <= w[0] + 0.5),
        "bar not monotone"
    );
}

#[test]
fn pictures_are_the_same_for_any_thread_count() {
    let s = icosphere(4, 1.0);
    let values: Vec<f32> = s.vertices.iter().map(|v| v[0] as f32).collect();
    let params = RenderParams {
        width: 300,
        height: 200,
        views: View::grid(4, View::Front),
        ..Default::default()
    };
    let scene = Scene {
        positions: &s.vertices,
        normals: None,
        faces: &s.faces,
        values: Some(&values),
        colors: None,
    };
    let one = with_threads(1, || render(&scene, &params).unwrap());
    let two = with_threads(2, || render(&scene, &params).unwrap());
    let three = with_threads(3, || render(&scene, &params).unwrap());
    assert_eq!(one, two);
    assert_eq!(one, three);
    let (pts, nrm) = sphere_points(50_000);
    let pscene = Scene {
        positions: &pts,
        normals: Some(&nrm),
        faces: &[],
        values: None,
        colors: None,
    };
    let a = with_threads(1, || render(&pscene, &params).unwrap());
    let b = with_threads(2, || render(&pscene, &params).unwrap());
    assert_eq!(a, b);
}

#[test]
fn four_views_fill_four_cells() {
    let s = icosphere(3, 1.0);
    let params = RenderParams {
        width: 400,
        height: 400,
        views: View::grid(4, View::Front),
        ..Default::default()
    };
    let scene = Scene {
        positions: &s.vertices,
        normals: None,
        faces: &s.faces,
        values: None,
        colors: None,
    };
    let img = render(&scene, &params).unwrap();
    let cams = cameras(&params, &unit_bounds(), None).unwrap();
    assert_eq!(cams.len(), 4);
    for (cam, [x, y]) in cams {
        let n = inked(&img, x + 1, x + 199, y + 1, y + 199) as f64;
        let disc = std::f64::consts::PI * cam.scale * cam.scale;
        // The cell's disc plus its label and frame.
        assert!(
            n > 0.97 * disc && n < 1.15 * disc,
            "cell at {x},{y}: {n} vs {disc}"
        );
    }
}

#[test]
fn bad_input_gives_specific_errors() {
    let s = icosphere(1, 1.0);
    let ok = RenderParams {
        width: 64,
        height: 64,
        ..Default::default()
    };
    let short = vec![0.0f32; 3];
    let e = render(
        &Scene {
            positions: &s.vertices,
            normals: None,
            faces: &s.faces,
            values: Some(&short),
            colors: None,
        },
        &ok,
    );
    assert!(matches!(e, Err(RenderError::Length { what: "values", .. })));
    let e = render(
        &Scene {
            positions: &s.vertices[..3],
            normals: None,
            faces: &s.faces,
            values: None,
            colors: None,
        },
        &ok,
    );
    assert!(matches!(e, Err(RenderError::FaceIndex { .. })));
    let nan = [[f64::NAN; 3]];
    let e = render(
        &Scene {
            positions: &nan,
            normals: None,
            faces: &[],
            values: None,
            colors: None,
        },
        &ok,
    );
    assert!(matches!(e, Err(RenderError::Empty(_))));
    let tiny = RenderParams {
        width: 8,
        ..ok.clone()
    };
    let scene = Scene {
        positions: &s.vertices,
        normals: None,
        faces: &s.faces,
        values: None,
        colors: None,
    };
    assert!(matches!(
        render(&scene, &tiny),
        Err(RenderError::Size { .. })
    ));
    let many = RenderParams {
        views: View::grid(16, View::Front),
        width: 40,
        height: 40,
        ..ok.clone()
    };
    assert!(matches!(
        render(&scene, &many),
        Err(RenderError::Size { .. })
    ));
    let bad = RenderParams {
        range: Some((1.0, 1.0)),
        ..ok
    };
    assert!(matches!(
        render(&scene, &bad),
        Err(RenderError::Param { name: "range", .. })
    ));
}

#[test]
fn png_files_round_trip() {
    let s = icosphere(2, 1.0);
    let img = render(
        &Scene {
            positions: &s.vertices,
            normals: None,
            faces: &s.faces,
            values: None,
            colors: None,
        },
        &RenderParams {
            width: 48,
            height: 32,
            ..Default::default()
        },
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.png");
    write_png(&p, &img).unwrap();
    let back = decode_png(&std::fs::read(&p).unwrap()).unwrap();
    assert_eq!(back, img);
    // Only the finished file is left.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    assert!(write_png(&dir.path().join("missing/s.png"), &img).is_err());
}
