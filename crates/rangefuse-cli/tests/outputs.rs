//! Mesh outputs chosen by extension through the command line: refusals before any
//! work, and the distance map of `compare` in every format.

use std::path::Path;

mod common;
use common::run;

const EXPECTED: &str = "(expected .ply, .obj, .stl, .off or .glb)";

/// An icosphere as OBJ.
fn sphere_obj(path: &Path, levels: usize, radius: f64) {
    let m = rangefuse::shapes::icosphere(levels, radius);
    let mut s = String::new();
    for v in &m.vertices {
        s.push_str(&format!("v {} {} {}\n", v[0], v[1], v[2]));
    }
    for f in &m.faces {
        s.push_str(&format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn an_unknown_extension_or_a_misplaced_ascii_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    // The inputs do not exist: the output is judged before any of them is read.
    let (vrml, upper, stl, none) = (p("m.vrml"), p("m.GLTF"), p("m.stl"), p("mesh"));
    let cases: Vec<(Vec<&str>, &str, String)> = vec![
        (
            vec!["reconstruct", "missing.conf", "-o", &vrml],
            "m.vrml",
            EXPECTED.into(),
        ),
        (
            vec![
                "reconstruct",
                "missing.conf",
                "-o",
                &upper,
                "--memory-limit",
                "1GB",
            ],
            "m.GLTF",
            EXPECTED.into(),
        ),
        (
            vec!["merge", "no-plan", "-o", &none],
            "mesh",
            EXPECTED.into(),
        ),
        (
            vec!["compare", "a.ply", "b.ply", "--distances", &vrml],
            "m.vrml",
            EXPECTED.into(),
        ),
        (
            vec!["reconstruct", "missing.conf", "-o", &stl, "--ascii"],
            "m.stl",
            "ascii applies to .ply outputs only (this one is STL)".into(),
        ),
        (
            vec!["merge", "no-plan", "-o", &stl, "--ascii"],
            "m.stl",
            "ascii applies to .ply outputs only".into(),
        ),
    ];
    for (args, name, why) in cases {
        let t = std::time::Instant::now();
        let (code, out, err) = run(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(out.is_empty(), "{out}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with("error: ") && err.contains(name) && err.contains(&why),
            "{err}"
        );
        assert!(t.elapsed().as_secs_f64() < 5.0);
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // --ascii belongs to --distances in compare.
    let (code, _, err) = run(&["compare", "a.ply", "b.ply", "--ascii"]);
    assert_ne!(code, 0);
    assert!(err.contains("--distances"), "{err}");
}

#[test]
fn compare_writes_the_distance_map_in_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let (outer, inner) = (dir.path().join("outer.obj"), dir.path().join("inner.obj"));
    sphere_obj(&outer, 3, 0.06);
    sphere_obj(&inner, 3, 0.05);
    let want = rangefuse::io::read_mesh(&outer).unwrap();
    for name in ["d.ply", "d-ascii.ply", "d.obj", "d.off", "d.stl", "d.glb"] {
        let map = dir.path().join(name);
        let mut a = vec![
            "compare",
            outer.to_str().unwrap(),
            inner.to_str().unwrap(),
            "--samples",
            "1000",
            "--distances",
            map.to_str().unwrap(),
            "-q",
        ];
        if name == "d-ascii.ply" {
            a.push("--ascii");
        }
        let (code, _, err) = run(&a);
        assert_eq!(code, 0, "{name}: {err}");
        let bytes = std::fs::read(&map).unwrap();
        match name {
            "d.stl" => assert_eq!(bytes.len(), 84 + 50 * want.faces.len()),
            "d.glb" => assert!(bytes.starts_with(b"glTF") && bytes.len().is_multiple_of(4)),
            _ => {
                let back = rangefuse::io::read_mesh(&map).unwrap();
                assert_eq!(back.faces, want.faces, "{name}");
                assert_eq!(back.vertices, want.vertices, "{name}");
            }
        }
        let text = String::from_utf8_lossy(&bytes);
        match name {
            // The distance as a property, and colours beside it.
            "d.ply" | "d-ascii.ply" => {
                assert!(text.contains("property float distance\n"), "{name}");
                assert!(text.contains("property uchar red\n"), "{name}");
                assert_eq!(text.contains("format ascii"), name == "d-ascii.ply");
            }
            "d.off" => assert!(text.starts_with("COFF\n")),
            "d.obj" => {
                let v = text.lines().find(|l| l.starts_with("v ")).unwrap();
                assert_eq!(v.split_whitespace().count(), 7, "{v}");
            }
            _ => {}
        }
    }
}
