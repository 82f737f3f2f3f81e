//! `rangefuse info` and `rangefuse reconstruct` on every scanner format: two scans of
//! a sphere, written by the test as E57, PTX, LAS, LAZ, XYZ, PTS and a MeshLab project.

use std::path::{Path, PathBuf};

use rangefuse::io::e57::E57Scan;
use rangefuse::io::ply::{read_ply, write_points, Positions};
use rangefuse::io::{las::write_las, mlp::mlp_text, ptx::ptx_text, write_e57};
use rangefuse::Transform;

mod common;
use common::run;

const RADIUS: f64 = 0.3;
// Below the scanners: lists without a viewpoint (LAS, XYZ, PTS) get normals oriented
// by propagation from the highest sample, made to point up (the airborne convention).
const CENTER: [f64; 3] = [0.4, 0.2, -1.5];
const COLS: usize = 48;
const ROWS: usize = 40;

/// A scanner at `eye` (world) looking at [`CENTER`]: its scan-to-world pose
/// (quaternion `x y z w`, translation) and its `COLS x ROWS` raster of the sphere in
/// the scan frame, column-major, `None` where a ray misses.
fn station(eye: [f64; 3]) -> Station {
    let d: Vec<f64> = (0..3).map(|i| CENTER[i] - eye[i]).collect();
    let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    // Rotation taking +z to the viewing direction (about the axis z x d).
    let z = [d[0] / dist, d[1] / dist, d[2] / dist];
    let axis = [-z[1], z[0], 0.0];
    let s = (axis[0] * axis[0] + axis[1] * axis[1]).sqrt();
    let angle = z[2].clamp(-1.0, 1.0).acos();
    let q = if s < 1e-12 {
        [0.0, 0.0, 0.0, 1.0]
    } else {
        let h = (angle / 2.0).sin();
        [h * axis[0] / s, h * axis[1] / s, 0.0, (angle / 2.0).cos()]
    };
    let fov = 45f64.to_radians();
    let mut cells = Vec::with_capacity(COLS * ROWS);
    for c in 0..COLS {
        for r in 0..ROWS {
            let az = (c as f64 / (COLS - 1) as f64 - 0.5) * fov;
            let el = (r as f64 / (ROWS - 1) as f64 - 0.5) * fov;
            let v = [az.sin() * el.cos(), el.sin(), az.cos() * el.cos()];
            let b = v[2] * dist;
            let disc = b * b - dist * dist + RADIUS * RADIUS;
            cells.push((disc >= 0.0).then(|| {
                let t = b - disc.sqrt();
                [t * v[0], t * v[1], t * v[2]]
            }));
        }
    }
    (q, eye, cells)
}

/// A scanner's pose (quaternion, translation) and raster.
type Station = ([f64; 4], [f64; 3], Vec<Option<[f64; 3]>>);

fn stations() -> Vec<Station> {
    vec![station([0.0, 0.0, 0.0]), station([1.2, 0.1, -0.6])]
}

fn pose(q: [f64; 4], t: [f64; 3]) -> Transform {
    Transform::from_rotation_translation(Transform::quaternion_matrix(q), t)
}

/// Writes the two stations in every format; returns the inputs of each case.
fn write_all(dir: &Path) -> Vec<(&'static str, Vec<PathBuf>)> {
    let st = stations();
    let world: Vec<Vec<[f64; 3]>> = st
        .iter()
        .map(|(q, t, c)| {
            let p = pose(*q, *t);
            c.iter().flatten().map(|x| p.apply_point(*x)).collect()
        })
        .collect();
    let mut cases = Vec::new();

    let e57 = dir.join("two.e57");
    let scans: Vec<E57Scan> = st
        .iter()
        .enumerate()
        .map(|(k, (q, t, c))| {
            let mut s = E57Scan {
                name: format!("s{k}"),
                rotation: *q,
                translation: *t,
                grid_size: Some([ROWS as u32, COLS as u32]),
                step: Some(1e-5),
                ..Default::default()
            };
            for (i, p) in c.iter().enumerate() {
                if let Some(p) = p {
                    s.points.push(*p);
                    s.intensity.push(0.5 + 0.5 * ((i % 3) as f32) / 2.0);
                    s.row_column.push([(i % ROWS) as u32, (i / ROWS) as u32]);
                }
            }
            s
        })
        .collect();
    write_e57(&e57, &scans).unwrap();
    cases.push(("e57", vec![e57]));

    let ptx = dir.join("two.ptx");
    let mut text = String::new();
    for (q, t, c) in &st {
        let pts: Vec<Option<[f64; 4]>> = c
            .iter()
            .map(|p| p.map(|p| [p[0], p[1], p[2], 0.7]))
            .collect();
        text.push_str(&ptx_text(COLS, ROWS, &pose(*q, *t), &pts));
    }
    std::fs::write(&ptx, text).unwrap();
    cases.push(("ptx", vec![ptx]));

    for ext in ["las", "laz"] {
        let files: Vec<PathBuf> = world
            .iter()
            .enumerate()
            .map(|(k, w)| {
                let p = dir.join(format!("s{k}.{ext}"));
                write_las(&p, w, &vec![100; w.len()], 1e-5).unwrap();
                p
            })
            .collect();
        cases.push((ext, files));
    }

    let xyz: Vec<PathBuf> = world
        .iter()
        .enumerate()
        .map(|(k, w)| {
            let p = dir.join(format!("s{k}.xyz"));
            let t: String = w
                .iter()
                .map(|x| format!("{} {} {}\n", x[0], x[1], x[2]))
                .collect();
            std::fs::write(&p, t).unwrap();
            p
        })
        .collect();
    cases.push(("xyz", xyz));

    let pts = dir.join("two.pts");
    let mut t = String::new();
    for w in &world {
        t.push_str(&format!("{}\n", w.len()));
        for x in w {
            t.push_str(&format!("{} {} {} 10 200 200 200\n", x[0], x[1], x[2]));
        }
    }
    std::fs::write(&pts, t).unwrap();
    cases.push(("pts", vec![pts]));

    // A MeshLab project: the scans as PLY in their own frames, placed by matrices.
    let mut entries = Vec::new();
    for (k, (q, tr, c)) in st.iter().enumerate() {
        let name = format!("local{k}.ply");
        let p: Vec<[f64; 3]> = c.iter().flatten().copied().collect();
        write_points(&dir.join(&name), Positions::F64(&p), None, &[]).unwrap();
        entries.push((name, pose(*q, *tr)));
    }
    let mlp = dir.join("project.mlp");
    std::fs::write(&mlp, mlp_text(&entries)).unwrap();
    cases.push(("mlp", vec![mlp]));
    cases
}

