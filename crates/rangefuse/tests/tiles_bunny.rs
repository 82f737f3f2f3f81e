//! The tiled path on the real bunny: with a memory limit that forces many tiles it gives
//! the in-core mesh (issue 7's first acceptance point).

mod common;
#[path = "common/tiled.rs"]
mod tiled;

use rangefuse::metrics::{check_mesh, MeshView};
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{
    reconstruct, reconstruct_out_of_core, reconstruct_tiled, OutOfCoreParams, ReconstructOptions,
    ReconstructParams, TileParams, VoxelSize, WorkDir,
};
use rangefuse::{load, LoadOptions, NoProgress};
use tiled::{assert_same_file, boundary_edges, out_of_core_writes_the_bytes_of};

#[test]
fn tiled_bunny_is_the_in_core_bunny() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    // A coarser voxel than the default keeps the test short; the seams do not care.
    let params = ReconstructParams {
        voxel: VoxelSize::Spacings(2.0),
        ..Default::default()
    };
    let (a, ra) = reconstruct(&set, &params, &NoProgress).unwrap();
    let tiles = TileParams {
        memory_limit: 12_000_000,
        tile_bricks: None,
    };
    let (b, rb) = reconstruct_tiled(&set, &params, &tiles, &NoProgress).unwrap();
    println!(
        "in-core: {} vertices, {} faces, {} corners; tiled: {} tiles ({} with faces) of {} bricks, halo {:.5}, largest {} samples, estimate {} bytes, {} corners, {} seam vertices, {} mismatched",
        a.num_vertices(),
        a.num_faces(),
        ra.corners,
        rb.tiles,
        rb.tiles_with_faces,
        rb.tile_bricks,
        rb.halo,
        rb.max_tile_samples,
        rb.estimated_bytes,
        rb.corners,
        rb.merge.seam_vertices,
        rb.merge.mismatched
    );
    assert!(rb.tiles_with_faces >= 8, "{} tiles", rb.tiles_with_faces);
    assert!(rb.merge.seam_vertices > 1000);
    assert_eq!(rb.merge.mismatched, 0);
    assert!(a.num_faces() > 100_000);
    assert_eq!(a.num_vertices(), b.num_vertices());
    let mut worst = 0.0f64;
    for (p, q) in a.vertices.iter().zip(&b.vertices) {
        for k in 0..3 {
            let d = (p[k] as f64 - q[k] as f64).abs() / (p[k].abs().max(1e-3) as f64);
            worst = worst.max(d);
        }
    }
    assert!(worst <= 1e-6, "worst relative difference {worst}");
    assert_same_file(&set, &a, &b);
    // Both split the same non-manifold vertices, into the same copies.
    assert_eq!(ra.split, rb.merge.split);
    for m in [&a, &b] {
        let t = check_mesh(&MeshView::new(&m.vertices, &m.faces)).unwrap();
        assert!(t.is_manifold(), "{t:?}");
    }
    let (ea, eb) = (boundary_edges(&a), boundary_edges(&b));
    println!("boundary edges: {} in-core, {} tiled", ea.len(), eb.len());
    assert_eq!(ea, eb);

    // Out of core: streamed range map by range map into tile files, then restarted.
    let dir = tempfile::tempdir().unwrap();
    let work = WorkDir::new(&dir.path().join("work"));
    let out = dir.path().join("bunny.ply");
    // The same tiles; a budget that holds each range map (refused otherwise). The
    // out-of-core path takes options: the in-core voxel in world units (written in
    // the shortest round-trip form, so the same bits) is the voxel of 2 spacings.
    let mut options = ReconstructOptions::new();
    // The library's fixed h, as the in-core run's (the options' default is auto).
    options.set("smoothing", "1.5").unwrap();
    options.set("voxel", &ra.voxel.to_string()).unwrap();
    let ooc = OutOfCoreParams {
        options,
        tiles: TileParams {
            memory_limit: 64_000_000,
            tile_bricks: Some(rb.tile_bricks),
        },
        ..Default::default()
    };
    let inputs = [common::demo_conf()];
    let rc = reconstruct_out_of_core(&inputs, &ooc, &work, &out, Default::default(), &NoProgress)
        .unwrap();
    println!(
        "out of core: {} tiles, {} run, largest {} samples, {} vertices, {} faces",
        rc.plan.stored.plan.tiles.len(),
        rc.tiles_run,
        rc.max_tile_samples,
        rc.merge.mesh_vertices,
        rc.merge.mesh_faces
    );
    assert!(!rc.plan.reused);
    assert_eq!(rc.tiles_reused, 0);
    assert_eq!(rc.plan.stored.plan.tiles.len(), rb.tiles);
    assert_eq!(rc.merge.mismatched, 0);
    assert_eq!(rc.merge.seam_vertices, rb.merge.seam_vertices);
    assert_eq!(
        (rc.merge.mesh_vertices, rc.merge.mesh_faces),
        (a.num_vertices(), a.num_faces())
    );
    // The streamed merge writes the bytes of the in-core mesh.
    assert_eq!(set.origin, rc.plan.stored.scan_origin);
    tiled::assert_streamed_is(&set, &a, &out);
    let bytes = std::fs::read(&out).unwrap();
    let c = rangefuse::io::ply::read_ply(&out).unwrap();
    assert_eq!(c.points.len(), a.num_vertices());
    assert_eq!(c.faces.len(), a.num_faces());
    // A run that stopped after some tiles: three tiles' meshes are gone.
    let with_faces: Vec<usize> = (0..rc.plan.stored.plan.tiles.len())
        .filter(|&i| std::fs::metadata(work.mesh(i)).unwrap().len() > 100)
        .take(3)
        .collect();
    for &i in &with_faces {
        std::fs::remove_file(work.mesh(i)).unwrap();
    }
    let rd = reconstruct_out_of_core(&inputs, &ooc, &work, &out, Default::default(), &NoProgress)
        .unwrap();
    assert!(rd.plan.reused);
    assert_eq!(rd.tiles_run, 3);
    assert_eq!(rd.tiles_reused, rc.plan.stored.plan.tiles.len() - 3);
    assert!(std::fs::read(&out).unwrap() == bytes);
}

