//! The scanner formats through `load`: E57 and PTX files of two scans with known poses
//! land where they should; LAS/LAZ, XYZ/PTS and MeshLab projects load; lying
//! extensions are sniffed; damaged files give one-line errors naming the file.
//!
//! Every file is written by the test itself, into a temporary folder.

use std::path::Path;

use rangefuse::io::ply::{write_points, Positions};
use rangefuse::io::{e57::E57Scan, las::write_las, mlp::mlp_text, ptx::ptx_text, write_e57};
use rangefuse::{load, LoadError, LoadOptions, NoProgress, ScanSet, Transform, Viewpoint};

const RADIUS: f64 = 0.3;
const DEPTH: f64 = 1.0;
const CENTER: [f64; 3] = [2.0, -1.0, 0.5];

/// A range scan of a sphere of radius [`RADIUS`] centred [`DEPTH`] in front of a
/// scanner at the origin looking down +z: `cols x rows` rays over 50 degrees, in
/// column-major order (PTX order), `None` where a ray misses (the raster's corners).
fn sphere_scan(cols: usize, rows: usize) -> Vec<Option<[f64; 3]>> {
    let fov = 50f64.to_radians();
    let mut out = Vec::with_capacity(cols * rows);
    for c in 0..cols {
        for r in 0..rows {
            let az = (c as f64 / (cols - 1) as f64 - 0.5) * fov;
            let el = (r as f64 / (rows - 1) as f64 - 0.5) * fov;
            let d = [az.sin() * el.cos(), el.sin(), az.cos() * el.cos()];
            let b = d[2] * DEPTH;
            let disc = b * b - DEPTH * DEPTH + RADIUS * RADIUS;
            out.push((disc >= 0.0).then(|| {
                let t = b - disc.sqrt();
                [t * d[0], t * d[1], t * d[2]]
            }));
        }
    }
    out
}

/// Poses (unit quaternion `x y z w`, translation) that put the sphere of
/// [`sphere_scan`] at [`CENTER`] in the world.
fn poses() -> [([f64; 4], [f64; 3]); 2] {
    let q1 = {
        let (h, a): (f64, [f64; 3]) = (0.35, [0.2, 0.9, -0.3]);
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        [
            h.sin() * a[0] / n,
            h.sin() * a[1] / n,
            h.sin() * a[2] / n,
            h.cos(),
        ]
    };
    let q2 = [0.0, (-0.8f64).sin(), 0.0, (-0.8f64).cos()];
    [q1, q2].map(|q| {
        let r = Transform::quaternion_matrix(q);
        let c = [r[0][2] * DEPTH, r[1][2] * DEPTH, r[2][2] * DEPTH];
        (q, [CENTER[0] - c[0], CENTER[1] - c[1], CENTER[2] - c[2]])
    })
}

fn pose_transform(q: [f64; 4], t: [f64; 3]) -> Transform {
    Transform::from_rotation_translation(Transform::quaternion_matrix(q), t)
}

fn load_one(p: &Path) -> Result<ScanSet, LoadError> {
    load(&[p.to_path_buf()], &LoadOptions::default(), &NoProgress)
}

/// Every sample of `set` is on the world sphere, and sample `i` of range map `k` is
/// pose `k` applied to `expected[k][i]`.
fn assert_on_sphere(set: &ScanSet, expected: &[Vec<[f64; 3]>]) {
    assert_eq!(set.range_maps.len(), expected.len());
    for (k, (rm, want)) in set.range_maps.iter().zip(expected).enumerate() {
        let (q, t) = poses()[k];
        let pose = pose_transform(q, t);
        assert_eq!(rm.len(), want.len(), "scan {k}");
        for (p, w) in rm.points.iter().zip(want) {
            let world = set.to_world(*p);
            let d = ((0..3).map(|i| (world[i] - CENTER[i]).powi(2)).sum::<f64>()).sqrt();
            assert!(
                (d - RADIUS).abs() < 1e-5,
                "scan {k}: {world:?} is {d} from the centre"
            );
            let e = pose.apply_point(*w);
            for i in 0..3 {
                assert!(
                    (world[i] - e[i]).abs() < 1e-5,
                    "scan {k}: {world:?} vs {e:?}"
                );
            }
        }
        // The scanner is where the pose puts the scan frame's origin.
        match rm.viewpoint {
            Some(Viewpoint::Position(c)) => {
                let w = set.to_world([c[0] as f32, c[1] as f32, c[2] as f32]);
                for i in 0..3 {
                    assert!((c[i] + set.origin[i] - t[i]).abs() < 1e-9, "{w:?} vs {t:?}");
                }
            }
            other => panic!("scan {k}: viewpoint {other:?}"),
        }
    }
}

