//! Criterion benchmark of the field stage alone, [`FieldSetup::extract`]: the MLS
//! operator's signed distance at the lattice corners, then Marching Cubes with the
//! vertex normals from the field, on fixed samples. Throughput is corners per second
//! (criterion's "elem/s").
//!
//! The samples are the Stanford bunny scans (`$RANGEFUSE_BUNNY_CONF`, else
//! `<repo>/data/bunny/bun.conf`, else `<repo>/../shared/data/stanford-bunny-range/bun.conf`)
//! prepared as `rangefuse reconstruct` prepares them with its defaults: loaded, normals
//! estimated, weights computed, `MlsSamples` built, scales and lattice chosen, the sparse
//! grid of active cells. Only `extract` is timed.
//!
//! - `field/bunny_slab`: the cells in a slab across the middle of the bunny (about 1/8
//!   of them, every sample available): about 0.6 s per iteration on a loaded 2-core
//!   machine, for measuring a change to the inner loop in seconds;
//! - `field/bunny`: every cell, as in the whole reconstruction (the `field` plus the
//!   Marching Cubes part of the `extraction` stage).
//!
//! ```text
//! cargo bench -p rangefuse --bench field -- bunny_slab     # the quick one
//! cargo bench -p rangefuse --bench field -- --quick        # both, criterion's quick mode
//! ```
//!
//! The work counted by the field (corners, kernel evaluations, sums, tree queries) is
//! printed once per input before it is timed, so that the time per kernel evaluation
//! can be worked out from the figures.

mod common;

use std::hint::black_box;
use std::time::Duration;

use common::bunny_conf;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rangefuse::mls::MlsSamples;
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{reconstruct, FieldSetup, ReconstructParams};
use rangefuse::spatial::brick_grid::corners_of_cells;
use rangefuse::{load, LoadOptions, NoProgress, ScanSet};

/// The field stage's inputs, as `pipeline::reconstruct` builds them (its `prepare`).
struct FieldInput {
    samples: MlsSamples,
    setup: FieldSetup,
    /// `#C by 3` active cells.
    cells: Vec<[i32; 3]>,
    /// `#K by 3` corners of `cells`.
    corners: Vec<[i32; 3]>,
}

/// Weights, samples, scales, lattice and grid of `set` with `params` (the steps of
/// `pipeline::reconstruct` before the field, for a non-adaptive `params`).
fn prepare(set: &ScanSet, params: &ReconstructParams) -> Result<FieldInput, String> {
    let prep = reconstruct::prepare(set, params, &NoProgress).map_err(|e| e.to_string())?;
    let grid = prep.scale.grid(&prep.samples);
    Ok(FieldInput {
        cells: grid.cells(),
        corners: grid.corners(),
        samples: prep.samples,
        setup: prep.setup,
    })
}

/// The cells of `cells` whose x index lies in the band around the median holding
/// about `fraction` of them, and their corners.
fn slab(cells: &[[i32; 3]], fraction: f64) -> (Vec<[i32; 3]>, Vec<[i32; 3]>) {
    let mut xs: Vec<i32> = cells.iter().map(|c| c[0]).collect();
    xs.sort_unstable();
    let n = xs.len();
    let half = ((n as f64 * fraction) / 2.0) as usize;
    let (lo, hi) = (xs[n / 2 - half.min(n / 2)], xs[(n / 2 + half).min(n - 1)]);
    let part: Vec<[i32; 3]> = cells
        .iter()
        .copied()
        .filter(|c| (lo..=hi).contains(&c[0]))
        .collect();
    let corners = corners_of_cells(&part);
    (part, corners)
}

/// Times `extract` on `cells`, after one untimed run that prints the work counted.
fn bench_extract(
    c: &mut Criterion,
    name: &str,
    input: &FieldInput,
    cells: &[[i32; 3]],
    corners: &[[i32; 3]],
) {
    let ex = input
        .setup
        .extract(&input.samples, cells, corners, &NoProgress);
    let w = ex.work;
    eprintln!(
        "field bench: {name}: {} samples, {} cells, {} corners ({} undefined), {} triangles; \
         field work: {} kernel evaluations in {} sums, {} selections testing {}, {} tree queries; \
         untimed run: field {:.3} s, extraction {:.3} s",
        input.samples.len(),
        cells.len(),
        corners.len(),
        ex.undefined,
        ex.mesh.faces.len(),
        w.kernel_evaluations,
        w.sums,
        w.selections,
        w.selection_tests,
        w.tree_queries,
        ex.seconds.0,
        ex.seconds.1,
    );
    drop(ex);
    let mut g = c.benchmark_group("field");
    g.throughput(Throughput::Elements(corners.len() as u64));
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(3));
    g.bench_function(name, |b| {
        b.iter(|| {
            input
                .setup
                .extract(
                    black_box(&input.samples),
                    black_box(cells),
                    black_box(corners),
                    &NoProgress,
                )
                .mesh
                .faces
                .len()
        })
    });
    g.finish();
}

fn bunny(c: &mut Criterion) {
    let input = bunny_conf().and_then(|conf| {
        let mut set = load(
            std::slice::from_ref(&conf),
            &LoadOptions::default(),
            &NoProgress,
        )
        .map_err(|e| e.to_string())?;
        estimate_all(&mut set, &NormalParams::default(), &NoProgress);
        prepare(&set, &ReconstructParams::default())
    });
    let input = match input {
        Ok(i) => i,
        Err(e) => {
            eprintln!("field bench: {e}; bunny benchmarks skipped");
            return;
        }
    };
    let (cells, corners) = slab(&input.cells, 0.125);
    bench_extract(c, "bunny_slab", &input, &cells, &corners);
    bench_extract(c, "bunny", &input, &input.cells, &input.corners);
}

criterion_group!(benches, bunny);
criterion_main!(benches);
