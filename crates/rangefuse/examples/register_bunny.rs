//! Registration refinement on the real bunny (issue 13): the scans perturbed per scan by
//! 0.3 degrees and 0.5 mm (seeded), refined, and reconstructed; residuals between
//! overlapping scans and distances to Stanford's `bun_zipper.ply` for the registered,
//! perturbed and refined scans (and the perturbed ones with adaptive support, the
//! alternative that only tolerates the misalignment).
//!
//! Run: `cargo run --release -p rangefuse --example register_bunny [-- --seed N]`.
//! Measures against the bundled `data/bunny/reconstruction/bun_zipper.ply`.

use std::path::PathBuf;
use std::time::Instant;

use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{AdaptiveSupport, ReconstructParams};
use rangefuse::register::{align_with_weights, AlignParams, AlignReport};
use rangefuse::scan::{perturb, Perturbation};
use rangefuse::weights::{compute_weights, WeightParams};
use rangefuse::{load, LoadOptions, NoProgress, ScanSet};

#[path = "common/bunny_score.rs"]
mod bunny_score;
use bunny_score::Reference;

fn refine(set: &mut ScanSet, label: &str) -> AlignReport {
    let t = Instant::now();
    let w = compute_weights(set, &WeightParams::default(), &NoProgress);
    let tw = t.elapsed().as_secs_f64();
    let rep = align_with_weights(set, &w, &AlignParams::default(), &NoProgress).expect("align");
    println!(
        "{label}: weights {tw:.2} s, align {:.2} s ({} rounds, {} pairs); median pair residual {:.2} -> {:.2} um, mean {:.2} -> {:.2} um; largest motion {:.3} mm",
        rep.seconds,
        rep.rounds,
        rep.pairs.len(),
        rep.residual_before.median * 1e6,
        rep.residual_after.median * 1e6,
        rep.residual_before.mean * 1e6,
        rep.residual_after.mean * 1e6,
        rep.scans.iter().map(|s| s.displacement).fold(0.0, f64::max) * 1e3
    );
    for w in &rep.warnings {
        println!("  warning: {w}");
    }
    rep
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seed = args
        .iter()
        .position(|a| a == "--seed")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(2026u64);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let zipper = root.join("data/bunny/reconstruction/bun_zipper.ply");
    if !zipper.exists() {
        println!("SKIPPED: {} not found", zipper.display());
        return;
    }
    let mut set = load(
        &[root.join("data/bunny/bun.conf")],
        &LoadOptions::default(),
        &NoProgress,
    )
    .expect("load");
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let motion = Perturbation {
        rotation_deg: 0.3,
        translation: 0.0005,
        seed,
    };
    // Every scan but the first, which the refinement holds fixed: a registration is
    // defined up to one rigid motion of the whole, which the fixed scan sets.
    let mut perturbed = set.clone();
    perturb(&mut perturbed, &motion);
    perturbed.range_maps[0] = set.range_maps[0].clone();
    let mut refined = perturbed.clone();
    let mut registered_refined = set.clone();
    println!(
        "bunny: {} scans, {} samples; perturbation {} deg, {} mm, seed {seed}\n",
        set.range_maps.len(),
        set.num_samples(),
        motion.rotation_deg,
        motion.translation * 1e3
    );
    let base = refine(&mut registered_refined, "registered, refined");
    let rep = refine(&mut refined, "perturbed, refined");
    println!(
        "\nmedian pair residual: registered {:.2} um, perturbed {:.2} um, refined {:.2} um (ratio to registered {:.3})\n",
        base.residual_before.median * 1e6,
        rep.residual_before.median * 1e6,
        rep.residual_after.median * 1e6,
        rep.residual_after.median / base.residual_before.median
    );
    println!("| pair | overlap | registered um | perturbed um | refined um | status |");
    println!("|---|---:|---:|---:|---:|---|");
    for (p, b) in rep.pairs.iter().zip(&base.pairs) {
        let um = |r: Option<rangefuse::register::ResidualSummary>| {
            r.map_or(f64::NAN, |r| r.median * 1e6)
        };
        let same = (b.a, b.b) == (p.a, p.b);
        println!(
            "| {} - {} | {:.2} | {} | {:.2} | {:.2} | {:?} |",
            set.range_maps[p.a].name,
            set.range_maps[p.b].name,
            p.overlap,
            if same {
                format!("{:.2}", um(b.before))
            } else {
                "-".into()
            },
            um(p.before),
            um(p.after),
            p.status
        );
    }
    let reference = Reference::read(&zipper);
    println!("\ndistances in mm against bun_zipper (from the vertices and 200,000 samples per side, as in the reconstruction benchmark); far05 = our vertices farther than 0.5 mm\n");
    println!("| scans | time s | triangles | acc median | acc p95 | comp median | comp p95 | chamfer | far05 |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    let adaptive = ReconstructParams {
        adaptive: Some(AdaptiveSupport::default()),
        ..Default::default()
    };
    for (label, s, p) in [
        ("registered", &set, ReconstructParams::default()),
        ("perturbed", &perturbed, ReconstructParams::default()),
        ("perturbed, adaptive support", &perturbed, adaptive),
        ("perturbed, refined", &refined, ReconstructParams::default()),
    ] {
        let r = reference.score(s, &p);
        let c = &r.comparison;
        println!(
            "| {label} | {:.1} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
            r.secs,
            r.triangles,
            c.accuracy.median * 1e3,
            c.accuracy.p95 * 1e3,
            c.completeness.median * 1e3,
            c.completeness.p95 * 1e3,
            c.chamfer * 1e3,
            r.far05
        );
    }
}
