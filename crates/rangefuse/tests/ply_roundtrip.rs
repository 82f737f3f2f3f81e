//! PLY round trips in every encoding, and files with unusual layouts.

use std::path::Path;

use rangefuse::io::ply::{
    parse_ply, read_ply, write_mesh, write_ply, Encoding, PlyOutput, Positions,
};
use rangefuse::scan::Grid;

fn sample_output<'a>(
    pts: &'a [[f32; 3]],
    nrm: &'a [[f32; 3]],
    conf: &'a [f32],
    faces: &'a [[u32; 3]],
    grid: &'a Grid,
) -> PlyOutput<'a> {
    let mut o = PlyOutput::points(Positions::F32(pts));
    o.normals = Some(nrm);
    o.scalars = vec![("confidence", conf)];
    o.faces = faces;
    o.grid = Some(grid);
    o
}

#[test]
fn round_trip_ascii_little_and_big_endian() {
    let dir = tempfile::tempdir().unwrap();
    let pts: Vec<[f32; 3]> = (0..6)
        .map(|i| [i as f32 * 0.1 + 1e-7, -(i as f32) / 3.0, 1.0e3 + i as f32])
        .collect();
    let nrm: Vec<[f32; 3]> = (0..6)
        .map(|i| {
            if i % 2 == 0 {
                [0.0, 0.0, 1.0]
            } else {
                [0.6, 0.0, -0.8]
            }
        })
        .collect();
    let conf: Vec<f32> = (0..6).map(|i| i as f32 / 7.0).collect();
    let faces = vec![[0, 1, 2], [2, 3, 4], [3, 4, 5]];
    let grid = Grid {
        width: 4,
        height: 2,
        cells: vec![0, 1, Grid::HOLE, 2, 3, Grid::HOLE, 4, 5],
    };
    for enc in [
        Encoding::Ascii,
        Encoding::BinaryLittleEndian,
        Encoding::BinaryBigEndian,
    ] {
        let path = dir.path().join(format!("rt-{}.ply", enc.keyword()));
        write_ply(&path, &sample_output(&pts, &nrm, &conf, &faces, &grid), enc).unwrap();
        let d = read_ply(&path).unwrap();
        let back: Vec<[f32; 3]> = d.points.iter().map(|p| p.map(|v| v as f32)).collect();
        assert_eq!(back, pts, "{enc:?}");
        assert_eq!(d.normals.as_deref(), Some(nrm.as_slice()), "{enc:?}");
        assert_eq!(
            d.attributes,
            vec![("confidence".to_string(), conf.clone())],
            "{enc:?}"
        );
        assert_eq!(d.faces, faces, "{enc:?}");
        assert_eq!(d.grid.as_ref(), Some(&grid), "{enc:?}");
    }
}

#[test]
fn double_positions_keep_full_precision() {
    let dir = tempfile::tempdir().unwrap();
    let pts = vec![
        [1_000_000.000_123_4f64, 2_000_000.5, -3.25],
        [1e6 + 1e-4, 2e6, 0.0],
    ];
    let path = dir.path().join("d.ply");
    write_ply(
        &path,
        &PlyOutput::points(Positions::F64(&pts)),
        Encoding::BinaryBigEndian,
    )
    .unwrap();
    assert_eq!(read_ply(&path).unwrap().points, pts);
}

#[test]
fn write_mesh_is_binary_with_quality() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.ply");
    let pts = vec![[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let nrm = vec![[0.0f32, 0.0, 1.0]; 3];
    let q = vec![0.5f32, 1.0, 2.0];
    let colors = vec![[255u8, 0, 0], [0, 255, 0], [0, 0, 255]];
    write_mesh(
        &path,
        Positions::F32(&pts),
        Some(&nrm),
        Some(&q),
        Some(&colors),
        &[[0, 1, 2]],
    )
    .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(400)]);
    assert!(text.contains("format binary_little_endian 1.0"));
    assert!(text.contains("property float quality"));
    assert!(text.contains("property uchar red"));
    let d = read_ply(&path).unwrap();
    assert_eq!(d.attributes[0].1, q);
    assert_eq!(d.faces, vec![[0, 1, 2]]);
    // Inconsistent input is refused and leaves nothing behind.
    let bad = dir.path().join("bad.ply");
    let e = write_mesh(&bad, Positions::F32(&pts), None, Some(&q[..2]), None, &[]).unwrap_err();
    assert!(
        e.to_string()
            .contains("2 values of 'quality' for 3 vertices"),
        "{e}"
    );
    assert!(!bad.exists());
    let e = write_mesh(&bad, Positions::F32(&pts), None, None, None, &[[0, 1, 3]]).unwrap_err();
    assert!(e.to_string().contains("face index 3 out of range"));
    assert!(!bad.exists());
}