#[test]
fn e57_two_scans_with_poses_land_on_the_sphere_with_grid_and_confidence() {
    let (cols, rows) = (40, 30);
    let cells = sphere_scan(cols, rows);
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("two.e57");
    let mut expected = Vec::new();
    let mut scans = Vec::new();
    for (k, (q, t)) in poses().into_iter().enumerate() {
        let mut s = E57Scan {
            name: format!("Station {}", k + 1),
            rotation: q,
            translation: t,
            grid_size: Some([rows as u32, cols as u32]),
            ..Default::default()
        };
        let mut want = Vec::new();
        for (i, p) in cells.iter().enumerate() {
            if let Some(p) = p {
                s.points.push(*p);
                s.intensity.push(((i % 11) as f32) / 10.0);
                s.row_column.push([(i % rows) as u32, (i / rows) as u32]);
                want.push(*p);
            }
        }
        // The second scan stores its coordinates as 0.1 micrometre integers.
        if k == 1 {
            s.step = Some(1e-7);
        }
        scans.push(s);
        expected.push(want);
    }
    write_e57(&path, &scans).unwrap();
    let set = load_one(&path).unwrap();
    assert!(set.warnings.is_empty(), "{:?}", set.warnings);
    assert_on_sphere(&set, &expected);
    assert_eq!(set.range_maps[0].name, "two-Station_1");
    for rm in &set.range_maps {
        let g = rm.grid.as_ref().expect("grid from rowIndex/columnIndex");
        assert_eq!((g.width, g.height), (cols, rows));
        assert_eq!(g.valid_cells(), rm.len());
        // Cell (col, row) holds the sample of that ray.
        let i = g.at(20, 15).unwrap() as usize;
        let want = cells[20 * rows + 15].unwrap();
        let (q, t) = poses()[if rm.name.ends_with('1') { 0 } else { 1 }];
        let w = pose_transform(q, t).apply_point(want);
        let got = set.to_world(rm.points[i]);
        assert!((0..3).all(|k| (got[k] - w[k]).abs() < 1e-5));
        let c = rm.confidence().expect("intensity as confidence");
        assert!(c.iter().all(|v| (0.0..=1.0).contains(v)));
        assert!(c.contains(&1.0) && c.contains(&0.0));
        assert!(rm.attribute("intensity").is_some());
    }
}

#[test]
fn ptx_two_scans_with_header_transforms_land_on_the_sphere_with_holes() {
    let (cols, rows) = (36, 24);
    let cells = sphere_scan(cols, rows);
    let mut text = String::new();
    let mut expected = Vec::new();
    for (q, t) in poses() {
        let pts: Vec<Option<[f64; 4]>> = cells
            .iter()
            .map(|p| p.map(|p| [p[0], p[1], p[2], 0.5]))
            .collect();
        text.push_str(&ptx_text(cols, rows, &pose_transform(q, t), &pts));
        // PTX lists cells column by column; the samples come out in that order.
        expected.push(cells.iter().flatten().copied().collect::<Vec<_>>());
    }
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("two.ptx");
    std::fs::write(&path, text).unwrap();
    let set = load_one(&path).unwrap();
    assert_on_sphere(&set, &expected);
    let holes = cells.iter().filter(|c| c.is_none()).count();
    assert!(holes > 0);
    for rm in &set.range_maps {
        let g = rm.grid.as_ref().unwrap();
        assert_eq!((g.width, g.height), (cols, rows));
        assert_eq!(g.width * g.height - g.valid_cells(), holes);
        assert_eq!(g.at(0, 0), None, "corner rays miss the sphere");
    }
    assert_eq!(set.range_maps[1].name, "two-1");
}

