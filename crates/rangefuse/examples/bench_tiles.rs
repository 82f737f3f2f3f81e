//! Whole-pipeline benchmark of the out-of-core path against the in-core one on a
//! synthetic campaign: range maps of a sphere of radius 0.1 with seeded radial noise,
//! each a cap seen from one of a spiral of directions, about one million samples per
//! range map, written as PLY with normals.
//!
//! ```text
//! cargo run --profile test -p rangefuse --example bench_tiles -- gen DIR 3000000
//! cargo run --profile test -p rangefuse --example bench_tiles -- incore DIR
//! cargo run --profile test -p rangefuse --example bench_tiles -- tiled DIR 1GB
//! ```
//!
//! Each run is its own process, so that its peak resident memory (Linux `VmHWM`) is its
//! own. Figures: `bench/results/tiles-2026-12-13.md`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rangefuse::io::ply::{write_points, Positions};
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{
    reconstruct, reconstruct_out_of_core, OutOfCoreParams, ReconstructParams, TileParams,
    VoxelSize, WorkDir,
};
use rangefuse::random::Stream;
use rangefuse::{load, LoadOptions, NoProgress};

const RADIUS: f64 = 0.1;
const PER_MAP: usize = 1_000_000;

fn peak_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |k| k / 1024.0)
}

fn normalize(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|x| x / l)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Writes `ceil(total / PER_MAP)` range maps (at least 3) to `dir`.
fn generate(dir: &Path, total: usize) {
    std::fs::create_dir_all(dir).unwrap();
    let maps = total.div_ceil(PER_MAP).max(3);
    let per = total / maps;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for m in 0..maps {
        // Viewing directions on a Fibonacci spiral.
        let y = 1.0 - 2.0 * (m as f64 + 0.5) / maps as f64;
        let r = (1.0 - y * y).sqrt();
        let d = [
            r * (golden * m as f64).cos(),
            y,
            r * (golden * m as f64).sin(),
        ];
        let up = if d[1].abs() < 0.9 {
            [0.0, 1.0, 0.0]
        } else {
            [1.0, 0.0, 0.0]
        };
        let e1 = normalize(cross(d, up));
        let e2 = cross(d, e1);
        // A cap of half-angle 60 degrees: a square grid on the tangent plane, side
        // 2 tan(60), about pi/4 of it inside the cap.
        let side = 2.0 * 3f64.sqrt();
        let n = ((per as f64 / std::f64::consts::FRAC_PI_4).sqrt()).ceil() as usize;
        let mut pts = Vec::with_capacity(per);
        let mut nrm = Vec::with_capacity(per);
        for j in 0..n {
            for i in 0..n {
                let u = (i as f64 / (n - 1) as f64 - 0.5) * side;
                let v = (j as f64 / (n - 1) as f64 - 0.5) * side;
                if u * u + v * v > 3.0 {
                    continue;
                }
                let dir = normalize([0, 1, 2].map(|a| d[a] + u * e1[a] + v * e2[a]));
                let rr = RADIUS
                    * (1.0 + 2e-4 * (Stream::new(7, &[m as u64]).unit(pts.len() as u64) - 0.5));
                pts.push(dir.map(|x| (x * rr) as f32));
                nrm.push(dir.map(|x| x as f32));
            }
        }
        let path = dir.join(format!("map{m:03}.ply"));
        write_points(&path, Positions::F32(&pts), Some(&nrm), &[]).unwrap();
        println!("{}: {} samples", path.display(), pts.len());
    }
}

fn inputs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ply"))
        .collect();
    v.sort();
    v
}

fn parse_size(s: &str) -> u64 {
    let l = s.to_ascii_uppercase();
    let (num, scale) = if let Some(n) = l.strip_suffix("GB") {
        (n, 1e9)
    } else if let Some(n) = l.strip_suffix("MB") {
        (n, 1e6)
    } else {
        (l.as_str(), 1.0)
    };
    (num.parse::<f64>().unwrap() * scale) as u64
}

/// Voxel 2 spacings (a quarter of the default's corners) keeps the runs short.
fn params() -> ReconstructParams {
    ReconstructParams {
        voxel: VoxelSize::Spacings(2.0),
        ..Default::default()
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = PathBuf::from(&args[1]);
    match args[0].as_str() {
        "gen" => generate(&dir, args[2].parse().unwrap()),
        "incore" => {
            let t = Instant::now();
            let mut set = load(&inputs(&dir), &LoadOptions::default(), &NoProgress).unwrap();
            estimate_all(&mut set, &NormalParams::default(), &NoProgress);
            let (mesh, r) = reconstruct(&set, &params(), &NoProgress).unwrap();
            let s = t.elapsed().as_secs_f64();
            println!(
                "incore samples {} faces {} seconds {:.1} s_per_M {:.2} peak_MiB {:.0}",
                r.samples,
                mesh.num_faces(),
                s,
                s / (r.samples as f64 / 1e6),
                peak_mib()
            );
        }
        "tiled" => {
            let limit = parse_size(&args[2]);
            let work = dir.with_extension("work");
            let out = dir.with_extension("tiled.ply");
            let p = OutOfCoreParams {
                tiles: TileParams {
                    memory_limit: limit,
                    tile_bricks: None,
                },
                reconstruct: params(),
                ..Default::default()
            };
            let t = Instant::now();
            let (mesh, r) =
                reconstruct_out_of_core(&inputs(&dir), &p, &WorkDir::new(&work), &out, &NoProgress)
                    .unwrap();
            let s = t.elapsed().as_secs_f64();
            let n = r.plan.stored.samples as f64;
            println!(
                "tiled limit {} samples {} faces {} tiles {} tile_bricks {} largest_tile_samples {} estimate_MiB {:.0} seconds {:.1} s_per_M {:.2} peak_MiB {:.0}",
                args[2],
                r.plan.stored.samples,
                mesh.num_faces(),
                r.plan.stored.plan.tiles.len(),
                r.plan.stored.plan.tile_bricks,
                r.max_tile_samples,
                r.plan.stored.plan.estimated_bytes as f64 / 1048576.0,
                s,
                s / (n / 1e6),
                peak_mib()
            );
            for (name, t) in &r.stages {
                println!("  {name:<10} {t:>8.1} s");
            }
            std::fs::remove_dir_all(&work).ok();
        }
        m => panic!("unknown mode {m}: gen, incore or tiled"),
    }
}
