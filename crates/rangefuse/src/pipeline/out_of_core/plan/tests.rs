use std::path::Path;

use super::*;
use crate::pipeline::TileParams;
use crate::progress::NoProgress;

/// Two bunny scans at a coarse voxel, in tiles of 4 bricks.
fn bunny() -> (Vec<PathBuf>, OutOfCoreParams) {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/bunny");
    let inputs = vec![data.join("bun000.ply"), data.join("bun045.ply")];
    let mut options = crate::pipeline::ReconstructOptions::new();
    options.set("voxel", "0.002").unwrap();
    let params = OutOfCoreParams {
        options,
        tiles: TileParams {
            memory_limit: 64_000_000,
            tile_bricks: Some(4),
        },
        ..Default::default()
    };
    (inputs, params)
}

/// Every file of the work folder, by path relative to it, with its bytes.
fn files(root: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_path_buf();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn the_plan_in_steps_is_the_plan() {
    let (inputs, params) = bunny();
    let dir = tempfile::tempdir().unwrap();
    let whole = WorkDir::new(&dir.path().join("whole"));
    let t = std::time::Instant::now();
    let a = plan(&inputs, &params, &whole, &NoProgress).unwrap();
    let wall = t.elapsed().as_secs_f64();
    assert!(!a.reused && a.stored.plan.tiles.len() >= 4);
    // The stages are disjoint spans of the plan: no stage counts another's time.
    let summed: f64 = a.stages.iter().map(|s| s.1).sum();
    assert!(
        summed <= wall,
        "stages sum to {summed} s, the plan took {wall} s"
    );

    // The range maps' passes in another order, as tasks may finish.
    let steps = WorkDir::new(&dir.path().join("steps"));
    let start = plan_start(&inputs, &params, &steps, &NoProgress).unwrap();
    assert!(start.reused.is_none());
    assert_eq!(start.range_maps, 2);
    let second = plan_range_map(&inputs, &params, &steps, &start, 1).unwrap();
    let first = plan_range_map(&inputs, &params, &steps, &start, 0).unwrap();
    assert!(first.spooled && second.spooled);
    let b = plan_finish(&params, &steps, &start, vec![first, second], &NoProgress).unwrap();
    // The default registration step (auto) ran in both: checked, kept.
    assert_eq!(a.stored.registration, b.stored.registration);
    assert_eq!(a.stored.registration.decision(), "kept");
    assert_eq!(a.stored.fingerprint, b.stored.fingerprint);
    assert_eq!(a.warnings, b.warnings);
    let stages = |s: &PlanSummary| s.stages.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(
        stages(&a),
        [
            "bounds",
            "weights",
            "alignment check",
            "filter",
            "plan",
            "binning"
        ]
    );
    assert_eq!(stages(&a), stages(&b));
    let (fa, fb) = (files(&whole.root), files(&steps.root));
    assert!(fa.iter().any(|(p, _)| p.starts_with("samples")));
    assert_eq!(
        fa.iter().map(|f| &f.0).collect::<Vec<_>>(),
        fb.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((p, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(x == y, "{} differs", p.display());
    }

    // A start on a finished plan finds it; the steps check their indices.
    let again = plan_start(&inputs, &params, &steps, &NoProgress).unwrap();
    assert!(again.reused.as_ref().is_some_and(|s| s.reused));
    let e = plan_range_map(&inputs, &params, &steps, &start, 2).unwrap_err();
    assert_eq!(
        e.to_string(),
        "range map 2 does not exist: the inputs have 2 range maps (0 to 1)"
    );
    let e = plan_finish(&params, &steps, &start, Vec::new(), &NoProgress).unwrap_err();
    assert!(
        matches!(e, OutOfCoreError::MapPasses { given: 0, count: 2 }),
        "{e}"
    );
}