#[test]
fn any_property_order_types_and_extra_elements() {
    // Big endian, an unknown element with lists first, properties in odd order and types,
    // polygons with 4 vertices, `vertex_index` spelling, ushort list counts.
    let mut b = Vec::new();
    b.extend_from_slice(
        b"ply\nformat binary_big_endian 1.0\ncomment odd\nelement material 2\nproperty list uint short ids\nproperty uchar flag\n\
element vertex 4\nproperty uchar red\nproperty double z\nproperty short tag\nproperty float y\nproperty int x\nproperty float intensity\n\
element face 1\nproperty list ushort uint vertex_index\nend_header\n",
    );
    // material rows: [2: 7, 8] flag 1 ; [0:] flag 0
    b.extend_from_slice(&2u32.to_be_bytes());
    b.extend_from_slice(&7i16.to_be_bytes());
    b.extend_from_slice(&8i16.to_be_bytes());
    b.push(1);
    b.extend_from_slice(&0u32.to_be_bytes());
    b.push(0);
    for i in 0..4 {
        b.push(200);
        b.extend_from_slice(&(0.5f64 * i as f64).to_be_bytes());
        b.extend_from_slice(&(-3i16).to_be_bytes());
        b.extend_from_slice(&(i as f32 * 2.0).to_be_bytes());
        b.extend_from_slice(&(i - 1i32).to_be_bytes());
        b.extend_from_slice(&(0.25f32).to_be_bytes());
    }
    b.extend_from_slice(&4u16.to_be_bytes());
    for v in [0u32, 1, 2, 3] {
        b.extend_from_slice(&v.to_be_bytes());
    }
    let d = parse_ply(&b, Path::new("odd.ply")).unwrap();
    assert_eq!(
        d.points,
        vec![
            [-1.0, 0.0, 0.0],
            [0.0, 2.0, 0.5],
            [1.0, 4.0, 1.0],
            [2.0, 6.0, 1.5]
        ]
    );
    assert_eq!(d.faces, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(d.attributes, vec![("intensity".to_string(), vec![0.25; 4])]);
    assert!(d.normals.is_none());
}

#[test]
fn ascii_with_crlf_comments_and_stray_header_lines() {
    let text = "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info num_cols 2\r\nobj_info num_rows 1\r\nbye\r\nelement vertex 2\r\n\
property float x\r\nproperty float y\r\nproperty float z\r\nproperty float nx\r\nproperty float ny\r\nproperty float nz\r\n\
element range_grid 2\r\nproperty list uchar int vertex_indices\r\nend_header\r\n1 2 3 0 0 1\r\n4 5 6 0 1 0\r\n1 1\r\n1 0\r\n";
    let d = parse_ply(text.as_bytes(), Path::new("crlf.ply")).unwrap();
    assert_eq!(d.points, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
    assert_eq!(d.normals.unwrap()[1], [0.0, 1.0, 0.0]);
    assert_eq!(d.grid.unwrap().cells, vec![1, 0]);
    assert_eq!(d.unknown_header_lines, vec![(6, "bye".to_string())]);
}

#[test]
fn camera_element_gives_the_scanner_position_in_every_encoding() {
    use rangefuse::io::ply::PlyCamera;
    let dir = tempfile::tempdir().unwrap();
    let pts: Vec<[f32; 3]> = vec![[0.0, 0.0, -1.0], [0.1, 0.0, -1.0], [0.0, 0.1, -1.0]];
    let grid = Grid {
        width: 2,
        height: 2,
        cells: vec![0, 1, 2, Grid::HOLE],
    };
    for enc in [
        Encoding::Ascii,
        Encoding::BinaryLittleEndian,
        Encoding::BinaryBigEndian,
    ] {
        let path = dir.path().join("c.ply");
        let mut out = PlyOutput::points(Positions::F32(&pts));
        out.grid = Some(&grid);
        let mut cam = PlyCamera::at_origin(500.0, [1.0, 1.0], [2, 2]);
        cam.position = [0.5, -0.25, 2.0];
        out.camera = Some(cam);
        out.obj_info = vec!["is_mesh 0".into()];
        write_ply(&path, &out, enc).unwrap();
        let d = read_ply(&path).unwrap();
        assert_eq!(d.viewpoint, Some([0.5, -0.25, 2.0]), "{enc:?}");
        assert_eq!(d.grid.as_ref().unwrap().cells, grid.cells);
        assert_eq!(d.points.len(), 3);
        // The loader takes it as the scanner's position (with the scan's transform).
        let set = rangefuse::load(
            &[path],
            &rangefuse::LoadOptions::default(),
            &rangefuse::NoProgress,
        )
        .unwrap();
        assert_eq!(
            set.range_maps[0].viewpoint,
            Some(rangefuse::Viewpoint::Position([0.5, -0.25, 2.0]))
        );
    }
    // A placeholder camera (zero axes) is ignored: the grid's direction convention holds.
    let text = "ply\nformat ascii 1.0\nobj_info num_cols 1\nobj_info num_rows 1\nelement camera 1\nproperty float view_px\nproperty float view_py\nproperty float view_pz\nproperty float x_axisx\nproperty float x_axisy\nproperty float x_axisz\nproperty float y_axisx\nproperty float y_axisy\nproperty float y_axisz\nproperty float z_axisx\nproperty float z_axisy\nproperty float z_axisz\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement range_grid 1\nproperty list uchar int vertex_indices\nend_header\n1 2 3 0 0 0 0 0 0 0 0 0\n0 0 0\n1 0\n";
    let d = parse_ply(text.as_bytes(), Path::new("p.ply")).unwrap();
    assert_eq!(d.viewpoint, None);
    let d = parse_ply(
        text.replace("1 2 3 0 0 0 0 0 0 0 0 0", "1 2 3 1 0 0 0 1 0 0 0 1")
            .as_bytes(),
        Path::new("p.ply"),
    )
    .unwrap();
    assert_eq!(d.viewpoint, Some([1.0, 2.0, 3.0]));
}
