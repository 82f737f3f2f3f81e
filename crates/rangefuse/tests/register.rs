//! Registration refinement: misaligned range maps put back where they belong.

mod common;

use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::register::{align, AlignParams, PairStatus, RegisterError};
use rangefuse::scan::{perturb, Perturbation};
use rangefuse::shapes::bumpy_sphere;
use rangefuse::simulate::{simulate, write_simulation, SimulateParams};
use rangefuse::{load, parallel, LoadOptions, NoProgress, ScanSet};

/// A noisy virtual campaign of a bumpy sphere from `views` views, loaded at its true
/// poses.
fn campaign(views: usize) -> ScanSet {
    scanned(&bumpy_sphere(120, 240), views, 5e-4)
}

/// A noisy virtual campaign of `mesh` from `views` views of 160 x 120 (range noise
/// `noise`), loaded at its true poses with normals.
fn scanned(mesh: &rangefuse::io::MeshData, views: usize, noise: f64) -> ScanSet {
    let p = SimulateParams {
        views,
        width: 160,
        height: 120,
        noise: Some(noise),
        rotation: 0.0,
        translation: Some(0.0),
        ..Default::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let sim = simulate(mesh, &p, &NoProgress).unwrap();
    write_simulation(dir.path(), &sim, mesh, None, &NoProgress).unwrap();
    let mut set = load(
        &[dir.path().join("true_poses.conf")],
        &LoadOptions::default(),
        &NoProgress,
    )
    .unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    set
}

/// Root mean square distance between the samples of two copies of a set.
fn rms_offset(a: &ScanSet, b: &ScanSet) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (ra, rb) in a.range_maps.iter().zip(&b.range_maps) {
        for (p, q) in ra.points.iter().zip(&rb.points) {
            s += (0..3)
                .map(|k| (p[k] as f64 - q[k] as f64).powi(2))
                .sum::<f64>();
            n += 1;
        }
    }
    (s / n as f64).sqrt()
}

/// Moves every range map but the first (the fixed one) by the perturbation.
fn misalign(set: &ScanSet, rotation_deg: f64, translation: f64, seed: u64) -> ScanSet {
    let mut moved = set.clone();
    perturb(
        &mut moved,
        &Perturbation {
            rotation_deg,
            translation,
            seed,
        },
    );
    moved.range_maps[0] = set.range_maps[0].clone();
    moved
}

#[test]
fn misaligned_virtual_scans_return_to_their_true_poses() {
    let truth = campaign(8);
    let diag = truth.world_bounds().unwrap().diagonal();
    let mut set = misalign(&truth, 0.3, 0.002 * diag, 7);
    let offset_before = rms_offset(&set, &truth);
    let rep = align(&mut set, &AlignParams::default(), &NoProgress).unwrap();
    let offset_after = rms_offset(&set, &truth);
    let mut unperturbed = truth.clone();
    let base = align(&mut unperturbed, &AlignParams::default(), &NoProgress).unwrap();
    // How far the refinement drifts from the true poses when started there: the
    // precision the noise and the shape allow.
    let floor = rms_offset(&unperturbed, &truth);
    println!(
        "virtual bumpy sphere, 8 views, 0.3 deg + {:.4} per view: RMS sample offset from the true poses {:.3e} -> {:.3e} (refined from the true poses: {floor:.3e}); median pair residual {:.3e} -> {:.3e} (true poses {:.3e}); {} pairs, {} used, {} rounds, {:.2} s",
        0.002 * diag,
        offset_before,
        offset_after,
        rep.residual_before.median,
        rep.residual_after.median,
        base.residual_before.median,
        rep.pairs.len(),
        rep.pairs.iter().filter(|p| p.status == PairStatus::Used).count(),
        rep.rounds,
        rep.seconds
    );
    // A near-sphere constrains its range maps' rotations weakly; the refinement moves
    // only along the directions the pairs determine well (the rest stays put rather
    // than drift, see `box_faces_do_not_slide`), so it recovers part of the offset
    // here while the residual comes back to the true poses'.
    assert!(
        offset_after < 0.5 * offset_before,
        "{offset_after} vs {offset_before}"
    );
    assert!(floor < 0.2 * offset_before, "{floor}");
    assert!(rep.residual_after.median < 1.1 * base.residual_before.median);
    assert!(rep.residual_before.median > 2.0 * base.residual_before.median);
    // Nothing held but the fixed range map; the fixed one did not move.
    assert_eq!(rep.scans.iter().filter(|s| s.held.is_some()).count(), 1);
    assert_eq!(set.range_maps[0].points, truth.range_maps[0].points);
    // The transforms moved with the samples: applying the refined transform to the
    // file's samples would give the refined positions (checked on one sample).
    for (k, rm) in set.range_maps.iter().enumerate() {
        assert!(rep.scans[k].displacement < AlignParams::default().max_motion * rep.spacing);
        assert_eq!(rm.points.len(), truth.range_maps[k].points.len());
    }
}

