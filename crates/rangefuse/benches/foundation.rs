//! Criterion benchmarks of the foundation kernels, with throughput in samples per second
//! (criterion's "elem/s"), on fixed inputs:
//!
//! - `synthetic`: a deterministic (no randomness) range scan of the unit sphere seen
//!   from +z: a 320 x 320 raster with 72,928 samples and its grid, always available;
//! - `bunny`: the union of the 10 Stanford bunny scans (362,272 samples), when the data
//!   set is found (`$RANGEFUSE_BUNNY_CONF`, else `<repo>/data/bunny/bun.conf`, else
//!   `<repo>/../shared/data/stanford-bunny-range/bun.conf`); otherwise these benchmarks
//!   are skipped with a message.
//!
//! ```text
//! cargo bench -p rangefuse --bench foundation            # everything
//! cargo bench -p rangefuse --bench foundation -- knn     # names matching "knn"
//! ```
//!
//! Whole-pipeline figures (load vs raw read, 1 vs 2 threads, ...) come from the
//! `bench_foundation` example instead; see `bench/README.md`.

mod common;

use std::hint::black_box;
use std::time::Duration;

use common::bunny_conf;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use rangefuse::io::ply::{parse_ply, write_ply, Encoding, PlyOutput, Positions};
use rangefuse::normals::{estimate, NormalParams};
use rangefuse::spatial::{KdTree, KnnGraph};
use rangefuse::{load, Grid, LoadOptions, NoProgress, RangeMap, Viewpoint};

/// Neighbours per sample, as in `NormalParams::default()`.
const K: usize = 16;

/// A range scan of the unit sphere seen from +z, orthographic, `w` by `w` cells over
/// [-1.05, 1.05]^2; cells off the sphere are holes. Deterministic.
fn sphere_scan(w: usize) -> RangeMap {
    let mut pts = Vec::new();
    let mut cells = vec![Grid::HOLE; w * w];
    for r in 0..w {
        for c in 0..w {
            let x = (c as f64 + 0.5) / w as f64 * 2.1 - 1.05;
            let y = 1.05 - (r as f64 + 0.5) / w as f64 * 2.1;
            let z2 = 1.0 - x * x - y * y;
            if z2 > 0.0 {
                cells[r * w + c] = pts.len() as u32;
                pts.push([x as f32, y as f32, z2.sqrt() as f32]);
            }
        }
    }
    let mut rm = RangeMap::from_points("sphere", pts);
    rm.grid = Some(Grid {
        width: w,
        height: w,
        cells,
    });
    rm.viewpoint = Some(Viewpoint::Direction([0.0, 0.0, 1.0]));
    rm
}

/// The kd-tree, its batched queries, symmetrisation and the whole graph on `points`.
fn spatial_group(c: &mut Criterion, name: &str, points: &[[f32; 3]]) {
    let n = points.len() as u64;
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(n));
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(5));
    g.bench_function("kdtree_build", |b| {
        b.iter(|| KdTree::new(black_box(points)))
    });
    let tree = KdTree::new(points);
    g.bench_function("knn_of_indexed_k16", |b| {
        b.iter(|| tree.knn_of_indexed(black_box(points), K))
    });
    let (knn, d2) = tree.knn_of_indexed(points, K);
    g.bench_function("knn_graph_from_knn_k16", |b| {
        b.iter(|| KnnGraph::from_knn(points.len(), K, black_box(&knn), black_box(&d2)))
    });
    g.bench_function("knn_graph_build_k16", |b| {
        b.iter(|| KnnGraph::build(black_box(points), K))
    });
    g.finish();
}

fn synthetic(c: &mut Criterion) {
    let rm = sphere_scan(320);
    spatial_group(c, "synthetic", &rm.points);

    let n = rm.len() as u64;
    let mut g = c.benchmark_group("synthetic");
    g.throughput(Throughput::Elements(n));
    g.sample_size(20);
    g.bench_function("normals_estimate_grid", |b| {
        let params = NormalParams::default();
        b.iter_batched(
            || rm.clone(),
            |mut rm| estimate(&mut rm, &params),
            BatchSize::LargeInput,
        )
    });
    // PLY parsing from memory (no file system in the timed part), both encodings.
    let dir = match tempfile::tempdir() {
        Ok(d) => d,
        Err(e) => {
            eprintln!("foundation bench: no temporary directory ({e}); PLY benchmarks skipped");
            return;
        }
    };
    for (enc, label) in [
        (Encoding::Ascii, "ascii"),
        (Encoding::BinaryLittleEndian, "binary_le"),
    ] {
        let path = dir.path().join(format!("sphere_{label}.ply"));
        let mut out = PlyOutput::points(Positions::F32(&rm.points));
        out.grid = rm.grid.as_ref();
        let bytes = write_ply(&path, &out, enc)
            .map_err(|e| e.to_string())
            .and_then(|()| std::fs::read(&path).map_err(|e| e.to_string()));
        match bytes {
            Ok(bytes) => {
                g.bench_function(format!("parse_ply_{label}"), |b| {
                    b.iter(|| parse_ply(black_box(&bytes), &path).map(|d| d.points.len()))
                });
            }
            Err(e) => eprintln!("foundation bench: writing {}: {e}; skipped", path.display()),
        }
    }
    g.finish();
}

fn bunny(c: &mut Criterion) {
    let conf = match bunny_conf() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("foundation bench: {e}; bunny benchmarks skipped");
            return;
        }
    };
    let set = match load(
        std::slice::from_ref(&conf),
        &LoadOptions::default(),
        &NoProgress,
    ) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("foundation bench: {e}; bunny benchmarks skipped");
            return;
        }
    };
    let points: Vec<[f32; 3]> = set
        .range_maps
        .iter()
        .flat_map(|r| r.points.iter().copied())
        .collect();
    spatial_group(c, "bunny_union", &points);
    let mut g = c.benchmark_group("bunny");
    g.throughput(Throughput::Elements(points.len() as u64));
    g.sample_size(10);
    g.bench_function("load_ascii_conf", |b| {
        b.iter(|| {
            load(
                std::slice::from_ref(&conf),
                &LoadOptions::default(),
                &NoProgress,
            )
            .map(|s| s.num_samples())
        })
    });
    g.finish();
}

criterion_group!(benches, synthetic, bunny);
criterion_main!(benches);
