//! How far the raw aligned bunny scans lie from Stanford's own reconstruction
//! (`bun_zipper.ply`): the exact distance of every scan sample to the zipper's
//! triangles, per scan and overall, and the consistency report of the zipper mesh.
//!
//! This is the noise floor a reconstruction from these scans is measured against.
//!
//! Run: `cargo run --release -p rangefuse --example scan_accuracy`
//! Measures against `data/bunny/reconstruction/bun_zipper.ply` (Stanford's reconstruction, bundled).

use std::path::PathBuf;
use std::time::Instant;

use rangefuse::io::ply::read_ply;
use rangefuse::metrics::{compare_points, DistanceStats, MeshDistance, MeshReport};
use rangefuse::{load, parallel, LoadOptions, NoProgress};

/// Samples farther than this (metres) count as far: 1 mm, about two sample spacings.
const FAR: f64 = 1e-3;

fn row(name: &str, s: &DistanceStats) {
    println!(
        "{:>9} {:>7} {:>7.4} {:>7.4} {:>7.4} {:>7.4} {:>7.4} {:>7.3} {:>7.3}",
        name,
        s.count,
        s.mean * 1e3,
        s.median * 1e3,
        s.p90 * 1e3,
        s.p95 * 1e3,
        s.p99 * 1e3,
        s.max * 1e3,
        s.far_fraction * 100.0
    );
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let zipper = root.join("data/bunny/reconstruction/bun_zipper.ply");
    if !zipper.exists() {
        println!("SKIPPED: {} not found", zipper.display());
        return;
    }
    let reference = read_ply(&zipper).expect("reference");
    let set = load(
        &[root.join("data/bunny/bun.conf")],
        &LoadOptions::default(),
        &NoProgress,
    )
    .expect("bunny scans");
    let points: Vec<[f64; 3]> = set
        .range_maps
        .iter()
        .flat_map(|rm| rm.points.iter().map(|p| set.to_world(*p)))
        .collect();

    let report = MeshReport::new(&reference).expect("zipper mesh");
    println!("bun_zipper.ply: {report:?}");

    // The one-off comparison, timed end to end (hierarchy build plus queries).
    let t = Instant::now();
    let overall = compare_points(&points, &reference, Some(FAR)).expect("comparison");
    let secs = t.elapsed().as_secs_f64();
    println!(
        "{} scan samples against {} triangles: {:.3} s ({:.2} M points/s, {} threads)",
        points.len(),
        reference.faces.len(),
        secs,
        points.len() as f64 / secs / 1e6,
        parallel::current_threads()
    );

    let t = Instant::now();
    let md = MeshDistance::new(&reference).expect("reference");
    println!(
        "  of which hierarchy build {:.3} s",
        t.elapsed().as_secs_f64()
    );

    println!("distance of the scan samples to bun_zipper.ply (mm; far = over 1 mm, %)");
    println!(
        "{:>9} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}",
        "scan", "samples", "mean", "median", "p90", "p95", "p99", "max", "far"
    );
    for rm in &set.range_maps {
        let pts: Vec<[f64; 3]> = rm.points.iter().map(|p| set.to_world(*p)).collect();
        row(
            &rm.name,
            &DistanceStats::from_distances(&md.distances(&pts), FAR),
        );
    }
    row("all", &overall);
}