#[test]
fn info_and_reconstruct_work_on_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let expected: usize = stations()
        .iter()
        .map(|(_, _, c)| c.iter().flatten().count())
        .sum();
    for (fmt, inputs) in write_all(dir.path()) {
        let mut args: Vec<&str> = vec!["info"];
        args.extend(inputs.iter().map(|p| p.to_str().unwrap()));
        let (code, out, err) = run(&args);
        assert_eq!(code, 0, "{fmt}: {err}");
        assert!(out.contains("union\n  range maps  2\n"), "{fmt}:\n{out}");
        let n: usize = out
            .lines()
            .skip_while(|l| *l != "union")
            .find(|l| l.trim_start().starts_with("samples"))
            .and_then(|l| l.split_whitespace().nth(1))
            .map(|s| s.replace(',', "").parse().unwrap())
            .unwrap();
        assert_eq!(n, expected, "{fmt}");
        if matches!(fmt, "e57" | "ptx") {
            assert_eq!(
                out.matches(&format!("grid        {COLS} x {ROWS}")).count(),
                2,
                "{fmt}:\n{out}"
            );
            assert_eq!(out.matches("confidence  yes").count(), 2, "{fmt}");
        }
        if fmt == "e57" || fmt == "mlp" || fmt == "ptx" {
            assert!(
                !out.contains("transform   identity"),
                "{fmt}: poses applied:\n{out}"
            );
        }

        let mesh = dir.path().join(format!("{fmt}.ply"));
        let mut args: Vec<&str> = vec!["-q", "reconstruct"];
        args.extend(inputs.iter().map(|p| p.to_str().unwrap()));
        args.extend(["-o", mesh.to_str().unwrap()]);
        let (code, out, err) = run(&args);
        assert_eq!(code, 0, "{fmt}: {err}");
        assert!(out.contains("of 2 range maps"), "{fmt}: {out}");
        let m = read_ply(&mesh).unwrap();
        assert!(m.faces.len() > 500, "{fmt}: {} triangles", m.faces.len());
        // The mesh lies on the sphere.
        let worst = m
            .points
            .iter()
            .map(|p| {
                let d = ((0..3).map(|i| (p[i] - CENTER[i]).powi(2)).sum::<f64>()).sqrt();
                (d - RADIUS).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst < 0.01, "{fmt}: a vertex is {worst} off the sphere");
    }
}

#[test]
fn a_damaged_scan_file_is_one_line_and_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let cases = write_all(dir.path());
    let e57 = &cases[0].1[0];
    let bytes = std::fs::read(e57).unwrap();
    let cut = dir.path().join("cut.e57");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let (code, out, err) = run(&["info", cut.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(out.is_empty());
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("cut.e57"), "{err}");
    let odd = dir.path().join("notes.bin");
    std::fs::write(&odd, [0u8, 1, 2, 3]).unwrap();
    let (code, _, err) = run(&["info", odd.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("unsupported input"), "{err}");
}

#[test]
fn a_decoder_panic_on_a_corrupt_laz_is_one_line_on_stderr() {
    // A fuzzed LAZ whose chunk table panics the laz crate's decoder: the panic is
    // caught and is not printed; the error is the only line.
    let p = common::repo()
        .join("fuzz/known-crashes/las/crash-89eaee26ccc460284c46d8251eb98e6f04607e85");
    let dir = tempfile::tempdir().unwrap();
    let laz = dir.path().join("corrupt.laz");
    std::fs::copy(&p, &laz).unwrap();
    // The command itself: a panic would be printed by the process's panic hook on the
    // real stderr, which the in-process runner does not capture.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rangefuse"))
        .args(["info", laz.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: ") && err.contains("corrupt.laz"),
        "{err}"
    );
    assert!(
        err.contains("the LAS reader failed on this file (malformed data)"),
        "{err}"
    );
}