#[test]
fn tiled_path_refuses_tiny_limits() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    set.range_maps.truncate(1);
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    // (Adaptive support runs in the tiled path: tests/tiles_adaptive.rs.)
    let tiny = TileParams {
        memory_limit: 1000,
        tile_bricks: None,
    };
    let e = reconstruct_tiled(&set, &ReconstructParams::default(), &tiny, &NoProgress).unwrap_err();
    assert!(e.to_string().contains("memory limit"), "{e}");
    assert!(!e.to_string().contains('\n'));
}

/// A coarse resolution (100 cells, 3.2 spacings), where h follows the voxel (0.75 voxel,
/// docs/design.md section 8): the tiled path and the out-of-core path, which measures the
/// resolution's voxel on the spooled samples before the filter pass, give the in-core
/// mesh, bit for bit.
#[test]
fn tiled_bunny_at_a_coarse_resolution_is_the_in_core_bunny() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let params = ReconstructParams {
        voxel: VoxelSize::Resolution(100),
        ..Default::default()
    };
    let (a, ra) = reconstruct(&set, &params, &NoProgress).unwrap();
    assert!(ra.h > 2.0 * ra.spacing, "h {} spacing {}", ra.h, ra.spacing);
    let tiles = TileParams {
        memory_limit: 12_000_000,
        tile_bricks: Some(2),
    };
    let (b, rb) = reconstruct_tiled(&set, &params, &tiles, &NoProgress).unwrap();
    println!(
        "in-core: {} faces, h {:.6}; tiled: {} tiles ({} with faces), {} seam vertices",
        a.num_faces(),
        ra.h,
        rb.tiles,
        rb.tiles_with_faces,
        rb.merge.seam_vertices
    );
    assert!(rb.tiles_with_faces >= 8, "{} tiles", rb.tiles_with_faces);
    assert_eq!(rb.merge.mismatched, 0);
    assert_same_file(&set, &a, &b);

    let dir = tempfile::tempdir().unwrap();
    let work = WorkDir::new(&dir.path().join("work"));
    let out = dir.path().join("bunny.ply");
    let mut options = ReconstructOptions::new();
    // The library's fixed h, as the in-core run's (the options' default is auto).
    options.set("smoothing", "1.5").unwrap();
    options.set("resolution", "100").unwrap();
    let ooc = OutOfCoreParams {
        options,
        tiles: TileParams {
            memory_limit: 64_000_000,
            tile_bricks: Some(2),
        },
        ..Default::default()
    };
    let rc = reconstruct_out_of_core(
        &[common::demo_conf()],
        &ooc,
        &work,
        &out,
        Default::default(),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(rc.plan.stored.h, ra.h);
    assert_eq!(rc.plan.stored.plan.tiles.len(), rb.tiles);
    assert_eq!(rc.merge.mismatched, 0);
    let c = rangefuse::io::ply::read_ply(&out).unwrap();
    let world: Vec<[f64; 3]> = a.vertices.iter().map(|v| set.to_world(*v)).collect();
    let read: Vec<[f64; 3]> = c
        .points
        .iter()
        .map(|p| p.map(|x| x as f32 as f64))
        .collect();
    let expected: Vec<[f64; 3]> = world.iter().map(|p| p.map(|x| x as f32 as f64)).collect();
    assert_eq!(read, expected, "positions");
    assert_eq!(c.faces, a.faces, "the in-core triangles, in order");
    tiled::assert_streamed_is(&set, &a, &out);
}

