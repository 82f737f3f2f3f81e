//! Adaptive support in the tiled path on the real bunny: the misalignment measure
//! computed block by block in the plan (out of core) and the tiles' halo and band
//! widened for the per-sample radii give the in-core mesh, and the in-core file byte
//! for byte.

mod common;
#[path = "common/tiled.rs"]
mod tiled;

use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{
    plan, reconstruct, reconstruct_out_of_core, reconstruct_tiled, OutOfCoreParams,
    ReconstructOptions, TileParams, VoxelSize, WorkDir,
};
use rangefuse::{load, LoadOptions, NoProgress};
use tiled::{assert_same_file, boundary_edges};

#[test]
fn tiled_bunny_with_adaptive_support_is_the_in_core_bunny() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let mut options = ReconstructOptions::new();
    // The library's fixed h, as the in-core run's (the options' default is auto).
    options.set("smoothing", "1.5").unwrap();
    options.set("adaptive", "true").unwrap();
    let mut params = options.build().unwrap().params;
    // A coarser voxel than the default keeps the test short; the seams do not care.
    params.voxel = VoxelSize::Spacings(2.0);
    let t = std::time::Instant::now();
    let (a, ra) = reconstruct(&set, &params, &NoProgress).unwrap();
    let in_core = t.elapsed().as_secs_f64();
    let m = ra.misalignment.as_ref().expect("adaptive support measures");
    let wide = ra.h_max > 1.0001 * ra.h;
    assert!(wide, "some sample has a radius wider than h");
    let tiles = TileParams {
        memory_limit: 12_000_000,
        tile_bricks: Some(4),
    };
    let t = std::time::Instant::now();
    let (b, rb) = reconstruct_tiled(&set, &params, &tiles, &NoProgress).unwrap();
    println!(
        "adaptive: in-core {} vertices, {} faces ({in_core:.1} s; h {:.4e}, h_max {:.4e}, measured {}, spread {}, leaf {}, nearest {}); \
         tiled {} tiles ({} with faces), {} seam vertices, {} mismatched, halo {:.4e}, largest tile {} samples, estimate {} bytes ({:.1} s)",
        a.num_vertices(),
        a.num_faces(),
        ra.h,
        ra.h_max,
        m.measured,
        m.spread,
        m.from_leaf,
        m.from_nearest,
        rb.tiles,
        rb.tiles_with_faces,
        rb.merge.seam_vertices,
        rb.merge.mismatched,
        rb.halo,
        rb.max_tile_samples,
        rb.estimated_bytes,
        t.elapsed().as_secs_f64()
    );
    assert!(a.num_faces() > 50_000);
    assert!(rb.tiles_with_faces >= 8, "{} tiles", rb.tiles_with_faces);
    assert!(rb.merge.seam_vertices > 1000);
    assert_eq!(rb.merge.mismatched, 0);
    assert_same_file(&set, &a, &b);
    assert_eq!(boundary_edges(&a), boundary_edges(&b));
    assert_eq!(ra.split, rb.merge.split);

    // Out of core: the measure block by block over the plan's spools (a memory limit
    // that makes several blocks), through the plan file.
    options.set("voxel", &ra.voxel.to_string()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let work = WorkDir::new(&dir.path().join("work"));
    let out = dir.path().join("bunny.ply");
    let ooc = OutOfCoreParams {
        options,
        tiles: TileParams {
            memory_limit: 20_000_000,
            tile_bricks: Some(4),
        },
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let rc = reconstruct_out_of_core(
        &[common::demo_conf()],
        &ooc,
        &work,
        &out,
        Default::default(),
        &NoProgress,
    )
    .unwrap();
    let p = &rc.plan;
    println!(
        "out of core: {} tiles, {} vertices, {} faces, seam vertices {}, h_max {:e} ({:.1} s); stages {:?}",
        p.stored.plan.tiles.len(),
        rc.merge.mesh_vertices,
        rc.merge.mesh_faces,
        rc.merge.seam_vertices,
        p.stored.h_max,
        t.elapsed().as_secs_f64(),
        p.stages
    );
    let mis = p.stored.misalignment.expect("the plan records the measure");
    println!("plan measure: {mis:?}");
    assert!(mis.blocks > 1, "several blocks: {mis:?}");
    assert_eq!(
        (mis.measured, mis.spread, mis.from_leaf, mis.from_nearest),
        (m.measured, m.spread, m.from_leaf, m.from_nearest),
        "the in-core figures"
    );
    assert_eq!(p.stored.h_max, ra.h_max as f32);
    assert_eq!(p.stored.plan.halo, rb.halo);
    assert!(rc.merge.seam_vertices > 1000);
    assert_eq!(
        (rc.merge.mesh_vertices, rc.merge.mesh_faces),
        (b.num_vertices(), b.num_faces())
    );
    // The bytes of the in-core file.
    tiled::assert_streamed_is(&set, &a, &out);
    // A plan of other measure parameters is another plan.
    let mut other = ooc.clone();
    other.options.set("misalign_seed", "3").unwrap();
    let again = plan(&[common::demo_conf()], &ooc, &work, &NoProgress).unwrap();
    assert!(again.reused);
    let fp = |o: &OutOfCoreParams| {
        rangefuse::pipeline::out_of_core::fingerprint(&[common::demo_conf()], o).unwrap()
    };
    assert_ne!(fp(&ooc), fp(&other));
}
