//! The misalignment measure and the adaptive support (issue 5): speed of the measure on
//! the real bunny and on a 1M-sample synthetic set, and the reconstruction of the real
//! bunny scans perturbed by a small rigid motion each, with fixed and adaptive support,
//! against Stanford's own reconstruction (`bun_zipper.ply`).
//!
//! Run: `cargo run --release -p rangefuse --example misalignment [-- --quick] [--seeds 1,2,3]`
//! (`--quick`: only the default adaptive setting; `--seeds`: the perturbation seeds, one
//! perturbed campaign each, default 1). The bunny parts need `../shared/data` and are
//! skipped without it.

use std::path::PathBuf;
use std::time::Instant;

use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::parallel;
use rangefuse::pipeline::{AdaptiveSupport, ReconstructParams};
use rangefuse::scan::{perturb, Perturbation};
use rangefuse::weights::{misalignment, MisalignParams};
use rangefuse::{load, Grid, LoadOptions, NoProgress, RangeMap, ScanSet, Viewpoint};

#[path = "common/bunny_score.rs"]
mod bunny_score;
use bunny_score::Reference;

fn percentiles(v: &[f32]) -> String {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let at = |q: f64| s[((s.len() - 1) as f64 * q) as usize] as f64 * 1e3;
    format!(
        "p10 {:.4} median {:.4} p90 {:.4} p99 {:.4} max {:.4}",
        at(0.1),
        at(0.5),
        at(0.9),
        at(0.99),
        at(1.0)
    )
}

/// Best of `n` wall times of `f`, seconds.
fn best_of<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..n {
        let t = Instant::now();
        let v = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(v);
    }
    (best, out.unwrap())
}

/// Four overlapping wavy grid sheets of 500 x 500 samples (1M in all), each shifted a
/// little along its normal, with analytic normals.
fn synthetic() -> ScanSet {
    let s = 0.002f32;
    let mut set = ScanSet::default();
    for k in 0..4 {
        let (x0, y0) = ((k % 2) as f32 * 0.6, (k / 2) as f32 * 0.6);
        let dz = 0.001 * k as f32;
        let (w, h) = (500usize, 500usize);
        let mut pts = Vec::with_capacity(w * h);
        let mut nrm = Vec::with_capacity(w * h);
        for j in 0..h {
            for i in 0..w {
                let (x, y) = (x0 + i as f32 * s, y0 + j as f32 * s);
                let z = 0.05 * (3.0 * x).sin() * (2.0 * y).cos() + dz;
                let gx = 0.15 * (3.0 * x).cos() * (2.0 * y).cos();
                let gy = -0.1 * (3.0 * x).sin() * (2.0 * y).sin();
                let l = (gx * gx + gy * gy + 1.0).sqrt();
                pts.push([x, y, z]);
                nrm.push([-gx / l, -gy / l, 1.0 / l]);
            }
        }
        let mut rm = RangeMap::from_points(format!("sheet{k}"), pts);
        rm.normals = nrm;
        rm.grid = Some(Grid {
            width: w,
            height: h,
            cells: (0..(w * h) as u32).collect(),
        });
        rm.viewpoint = Some(Viewpoint::Direction([0.0, 0.0, 1.0]));
        set.range_maps.push(rm);
    }
    set
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let seeds: Vec<u64> = match args.iter().position(|a| a == "--seeds") {
        Some(i) => args
            .get(i + 1)
            .map(|v| {
                v.split(',')
                    .map(|x| x.trim().parse().expect("--seeds: integers"))
                    .collect()
            })
            .expect("--seeds needs a list, e.g. 1,2,3"),
        None => vec![1],
    };
    println!("threads: {}", parallel::current_threads());
    let params = MisalignParams::default();
    println!("measure parameters: {params:?}\n");

    let syn = synthetic();
    let (secs, m) = best_of(3, || {
        misalignment(&syn, 0.002, &params, &NoProgress).expect("measure")
    });
    println!(
        "synthetic: {} samples, measure {secs:.3} s (best of 3): {} measured, {} spread, {} leaf, {} nearest",
        syn.num_samples(),
        m.measured,
        m.spread,
        m.from_leaf,
        m.from_nearest
    );

    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let zipper = root.join("data/bunny/reconstruction/bun_zipper.ply");
    if !zipper.exists() {
        println!("SKIPPED the bunny: {} not found", zipper.display());
        return;
    }
    let mut set = load(
        &[root.join("data/bunny/bun.conf")],
        &LoadOptions::default(),
        &NoProgress,
    )
    .expect("demo");
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let spacing = 0.0005;
    let (secs, m) = best_of(3, || {
        misalignment(&set, spacing, &params, &NoProgress).expect("measure")
    });
    println!(
        "bunny as registered: {} samples, measure {secs:.3} s (best of 3); m in mm: {}",
        set.num_samples(),
        percentiles(&m.flat())
    );

    let mut campaigns = vec![("registered".to_string(), set.clone())];
    for &seed in &seeds {
        let motion = Perturbation {
            rotation_deg: 0.2,
            translation: 0.0003,
            seed,
        };
        let mut moved = set.clone();
        perturb(&mut moved, &motion);
        let m = misalignment(&moved, spacing, &params, &NoProgress).expect("measure");
        println!(
            "bunny perturbed ({} deg, {} mm, seed {}): m in mm: {}",
            motion.rotation_deg,
            motion.translation * 1e3,
            motion.seed,
            percentiles(&m.flat())
        );
        let label = if seeds.len() == 1 {
            "perturbed".to_string()
        } else {
            format!("perturbed, seed {seed}")
        };
        campaigns.push((label, moved));
    }
    println!();

    let reference = Reference::read(&zipper);
    let mut settings: Vec<(String, Option<AdaptiveSupport>)> = vec![
        ("fixed".into(), None),
        (
            "adaptive (default)".into(),
            Some(AdaptiveSupport::default()),
        ),
    ];
    if !quick {
        for (kappa, max_factor) in [(4.0, 2.0), (3.0, 3.0), (6.0, 2.0)] {
            settings.push((
                format!("adaptive kappa {kappa} max {max_factor} h"),
                Some(AdaptiveSupport {
                    kappa,
                    max_factor,
                    ..Default::default()
                }),
            ));
        }
    }
    println!("distances in mm against bun_zipper; far05 = our vertices farther than 0.5 mm\n");
    println!("| data | support | time s | triangles | widened | acc median | acc p95 | comp p95 | chamfer | far05 |");
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (data, s) in &campaigns {
        for (label, adaptive) in &settings {
            if data == "registered" && label.starts_with("adaptive kappa") {
                continue;
            }
            let p = ReconstructParams {
                adaptive: adaptive.clone(),
                ..Default::default()
            };
            let r = reference.score(s, &p);
            let c = &r.comparison;
            println!(
                "| {data} | {label} | {:.1} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
                r.secs,
                r.triangles,
                r.report.widened,
                c.accuracy.median * 1e3,
                c.accuracy.p95 * 1e3,
                c.completeness.p95 * 1e3,
                c.chamfer * 1e3,
                r.far05
            );
        }
    }
}
