//! Time of the global registration's solve ([`solve_poses`], sparse Cholesky) against
//! the dense reference ([`solve_poses_dense`], truncated eigen-decomposition) on
//! synthetic pose graphs (`tests/common/pose_graph.rs`: a grid of patches, each
//! misplaced by up to 0.6 degrees and 0.01 per axis, 24 virtual point pairs per
//! neighbouring pair, the first range map held), printed as a Markdown table. Run by
//! `bench/pose_graph.sh`.
//!
//! ```text
//! cargo run --release -p rangefuse --example bench_pose_graph -- [--sizes 100,1000,3000]
//!     [--dense-max 500] [--iterations 8] [--runs 3]
//! ```
//!
//! Each figure is the median of `--runs` whole solves (`--iterations` Gauss-Newton
//! steps each, as the registration's `align` asks for 8), in seconds; the dense
//! reference only up to `--dense-max` range maps (its memory is `(6 n)^2` values and
//! its time grows as `n^3`: 1,000 range maps take minutes per iteration), once. The
//! worst point error after the solve (the largest distance between where the solve
//! and the truth put a pair's point, in patch sizes) is printed beside the time, and
//! the share of the CPU that other processes used while it ran.

#[path = "common/cpu.rs"]
mod cpu;
#[path = "../tests/common/pose_graph.rs"]
mod synthetic;

use rangefuse::register::{solve_poses, solve_poses_dense, Motion, PointPairs};
use std::time::Instant;

type Solver = fn(usize, &[PointPairs], &[bool], usize) -> Option<Vec<Motion>>;

fn main() {
    let mut sizes = vec![100usize, 1000, 3000];
    let mut dense_max = 500usize;
    let mut iterations = 8usize;
    let mut runs = 3usize;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut k = 0;
    while k < args.len() {
        let value = args.get(k + 1).cloned().unwrap_or_default();
        match args[k].as_str() {
            "--sizes" => sizes = value.split(',').filter_map(|v| v.parse().ok()).collect(),
            "--dense-max" => dense_max = value.parse().expect("--dense-max N"),
            "--iterations" => iterations = value.parse().expect("--iterations N"),
            "--runs" => runs = value.parse().expect("--runs N"),
            _ => {
                eprintln!("usage: bench_pose_graph [--sizes 100,1000,3000] [--dense-max N] [--iterations N] [--runs N]");
                std::process::exit(2);
            }
        }
        k += 2;
    }
    println!("| range maps | pairs | point pairs | solver | seconds (median of runs) | min | max | worst point error | others' CPU |");
    println!("|---:|---:|---:|---|---:|---:|---:|---:|---:|");
    for &n in &sizes {
        let s = synthetic::grid(n, 24, 0.01, 0.01, 0.0, 22);
        let mut held = vec![false; n];
        held[0] = true;
        let points: usize = s.pairs.iter().map(|p| p.pa.len()).sum();
        let solvers: [(&str, Solver, usize); 2] = [
            ("sparse (faer Cholesky, damped)", solve_poses, runs),
            ("dense (truncated eigen)", solve_poses_dense, 1),
        ];
        for (name, solve, reps) in solvers {
            if name.starts_with("dense") && n > dense_max {
                println!("| {n} | {} | {points} | {name} | not run (above --dense-max {dense_max}) | | | | |", s.pairs.len());
                continue;
            }
            let mut times = Vec::new();
            let mut error = f64::NAN;
            let before = cpu::CpuSnapshot::take();
            for _ in 0..reps {
                let t = Instant::now();
                let g = solve(n, &s.pairs, &held, iterations);
                times.push(t.elapsed().as_secs_f64());
                error = g.map_or(f64::NAN, |g| synthetic::worst_error(&s, &g));
            }
            let others = before
                .zip(cpu::CpuSnapshot::take())
                .and_then(|(a, b)| a.others_share(&b))
                .map_or("?".into(), |v| format!("{:.0} %", 100.0 * v));
            times.sort_by(f64::total_cmp);
            println!(
                "| {n} | {} | {points} | {name} | {:.3} | {:.3} | {:.3} | {error:.2e} | {others} |",
                s.pairs.len(),
                times[times.len() / 2],
                times[0],
                times[times.len() - 1]
            );
        }
    }
}
