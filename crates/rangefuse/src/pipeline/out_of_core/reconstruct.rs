//! The three steps in one call, for a single machine: plan, every tile, merge. Kept
//! apart from the steps because it only sequences them; restartable as they are.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::{merge, plan, run_tile, OutOfCoreError, OutOfCoreParams, PlanSummary, WorkDir};
use crate::io::MeshFormat;
use crate::pipeline::report::ColorReport;
use crate::pipeline::MergeReport;
use crate::progress::Progress;

/// What [`reconstruct_out_of_core`] did.
#[derive(Debug, Clone)]
pub struct OutOfCoreReport {
    /// The plan step.
    pub plan: PlanSummary,
    /// Tiles reconstructed now.
    pub tiles_run: usize,
    /// Tiles whose mesh a previous run left.
    pub tiles_reused: usize,
    /// Mesh files a previous run left that did not verify, reconstructed anew: the
    /// one-line reason of each.
    pub tiles_replaced: Vec<String>,
    /// Most samples one tile read.
    pub max_tile_samples: usize,
    /// The weld.
    pub merge: MergeReport,
    /// The vertex colours' source and figures, when the mesh has colours (those of
    /// the in-core path).
    pub color: Option<ColorReport>,
    /// What the clean-up did, step by step (all `None` without one).
    pub cleanup: crate::mesh::CleanupReport,
    /// Wall time of each stage, seconds.
    pub stages: Vec<(String, f64)>,
}

/// Plan, every tile, merge: the whole out-of-core run, restartable (a rerun with the
/// same inputs and parameters reuses the plan and the finished tiles). The mesh is
/// written to `output` in `format` ([`merge`]).
pub fn reconstruct_out_of_core(
    inputs: &[PathBuf],
    params: &OutOfCoreParams,
    work: &WorkDir,
    output: &Path,
    format: MeshFormat,
    progress: &dyn Progress,
) -> Result<OutOfCoreReport, OutOfCoreError> {
    let summary = plan(inputs, params, work, progress)?;
    let mut stages = summary.stages.clone();
    let t = Instant::now();
    let (mut run, mut reused, mut most) = (0, 0, 0);
    let mut replaced = Vec::new();
    let count = summary.stored.plan.tiles.len();
    for i in 0..count {
        let o = run_tile(work, &summary.stored, i, progress)?;
        if o.reused {
            reused += 1;
        } else {
            run += 1;
        }
        most = most.max(o.samples);
        replaced.extend(o.replaced);
    }
    stages.push(("tiles".to_string(), t.elapsed().as_secs_f64()));
    let t = Instant::now();
    let report = merge(work, &summary.stored, output, format)?;
    stages.push(("merge".to_string(), t.elapsed().as_secs_f64()));
    Ok(OutOfCoreReport {
        color: summary.stored.color_report(report.uncoloured),
        cleanup: crate::mesh::CleanupReport {
            trim: report.trim,
            ..Default::default()
        },
        plan: summary,
        tiles_run: run,
        tiles_reused: reused,
        tiles_replaced: replaced,
        max_tile_samples: most,
        merge: report,
        stages,
    })
}