#[test]
fn las_laz_xyz_pts_and_mlp_load_through_the_same_entry_point() {
    let d = tempfile::tempdir().unwrap();
    let pts: Vec<[f64; 3]> = sphere_scan(20, 20).into_iter().flatten().collect();
    let n = pts.len();
    // LAS / LAZ with georeferenced coordinates: the scan set gets an origin.
    let geo: Vec<[f64; 3]> = pts
        .iter()
        .map(|p| [p[0] + 512_000.0, p[1] + 5_400_000.0, p[2] + 300.0])
        .collect();
    for name in ["g.las", "g.laz"] {
        let p = d.path().join(name);
        write_las(&p, &geo, &vec![7; n], 1e-4).unwrap();
        let set = load_one(&p).unwrap();
        assert_eq!(set.num_samples(), n);
        assert_ne!(set.origin, [0.0; 3]);
        let w = set.to_world(set.range_maps[0].points[3]);
        assert!((0..3).all(|k| (w[k] - geo[3][k]).abs() < 2e-4), "{w:?}");
        assert_eq!(set.range_maps[0].attribute("intensity").unwrap()[0], 7.0);
        assert!(set.range_maps[0].confidence().is_none());
    }
    // XYZ with normals, PTS with intensity and colour in two blocks.
    let mut xyz = String::from("//X Y Z Nx Ny Nz\n");
    for p in &pts {
        let l = (p[0] * p[0] + p[1] * p[1] + (p[2] - DEPTH).powi(2)).sqrt();
        xyz.push_str(&format!(
            "{} {} {} {} {} {}\n",
            p[0],
            p[1],
            p[2],
            p[0] / l,
            p[1] / l,
            (p[2] - DEPTH) / l
        ));
    }
    let x = d.path().join("s.xyz");
    std::fs::write(&x, &xyz).unwrap();
    let set = load_one(&x).unwrap();
    assert_eq!(set.num_samples(), n);
    assert_eq!(
        set.range_maps[0].normal_source,
        rangefuse::NormalSource::File
    );
    let mut pts_text = String::new();
    for half in pts.chunks(n / 2 + 1) {
        pts_text.push_str(&format!("{}\n", half.len()));
        for p in half {
            pts_text.push_str(&format!("{} {} {} -300 12 34 56\n", p[0], p[1], p[2]));
        }
    }
    let p = d.path().join("s.pts");
    std::fs::write(&p, &pts_text).unwrap();
    let set = load_one(&p).unwrap();
    assert_eq!(set.range_maps.len(), 2);
    assert_eq!(set.num_samples(), n);
    assert_eq!(set.range_maps[1].name, "s-1");
    // A MeshLab project placing a PLY and the XYZ list.
    let ply = d.path().join("s.ply");
    let f32pts: Vec<[f32; 3]> = pts.iter().map(|p| p.map(|v| v as f32)).collect();
    write_points(&ply, Positions::F32(&f32pts), None, &[]).unwrap();
    let t = pose_transform(poses()[0].0, poses()[0].1);
    let mlp = d.path().join("p.mlp");
    std::fs::write(
        &mlp,
        mlp_text(&[("s.ply".into(), t), ("s.xyz".into(), Transform::identity())]),
    )
    .unwrap();
    let set = load_one(&mlp).unwrap();
    assert_eq!(set.range_maps.len(), 2);
    let w = set.to_world(set.range_maps[0].points[0]);
    let e = t.apply_point(f32pts[0].map(f64::from));
    assert!((0..3).all(|k| (w[k] - e[k]).abs() < 1e-5));
    assert_eq!(set.range_maps[0].transform, t);
    // A project naming a missing file fails before reading, naming its line.
    std::fs::write(&mlp, mlp_text(&[("gone.e57".into(), t)])).unwrap();
    match load_one(&mlp) {
        Err(e @ LoadError::MissingFile { .. }) => {
            assert!(e.to_string().contains("p.mlp: line 4: "), "{e}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn lying_extensions_are_sniffed_and_an_aln_may_name_any_scan_format() {
    let d = tempfile::tempdir().unwrap();
    let cells = sphere_scan(12, 10);
    let (q, t) = poses()[0];
    let pts: Vec<Option<[f64; 4]>> = cells
        .iter()
        .map(|p| p.map(|p| [p[0], p[1], p[2], 0.5]))
        .collect();
    // A PTX saved as .pts, and an E57 with a .ply name.
    let ptx = d.path().join("scan.pts");
    std::fs::write(&ptx, ptx_text(12, 10, &pose_transform(q, t), &pts)).unwrap();
    let set = load_one(&ptx).unwrap();
    assert!(set.range_maps[0].grid.is_some());
    assert!(
        set.warnings[0].contains("the extension says PTS but the content is PTX"),
        "{:?}",
        set.warnings
    );
    let e57 = d.path().join("scan.ply");
    let s = E57Scan {
        name: "a".into(),
        points: cells.iter().flatten().copied().collect(),
        rotation: q,
        translation: t,
        ..Default::default()
    };
    write_e57(&e57, &[s]).unwrap();
    let set = load_one(&e57).unwrap();
    assert!(
        set.warnings[0].contains("content is E57"),
        "{:?}",
        set.warnings
    );
    // An .aln naming the E57 (content sniffed) and the PTX, with identity matrices.
    let aln = d.path().join("a.aln");
    let text = rangefuse::io::align::aln_text(&[
        ("scan.ply".into(), Transform::identity()),
        ("scan.pts".into(), Transform::identity()),
    ]);
    std::fs::write(&aln, text).unwrap();
    let set = load_one(&aln).unwrap();
    assert_eq!(set.range_maps.len(), 2);
    let a = set.to_world(set.range_maps[0].points[0]);
    let b = set.to_world(set.range_maps[1].points[0]);
    assert!(
        (0..3).all(|k| (a[k] - b[k]).abs() < 1e-5),
        "same first ray: {a:?} {b:?}"
    );
}

fn one_line_format_error(p: &Path) -> String {
    match load_one(p) {
        Err(e @ LoadError::Format { .. }) => {
            let s = e.to_string();
            assert!(!s.contains('\n'), "{s}");
            assert!(s.starts_with(&p.display().to_string()), "{s}");
            s
        }
        other => panic!("{}: {other:?}", p.display()),
    }
}

#[test]
fn damaged_files_give_one_line_format_errors() {
    let d = tempfile::tempdir().unwrap();
    let cells = sphere_scan(30, 30);
    let s = E57Scan {
        name: "a".into(),
        points: cells.iter().flatten().copied().collect(),
        rotation: [0.0, 0.0, 0.0, 1.0],
        ..Default::default()
    };
    let good = d.path().join("good.e57");
    write_e57(&good, &[s]).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    // Cut at several places, and with flipped bytes: never a panic, always one line.
    for (k, cut) in [40usize, 1100, bytes.len() / 2, bytes.len() - 10]
        .into_iter()
        .enumerate()
    {
        let p = d.path().join(format!("cut{k}.e57"));
        std::fs::write(&p, &bytes[..cut]).unwrap();
        one_line_format_error(&p);
    }
    let mut flipped = bytes.clone();
    for i in (2048..flipped.len()).step_by(97) {
        flipped[i] ^= 0x5a;
    }
    let p = d.path().join("flipped.e57");
    std::fs::write(&p, &flipped).unwrap();
    one_line_format_error(&p);
    // A LAS header cut short; a LAZ whose compressed points are cut short.
    let pts: Vec<[f64; 3]> = cells.iter().flatten().copied().collect();
    for name in ["c.las", "c.laz"] {
        let full = d.path().join(format!("full-{name}"));
        write_las(&full, &pts, &[], 1e-4).unwrap();
        let b = std::fs::read(&full).unwrap();
        let p = d.path().join(name);
        std::fs::write(&p, &b[..b.len() * 2 / 3]).unwrap();
        one_line_format_error(&p);
    }
    // PTX with a singular matrix is a transform error naming the matrix line.
    let mut m = Transform::identity();
    m.m[1][1] = 0.0;
    let p = d.path().join("sing.ptx");
    std::fs::write(
        &p,
        ptx_text(
            2,
            1,
            &m,
            &[Some([1.0, 1.0, 1.0, 0.5]), Some([1.0, 2.0, 1.0, 0.5])],
        ),
    )
    .unwrap();
    match load_one(&p) {
        Err(e @ LoadError::Transform { .. }) => {
            assert!(
                e.to_string()
                    .contains("sing.ptx: line 7: matrix is singular"),
                "{e}"
            )
        }
        other => panic!("{other:?}"),
    }
    // A PTX whose every cell is invalid is an empty scan.
    let p = d.path().join("empty.ptx");
    std::fs::write(&p, ptx_text(2, 1, &Transform::identity(), &[None, None])).unwrap();
    assert!(matches!(load_one(&p), Err(LoadError::Empty { .. })));
}

/// Colours of every scan format reach the range maps through `load`, one per kept
/// sample (those of NaN samples dropped with them), and `info`'s summary says so.
#[test]
fn colours_of_every_format_reach_the_range_maps() {
    use rangefuse::io::las::write_las_colored;
    use rangefuse::io::ply::{write_ply, Encoding, PlyOutput};
    use rangefuse::io::ptx::ptx_text_colored;
    use rangefuse::pipeline::summary::summarize;

    let d = tempfile::tempdir().unwrap();
    let pts: Vec<[f64; 3]> = (0..6).map(|i| [i as f64 * 0.1, 0.0, 1.0]).collect();
    let colors: Vec<[u8; 3]> = (0..6).map(|i| [i * 40, 255 - i * 40, 7]).collect();
    let mut files = Vec::new();

    // PLY, sample 2 NaN: its colour goes with it.
    let ply = d.path().join("c.ply");
    let mut with_nan: Vec<[f32; 3]> = pts.iter().map(|p| p.map(|v| v as f32)).collect();
    with_nan[2][0] = f32::NAN;
    let mut out = PlyOutput::points(Positions::F32(&with_nan));
    out.colors = Some(&colors);
    write_ply(&ply, &out, Encoding::BinaryLittleEndian).unwrap();
    let mut kept = colors.clone();
    kept.remove(2);
    files.push((ply, kept));

    let e57 = d.path().join("c.e57");
    let scan = E57Scan {
        name: "c".into(),
        points: pts.clone(),
        colors: colors.clone(),
        rotation: [0.0, 0.0, 0.0, 1.0],
        ..Default::default()
    };
    write_e57(&e57, &[scan]).unwrap();
    files.push((e57, colors.clone()));

    let ptx = d.path().join("c.ptx");
    let cells: Vec<Option<[f64; 4]>> = pts.iter().map(|p| Some([p[0], p[1], p[2], 0.5])).collect();
    std::fs::write(
        &ptx,
        ptx_text_colored(2, 3, &Transform::identity(), &cells, &colors),
    )
    .unwrap();
    files.push((ptx, colors.clone()));

    let las = d.path().join("c.laz");
    let wide: Vec<[u16; 3]> = colors.iter().map(|c| c.map(|v| v as u16 * 257)).collect();
    write_las_colored(&las, &pts, &[], &wide, 1e-4).unwrap();
    files.push((las, colors.clone()));

    let pts_file = d.path().join("c.pts");
    let mut text = format!("{}\n", pts.len());
    for (p, c) in pts.iter().zip(&colors) {
        text.push_str(&format!(
            "{} {} {} -5 {} {} {}\n",
            p[0], p[1], p[2], c[0], c[1], c[2]
        ));
    }
    std::fs::write(&pts_file, text).unwrap();
    files.push((pts_file, colors.clone()));

    for (f, want) in &files {
        let set = load_one(f).unwrap();
        let rm = &set.range_maps[0];
        assert!(rm.has_colors(), "{}", f.display());
        assert_eq!(rm.colors, *want, "{}", f.display());
        let s = summarize(&set, false, &NoProgress);
        assert!(s.range_maps[0].colors);
        assert!(s.to_json().pretty().contains("\"colors\": true"));
    }
    // Without colours: none, and the summary says so.
    let plain = d.path().join("plain.ply");
    write_points(&plain, Positions::F64(&pts), None, &[]).unwrap();
    let set = load_one(&plain).unwrap();
    assert!(!set.range_maps[0].has_colors() && set.range_maps[0].colors.is_empty());
    assert!(!summarize(&set, false, &NoProgress).range_maps[0].colors);
}
