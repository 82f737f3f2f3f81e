//! How far real scan samples lie from the reference surface as a function of their
//! geodesic distance to the scan border: the evidence behind the default blend distance
//! of the geodesic weight (`WeightParams::blend`).
//!
//! Run: `cargo run --release -p rangefuse --example border_noise`
//! Measures against `data/bunny/reconstruction/bun_zipper.ply` (Stanford's reconstruction, bundled).

use std::path::PathBuf;

use rangefuse::io::ply::read_ply;
use rangefuse::metrics::MeshDistance;
use rangefuse::weights::{compute_weights, BorderMode, WeightParams};
use rangefuse::{load, LoadOptions, NoProgress};

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let zipper = root.join("data/bunny/reconstruction/bun_zipper.ply");
    if !zipper.exists() {
        println!("SKIPPED: {} not found", zipper.display());
        return;
    }
    let reference = read_ply(&zipper).expect("reference");
    let surface = MeshDistance::new(&reference).expect("reference");
    let set = load(
        &[root.join("data/bunny/bun.conf")],
        &LoadOptions::default(),
        &NoProgress,
    )
    .expect("demo");
    let ws = compute_weights(
        &set,
        &WeightParams {
            border: BorderMode::Topology,
            ..Default::default()
        },
        &NoProgress,
    );
    // Bins of geodesic distance in spacings: 0, 1, ..., 15, and 16+.
    let mut bins: Vec<Vec<f64>> = vec![Vec::new(); 17];
    for (rm, w) in set.range_maps.iter().zip(&ws) {
        for (i, p) in rm.points.iter().enumerate() {
            let g = w.geodesic[i] as f64 / w.spacing;
            let bin = if g.is_finite() {
                (g.floor() as usize).min(16)
            } else {
                16
            };
            let q = set.to_world(*p);
            let d = surface.distance(&q);
            bins[bin].push(d);
        }
    }
    println!("geodesic distance to the scan border (spacings) -> distance to bun_zipper.ply (mm)");
    println!(
        "{:>8} {:>9} {:>10} {:>10} {:>10}",
        "bin", "samples", "median", "mean", "p90"
    );
    for (b, v) in bins.iter_mut().enumerate() {
        if v.is_empty() {
            continue;
        }
        v.sort_by(|a, b| a.total_cmp(b));
        let label = if b == 16 {
            "16+".to_string()
        } else {
            format!("{b}-{}", b + 1)
        };
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        println!(
            "{:>8} {:>9} {:>10.4} {:>10.4} {:>10.4}",
            label,
            v.len(),
            v[v.len() / 2] * 1e3,
            mean * 1e3,
            v[v.len() * 9 / 10] * 1e3
        );
    }
}