/// The one-pass operator (IMLS) with the percentile trim, in memory and out of core:
/// the in-core vertices bit for bit (positions, normals, quality, in order), the same
/// triangles, the same trim (threshold and counts); the streamed merge writes the bytes
/// of the in-memory tiled mesh.
#[test]
fn tiled_bunny_with_imls_and_the_trim_is_the_in_core_bunny() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let mut options = ReconstructOptions::new();
    // The library's fixed h, as the in-core run's (the options' default is auto).
    options.set("smoothing", "1.5").unwrap();
    for (k, v) in [("operator", "imls"), ("trim", "5")] {
        options.set(k, v).unwrap();
    }
    let mut params = options.build().unwrap().params;
    params.voxel = VoxelSize::Spacings(2.0);
    let (a, ra) = reconstruct(&set, &params, &NoProgress).unwrap();
    let trim = ra.cleanup.trim.unwrap();
    assert!(trim.faces_removed > 1000, "{trim:?}");
    let tiles = TileParams {
        memory_limit: 12_000_000,
        tile_bricks: Some(4),
    };
    let (b, rb) = reconstruct_tiled(&set, &params, &tiles, &NoProgress).unwrap();
    println!(
        "imls, trim 5: in-core {} vertices, {} faces ({} faces trimmed at {}); tiled {} tiles, {} seam vertices",
        a.num_vertices(),
        a.num_faces(),
        trim.faces_removed,
        trim.threshold,
        rb.tiles,
        rb.merge.seam_vertices
    );
    assert!(rb.tiles_with_faces >= 8, "{} tiles", rb.tiles_with_faces);
    assert_eq!(rb.merge.mismatched, 0);
    assert_eq!(rb.merge.trim, Some(trim));
    assert_same_file(&set, &a, &b);
    assert_eq!(ra.split, rb.merge.split);

    options.set("voxel", &ra.voxel.to_string()).unwrap();
    let rc = out_of_core_writes_the_bytes_of(&set, options, &a, 4);
    assert_eq!(rc.cleanup.trim, Some(trim));
}

#[test]
fn tiled_bunny_with_rimls_is_the_in_core_bunny() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let mut options = ReconstructOptions::new();
    // The library's fixed h, as the in-core run's (the options' default is auto).
    options.set("smoothing", "1.5").unwrap();
    for (k, v) in [("operator", "rimls"), ("sigma_r", "0.8")] {
        options.set(k, v).unwrap();
    }
    let mut params = options.build().unwrap().params;
    params.voxel = VoxelSize::Spacings(2.0);
    let (a, ra) = reconstruct(&set, &params, &NoProgress).unwrap();
    let tiles = TileParams {
        memory_limit: 12_000_000,
        tile_bricks: Some(4),
    };
    let (b, rb) = reconstruct_tiled(&set, &params, &tiles, &NoProgress).unwrap();
    println!(
        "rimls: in-core {} vertices, {} faces; tiled {} tiles, {} seam vertices",
        a.num_vertices(),
        a.num_faces(),
        rb.tiles,
        rb.merge.seam_vertices
    );
    assert!(a.num_faces() > 100_000);
    assert!(rb.tiles_with_faces >= 8, "{} tiles", rb.tiles_with_faces);
    assert!(rb.merge.seam_vertices > 1000);
    assert_eq!(rb.merge.mismatched, 0);
    assert_same_file(&set, &a, &b);
    assert_eq!(ra.split, rb.merge.split);

    // Out of core, the operator and its parameter through the plan file.
    options.set("voxel", &ra.voxel.to_string()).unwrap();
    out_of_core_writes_the_bytes_of(&set, options, &a, 4);
}
