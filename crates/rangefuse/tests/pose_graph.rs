//! The global registration at scale: a synthetic pose graph of 1,000 range maps (a
//! 32-column grid of patches, each misplaced by a known motion, with the virtual point
//! pairs of neighbouring patches) solved by [`solve_poses`], its sparse solver; and
//! the sparse solver against the dense reference [`solve_poses_dense`] on a small
//! graph.

#[path = "common/pose_graph.rs"]
mod synthetic;

use rangefuse::register::{solve_poses, solve_poses_dense};

/// 1,000 range maps, errors of up to 0.6 degrees and 0.01 per axis (a hundredth of
/// a patch), exact point pairs: the motions come back to well within a millionth of the
/// patch size, with the first range map held.
#[test]
fn thousand_range_maps_recover_their_motions() {
    let s = synthetic::grid(1000, 24, 0.01, 0.01, 0.0, 22);
    assert_eq!(s.pairs.len(), 2873);
    let mut held = vec![false; s.n];
    held[0] = true;
    let g = solve_poses(s.n, &s.pairs, &held, 10).expect("a linked graph");
    let before = synthetic::worst_error(&s, &vec![Default::default(); s.n]);
    let after = synthetic::worst_error(&s, &g);
    assert!(before > 0.01, "the perturbation: {before}");
    assert!(
        after < 1e-6,
        "worst point error after the solve: {after:.3e} (before {before:.3e})"
    );
    assert_eq!(g[0], Default::default());
}

/// With noise along the normals (uniform, up to 1e-4) the solve reaches the least-
/// squares fit: its RMS point-to-plane residual is at most the true poses' (the noise
/// itself) and above the share that 6 unknowns per range map can absorb; the pose
/// errors are what the noise leaves, growing with the lever from the held corner.
/// The same bits come out on 1 and 2 threads.
#[test]
fn noisy_graph_is_fitted_to_the_noise_and_thread_count_free() {
    let s = synthetic::grid(400, 24, 0.01, 0.01, 1e-4, 7);
    let mut held = vec![false; s.n];
    held[0] = true;
    let g1 = rangefuse::parallel::with_threads(1, || solve_poses(s.n, &s.pairs, &held, 10));
    let g2 = rangefuse::parallel::with_threads(2, || solve_poses(s.n, &s.pairs, &held, 10));
    assert_eq!(g1, g2);
    let g = g1.unwrap();
    let (fit, truth) = (
        synthetic::rms_residual(&s, &g),
        synthetic::rms_residual(&s, &s.truth),
    );
    let points: usize = s.pairs.iter().map(|p| p.pa.len()).sum();
    let kept = (1.0 - 6.0 * (s.n - 1) as f64 / points as f64).sqrt();
    assert!(
        fit <= truth && fit > 0.97 * kept * truth,
        "residual {fit:.4e}, truth's {truth:.4e}"
    );
    let before = synthetic::worst_error(&s, &vec![Default::default(); s.n]);
    let after = synthetic::worst_error(&s, &g);
    assert!(
        after < 0.2 * before,
        "worst point error {after:.3e}, before {before:.3e}"
    );
}

/// The sparse solver converges to the dense reference's poses on a graph small enough
/// for the reference's truncation to keep every direction (4 range maps; from 9 on,
/// the truncation at `STABLE` times the whole system's largest eigenvalue drops the
/// turning of the grid about the held range map, which the sparse solve recovers).
#[test]
fn sparse_solve_matches_the_dense_reference() {
    let s = synthetic::grid(4, 24, 0.01, 0.01, 1e-4, 3);
    let mut held = vec![false; s.n];
    held[0] = true;
    let sparse = solve_poses(s.n, &s.pairs, &held, 20).unwrap();
    let dense = solve_poses_dense(s.n, &s.pairs, &held, 20).unwrap();
    let mut worst: f64 = 0.0;
    for p in &s.pairs {
        for x in &p.pa {
            let (u, v) = (sparse[p.a].apply(*x), dense[p.a].apply(*x));
            worst = worst.max((0..3).map(|c| (u[c] - v[c]).powi(2)).sum::<f64>().sqrt());
        }
    }
    assert!(worst < 1e-12, "sparse against dense: {worst:.3e}");
}
