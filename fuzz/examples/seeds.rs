//! Writes the seed inputs of the E57, PTX, LAS/LAZ, XYZ/PTS and `.mlp` targets with the
//! writers the tests use (`write_e57`, `write_las`, `ptx_text`, `mlp_text`) and the
//! texts of the XYZ tests, one folder per target under the folder given:
//!
//! ```text
//! cargo +nightly run --manifest-path fuzz/Cargo.toml --example seeds -- /tmp/seeds
//! ```
//!
//! `fuzz/seed.sh` runs it and minimises the result into `fuzz/corpus/<target>`.

use std::path::Path;

use rangefuse::io::{mlp::mlp_text, ptx::ptx_text, E57Scan};
use rangefuse::scan::Transform;
use rangefuse_fuzz::{e57_pages, e57_template};

fn put(dir: &Path, target: &str, name: &str, bytes: &[u8]) {
    let d = dir.join(target);
    std::fs::create_dir_all(&d).expect("seed folder");
    std::fs::write(d.join(name), bytes).expect("seed file");
}

fn e57(dir: &Path) {
    let t = e57_template::scans();
    let variants: Vec<(&str, Vec<E57Scan>)> = vec![
        ("template", t.clone()),
        ("doubles", vec![t[0].clone()]),
        ("grid", vec![t[1].clone()]),
        ("posed", vec![t[2].clone()]),
        (
            "scaled",
            vec![E57Scan {
                intensity: Vec::new(),
                row_column: Vec::new(),
                grid_size: None,
                ..t[1].clone()
            }],
        ),
        (
            "empty",
            vec![E57Scan {
                name: "empty".into(),
                rotation: [0.0, 0.0, 0.0, 1.0],
                ..Default::default()
            }],
        ),
    ];
    for (name, scans) in &variants {
        let logical = e57_pages::unpaged(&e57_template::write(scans));
        put(dir, "e57", name, &logical);
        let (at, len) = e57_pages::xml_section(&logical).expect("header");
        put(dir, "e57_xml", name, &logical[at..at + len]);
    }
    // The template's XML with other field names, so that spherical coordinates and
    // invalid states are reached.
    let (_, xml) = e57_template::parts();
    let xml = String::from_utf8(xml).expect("utf-8 XML");
    let edits = [
        (
            "spherical",
            [
                ("cartesianX", "sphericalRange"),
                ("cartesianY", "sphericalAzimuth"),
                ("cartesianZ", "sphericalElevation"),
            ],
        ),
        (
            "invalid",
            [
                ("intensity", "cartesianInvalidState"),
                ("rowIndex", "rowIndex"),
                ("columnIndex", "columnIndex"),
            ],
        ),
        (
            "intensity_invalid",
            [
                ("rowIndex", "isIntensityInvalid"),
                ("cartesianZ", "cartesianZ"),
                ("cartesianY", "cartesianY"),
            ],
        ),
    ];
    for (name, subs) in edits {
        let mut x = xml.clone();
        for (a, b) in subs {
            x = x.replace(a, b);
        }
        put(dir, "e57_xml", name, x.as_bytes());
    }
}

fn ptx(dir: &Path) {
    let pose = Transform::from_rotation_translation(
        Transform::quaternion_matrix([0.0, 0.0, 0.5f64.sqrt(), 0.5f64.sqrt()]),
        [10.0, 20.0, 30.0],
    );
    let grid = |cols: usize, rows: usize| -> Vec<Option<[f64; 4]>> {
        (0..cols * rows)
            .map(|k| {
                let (c, r) = (k / rows, k % rows);
                (k % 4 != 1).then_some([c as f64, r as f64, 5.0, 0.25])
            })
            .collect()
    };
    let one = ptx_text(3, 2, &pose, &grid(3, 2));
    put(dir, "ptx", "grid", one.as_bytes());
    let id = ptx_text(1, 2, &Transform::identity(), &grid(1, 2));
    put(dir, "ptx", "identity", id.as_bytes());
    put(dir, "ptx", "two_blocks", format!("{one}{id}").as_bytes());
    let rgb = one.replace(" 0.25\n", " 0.25 10 20 30\n");
    put(dir, "ptx", "rgb", rgb.as_bytes());
}

fn xyz(dir: &Path) {
    let texts = [
        ("xyz", "0 0 0\n1 0 0\n0 1 0.5\n"),
        ("normals", "0 0 0 0 0 1\n1,0,0,0,1,0\n"),
        ("rgb", "0 0 0 255 0 10\n1 1 1 0 255 3\n"),
        ("intensity", "0 0 0 -120\n1;2;3;4\n"),
        ("header", "//X Y Z Nx Ny Nz Intensity\n1 2 3 0 0 1 7\n"),
        ("names", "z y x confidence\n1 2 3 0.5\n"),
        ("extra", "# comment\n0 0 0 1 2\n\t1 1 1 3 4\n"),
        (
            "pts",
            "2\n0 0 0 1 10 20 30\n1 0 0 2 10 20 30\n1\n5 5 5 3 0 0 0\n",
        ),
        ("nine", "0 0 0 1 2 3 0 0 1\n1 0 0 4 5 6 0 1 0\n"),
        ("float", "1e3 -2.5E-2 .5\nnan inf 1\n"),
    ];
    for (name, t) in texts {
        put(dir, "xyz", name, t.as_bytes());
    }
}

fn las(dir: &Path) {
    let tmp = std::env::temp_dir().join(format!("rangefuse-seeds-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("temporary folder");
    let pts = |n: usize| -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                [
                    500_000.0 + i as f64 * 0.01,
                    4_000_000.0 + (i % 7) as f64,
                    12.5,
                ]
            })
            .collect()
    };
    for (name, n, with_intensity) in [("few", 3, false), ("intensity", 20, true), ("one", 1, true)]
    {
        let p = pts(n);
        let inten: Vec<u16> = if with_intensity {
            (0..n as u16).map(|i| i * 100).collect()
        } else {
            Vec::new()
        };
        for ext in ["las", "laz"] {
            let path = tmp.join(format!("{name}.{ext}"));
            rangefuse::io::write_las(&path, &p, &inten, 0.001).expect("write_las");
            put(
                dir,
                "las",
                &format!("{name}.{ext}"),
                &std::fs::read(&path).expect("read"),
            );
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

fn mlp(dir: &Path) {
    let t = Transform::from_conf([1.0, 2.0, 3.0], [0.1, 0.2, 0.3, 0.9]);
    let two = mlp_text(&[
        ("a.ply".into(), Transform::identity()),
        ("sub/b & c.e57".into(), t),
    ]);
    put(dir, "mlp", "two", two.as_bytes());
    put(
        dir,
        "mlp",
        "no_matrix",
        b"<MeshLabProject>\n<MeshGroup>\n<MLMesh label=\"x\" filename=\"x.ptx\" visible=\"0\"/>\n</MeshGroup></MeshLabProject>",
    );
}

fn main() {
    let dir = std::env::args().nth(1).expect("usage: seeds <folder>");
    let dir = Path::new(&dir);
    e57(dir);
    ptx(dir);
    xyz(dir);
    las(dir);
    mlp(dir);
}