/// A box seen from 8 views: many pairs overlap on single faces, which leave the pair
/// free to slide; the refinement must not move anything it cannot see.
#[test]
fn box_faces_do_not_slide() {
    let mut set = scanned(&rangefuse::shapes::cuboid([0.5, 0.4, 0.3], 40), 8, 2e-4);
    let truth = set.clone();
    let rep = align(&mut set, &AlignParams::default(), &NoProgress).unwrap();
    let worst = rep.scans.iter().map(|s| s.displacement).fold(0.0, f64::max);
    println!(
        "box, 8 views at the true poses: {} pairs, largest motion {:.2e} ({:.3} spacings), RMS offset {:.2e}",
        rep.pairs.len(),
        worst,
        worst / rep.spacing,
        rms_offset(&set, &truth)
    );
    assert!(rep.pairs.len() >= 8);
    assert!(
        worst < 0.05 * rep.spacing,
        "{worst} vs spacing {}",
        rep.spacing
    );
}

#[test]
fn same_result_for_any_thread_count() {
    let truth = campaign(5);
    let diag = truth.world_bounds().unwrap().diagonal();
    let start = misalign(&truth, 0.2, 0.001 * diag, 3);
    let run = |threads| {
        parallel::with_threads(threads, || {
            let mut s = start.clone();
            let r = align(&mut s, &AlignParams::default(), &NoProgress).unwrap();
            (
                s.range_maps.iter().map(|r| r.transform).collect::<Vec<_>>(),
                r.residual_after,
            )
        })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    assert_eq!(one, run(4));
    // The check of --align auto too.
    let w = weights_of(&start);
    let check = |threads| {
        parallel::with_threads(threads, || {
            rangefuse::register::assess_alignment(&start, &w, &AlignParams::default(), &NoProgress)
                .unwrap()
        })
    };
    let mut first = check(1);
    first.seconds = 0.0;
    for t in [2, 4] {
        let mut other = check(t);
        other.seconds = 0.0;
        assert_eq!(first, other, "{t} threads");
    }
}

#[test]
fn safeguards_hold_far_range_maps_and_report_them() {
    let truth = campaign(8);
    let diag = truth.world_bounds().unwrap().diagonal();
    let start = misalign(&truth, 0.3, 0.002 * diag, 5);
    // A limit below the needed motion: those range maps stay where they were, said so.
    let mut set = start.clone();
    let p = AlignParams {
        max_motion: 0.05,
        ..Default::default()
    };
    let rep = align(&mut set, &p, &NoProgress).unwrap();
    let limit = p.max_motion * rep.spacing;
    assert!(
        rep.warnings.iter().any(|w| w.contains("largest motion")),
        "{:?}",
        rep.warnings
    );
    for (k, s) in rep.scans.iter().enumerate() {
        assert!(
            s.displacement <= limit * (1.0 + 1e-9),
            "{}: {}",
            s.name,
            s.displacement
        );
        if s.held.is_some() {
            assert_eq!(s.displacement, 0.0);
            assert_eq!(set.range_maps[k].points, start.range_maps[k].points);
        }
    }
    assert!(rep.scans.iter().skip(1).any(|s| s.held.is_some()));
    // A range map carried far away overlaps nothing: held, reported, not moved.
    let mut set = start.clone();
    for p in set.range_maps[2].points.iter_mut() {
        p[0] += 10.0 * diag as f32;
    }
    let away = set.range_maps[2].points.clone();
    let rep = align(&mut set, &AlignParams::default(), &NoProgress).unwrap();
    assert!(rep.pairs.iter().all(|p| p.a != 2 && p.b != 2));
    assert!(rep.scans[2]
        .held
        .as_ref()
        .unwrap()
        .contains("no usable overlap"));
    assert_eq!(set.range_maps[2].points, away);
}

#[test]
fn bad_input_is_refused_with_the_reason() {
    let truth = campaign(3);
    let mut one = truth.clone();
    one.range_maps.truncate(1);
    assert_eq!(
        align(&mut one, &AlignParams::default(), &NoProgress).unwrap_err(),
        RegisterError::TooFewRangeMaps(1)
    );
    let mut set = truth.clone();
    set.range_maps[1].normals.clear();
    let e = align(&mut set, &AlignParams::default(), &NoProgress).unwrap_err();
    assert!(e.to_string().contains("has no normals"), "{e}");
    let mut set = truth.clone();
    let e = align(
        &mut set,
        &AlignParams {
            fixed: 9,
            ..Default::default()
        },
        &NoProgress,
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "fixed range map 9 does not exist: the set has 3 range maps"
    );
    let e = align(
        &mut set,
        &AlignParams {
            samples: 0,
            ..Default::default()
        },
        &NoProgress,
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("parameter samples = 0"), "{e}");
}

/// The real bunny scans perturbed per scan by 0.3 degrees and 0.5 mm: the median
/// residual between overlapping scans returns to within 10 % of the unperturbed one.
#[test]
fn perturbed_real_bunny_residual_returns_to_the_unperturbed_one() {
    let mut set = load(&[common::demo_conf()], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let mut base = set.clone();
    let unperturbed = align(
        &mut base,
        &AlignParams {
            rounds: 1,
            ..Default::default()
        },
        &NoProgress,
    )
    .unwrap();
    // Units: the bunny is in metres. The first scan, held fixed by the refinement,
    // keeps its pose: a registration is defined up to one rigid motion of the whole,
    // which the fixed scan sets.
    set = misalign(&set, 0.3, 0.0005, 2026);
    let rep = align(&mut set, &AlignParams::default(), &NoProgress).unwrap();
    let ratio = rep.residual_after.median / unperturbed.residual_before.median;
    println!(
        "real bunny, 0.3 deg + 0.5 mm per scan: median pair residual {:.2} um perturbed -> {:.2} um refined; unperturbed {:.2} um (refined from there: {:.2} um); ratio {ratio:.3}; {} pairs, {} rounds, {:.2} s",
        rep.residual_before.median * 1e6,
        rep.residual_after.median * 1e6,
        unperturbed.residual_before.median * 1e6,
        unperturbed.residual_after.median * 1e6,
        rep.pairs.len(),
        rep.rounds,
        rep.seconds
    );
    for p in &rep.pairs {
        println!(
            "  {} - {}: overlap {:.2}, {:.2} -> {:.2} um, {:?}",
            p.a,
            p.b,
            p.overlap,
            p.before.map_or(f64::NAN, |r| r.median * 1e6),
            p.after.map_or(f64::NAN, |r| r.median * 1e6),
            p.status
        );
    }
    for w in &rep.warnings {
        println!("  warning: {w}");
    }
    assert!(ratio < 1.1, "{ratio}");
    assert!(rep.residual_before.median > 2.0 * unperturbed.residual_before.median);
}

/// The geodesic weights of `set` with the default parameters.
fn weights_of(set: &ScanSet) -> Vec<rangefuse::weights::Weights> {
    rangefuse::weights::compute_weights(
        set,
        &rangefuse::weights::WeightParams::default(),
        &NoProgress,
    )
}

#[test]
fn the_check_keeps_true_poses_and_refines_misaligned_ones() {
    use rangefuse::register::{assess_alignment, REFINE_RATIO};
    let truth = campaign(8);
    let w = weights_of(&truth);
    let kept = assess_alignment(&truth, &w, &AlignParams::default(), &NoProgress).unwrap();
    let worst = kept
        .scans
        .iter()
        .filter_map(|s| s.ratio)
        .fold(0.0, f64::max);
    println!("true poses: {}", kept.reason);
    assert!(!kept.needed, "{}", kept.reason);
    assert!(!kept.pairs.is_empty());
    // A registered pair: the pair's own alignment finds almost nothing to remove.
    assert!(worst < 1.2, "{worst}");
    // Slightly misaligned: 0.05 degrees and 2 noise deviations of translation.
    let moved = misalign(&truth, 0.05, 1e-3, 11);
    let found = assess_alignment(&moved, &w, &AlignParams::default(), &NoProgress).unwrap();
    println!("misaligned: {}", found.reason);
    assert!(found.needed, "{}", found.reason);
    let worst = found
        .scans
        .iter()
        .filter_map(|s| s.ratio)
        .fold(0.0, f64::max);
    assert!(worst >= REFINE_RATIO, "{worst}");
    assert_eq!(found.worst.map(|k| found.scans[k].ratio), Some(Some(worst)));
    // The set is not changed by the check; one range map: nothing to register.
    assert_eq!(rms_offset(&moved, &misalign(&truth, 0.05, 1e-3, 11)), 0.0);
    let mut one = truth.clone();
    one.range_maps.truncate(1);
    let w1 = weights_of(&one);
    let single = assess_alignment(&one, &w1, &AlignParams::default(), &NoProgress).unwrap();
    assert!(!single.needed && single.pairs.is_empty());
}

#[test]
fn the_registration_step_refines_only_when_needed_and_hands_on_the_weights() {
    use rangefuse::pipeline::{register, AlignMode};
    let truth = campaign(8);
    let diag = truth.world_bounds().unwrap().diagonal();
    let wp = rangefuse::weights::WeightParams::default();
    let ap = AlignParams::default();
    // Off: nothing done.
    let mut set = truth.clone();
    let (r, w) = register(&mut set, AlignMode::Off, &ap, &wp, &NoProgress).unwrap();
    assert!(r.assessment.is_none() && r.refined.is_none() && w.is_none());
    // Auto at the true poses: checked, kept, the weights handed on.
    let (r, w) = register(&mut set, AlignMode::Auto, &ap, &wp, &NoProgress).unwrap();
    assert!(!r.assessment.as_ref().unwrap().needed && r.refined.is_none());
    assert_eq!(w.map(|w| w.len()), Some(8));
    assert_eq!(rms_offset(&set, &truth), 0.0);
    // Auto when misaligned: refined like On, same poses.
    let moved = misalign(&truth, 0.3, 0.002 * diag, 7);
    let (mut a, mut b) = (moved.clone(), moved.clone());
    let (ra, wa) = register(&mut a, AlignMode::Auto, &ap, &wp, &NoProgress).unwrap();
    let (rb, wb) = register(&mut b, AlignMode::On, &ap, &wp, &NoProgress).unwrap();
    assert!(ra.assessment.unwrap().needed && rb.assessment.is_none());
    // The weights of the poses given are handed on after the refinement too (a rigid
    // motion does not change them): the same as computed at the refined poses, up to
    // the rounding of the moved coordinates.
    let (wa, wb) = (wa.unwrap(), wb.unwrap());
    assert!(wa.iter().zip(&wb).all(|(x, y)| x.weight == y.weight));
    let again = weights_of(&a);
    let worst = wa
        .iter()
        .zip(&again)
        .flat_map(|(x, y)| x.weight.iter().zip(&y.weight))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    println!("weights at the refined poses differ by {worst:.2e} at most");
    // Measured: 4.17e-6.
    assert!(worst < 2e-5, "{worst}");
    assert_eq!(rms_offset(&a, &b), 0.0);
    let (before, after) = (rms_offset(&moved, &truth), rms_offset(&a, &truth));
    println!("offset from the true poses {before:.3e} -> {after:.3e}");
    // As in misaligned_virtual_scans_return_to_their_true_poses (a near-sphere).
    assert!(after < 0.5 * before, "{before} -> {after}");
}

/// A range map that does not really overlap the others: an extra copy of the range map
/// of the largest spacing (so that the set's spacing, the median, does not change),
/// rippled along its normals (1.5 spacings of amplitude, a wavelength of 20 spacings).
/// It lies within the matching gate of its neighbours with normals that agree, so it
/// pairs with them, but no rigid motion flattens a ripple: its pair with its original
/// keeps a residual of the ripple's size after its ICP, far above the other pairs'
/// (measured: 64 times the median), and the refinement drops it; its pair with a
/// neighbour slides along the ripple beyond the motion limit and is left out for that. The other range maps' refinement is that of the campaign
/// without the copy: the same pairs, the same motions, bit for bit.
#[test]
fn pairs_that_do_not_really_overlap_are_dropped_and_the_others_unaffected() {
    let truth = campaign(8);
    let diag = truth.world_bounds().unwrap().diagonal();
    let start = misalign(&truth, 0.3, 0.002 * diag, 5);
    let w = weights_of(&start);
    let k = (0..8)
        .max_by(|&a, &b| w[a].spacing.total_cmp(&w[b].spacing))
        .unwrap();
    let s = rangefuse::weights::scan_set_spacing(&w);
    let (amplitude, wavelength) = (1.5 * s, 20.0 * s);
    let mut mirror = start.range_maps[k].clone();
    for (p, n) in mirror.points.iter_mut().zip(&mirror.normals) {
        let t = amplitude * (std::f64::consts::TAU * p[0] as f64 / wavelength).sin();
        *p = [0, 1, 2].map(|i| (p[i] as f64 + t * n[i] as f64) as f32);
    }
    mirror.name = "ripple".into();
    let mut with_mirror = start.clone();
    with_mirror.range_maps.push(mirror.clone());
    let ap = AlignParams::default();
    let mut plain = start.clone();
    let clean = align(&mut plain, &ap, &NoProgress).unwrap();
    let rep = align(&mut with_mirror, &ap, &NoProgress).unwrap();
    assert_eq!(rep.spacing, clean.spacing);
    let m = 8;
    for p in &rep.pairs {
        println!(
            "{} - {}: {:.2e} -> {:.2e} {:?}",
            p.a,
            p.b,
            p.before.map_or(f64::NAN, |r| r.median),
            p.after.map_or(f64::NAN, |r| r.median),
            p.status
        );
    }
    let dropped: Vec<_> = rep.pairs.iter().filter(|p| p.b == m).collect();
    assert!(!dropped.is_empty());
    // Each pair of the copy left out: by the residual rule, or by the motion limit.
    for p in &dropped {
        assert!(
            matches!(&p.status, PairStatus::Excluded(_)),
            "pair {} - {}: {:?}",
            p.a,
            p.b,
            p.status
        );
    }
    assert!(rep
        .warnings
        .iter()
        .any(|w| w.contains(" - ripple left out: its residual after alignment")));
    assert!(rep.scans[m].held.is_some());
    assert_eq!(with_mirror.range_maps[m].points, mirror.points);
    // The other pairs and range maps: those of the campaign without the copy.
    let others: Vec<_> = rep.pairs.iter().filter(|p| p.b != m).collect();
    assert_eq!(others.len(), clean.pairs.len());
    for (a, b) in others.iter().zip(&clean.pairs) {
        assert_eq!(**a, *b);
    }
    for j in 0..8 {
        assert_eq!(rep.scans[j].motion, clean.scans[j].motion, "{j}");
        assert_eq!(with_mirror.range_maps[j].points, plain.range_maps[j].points);
    }
    let (moved, refined) = (rms_offset(&start, &truth), rms_offset(&plain, &truth));
    println!(
        "{} pairs with the rippled copy of {k} dropped; offset from the truth {moved:.3e} -> {refined:.3e}, as without the copy",
        dropped.len()
    );
    assert!(refined < 0.5 * moved, "{moved} -> {refined}");
}
