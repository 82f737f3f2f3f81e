//! The support rule (docs/design.md section 6, "Support") end to end through the field
//! stage: a plane sampled densely except for a patch where a few samples stand far
//! apart, with tilted normals and off the plane, as grazing samples are. Every operator
//! with both extractors: no vertex farther from every sample than the support allows,
//! and no surface bulging over the patch. `--nocapture` prints the figures.

use rangefuse::mls::{neighborhood, MlsSamples, OperatorKind, SupportParams};
use rangefuse::pipeline::scale::Scale;
use rangefuse::pipeline::{Extractor, ReconstructParams};
use rangefuse::scan::Aabb;
use rangefuse::NoProgress;

/// Sample spacing of the dense part.
const S: f32 = 0.01;
/// Centre and radius of the sparse patch.
const CENTRE: [f32; 2] = [0.5, 0.5];
const PATCH: f32 = 0.045;

/// A deterministic value in [-1, 1] for the integers `i`, `j`, `k`.
fn jitter(i: i32, j: i32, k: i32) -> f32 {
    let h = (i.wrapping_mul(73_856_093) ^ j.wrapping_mul(19_349_663) ^ k.wrapping_mul(83_492_791))
        as u32;
    let h = h.wrapping_mul(2_654_435_761);
    (h >> 8) as f32 / (1u32 << 23) as f32 - 1.0
}

/// The plane z = 0 over [0, 1]^2 seen by `scans` overlapping scans, each a grid of
/// spacing `S` jittered by 0.3 S along the plane and 0.05 S off it, normals +z, none
/// within `patch` of `CENTRE`; in that gap a few samples far apart (`step` apart
/// along each axis, none without it), 0.5 S off the plane with normals tilted by 40 degrees in scattered
/// directions, as grazing samples are. Returns the samples (radius 1.5 S) and how many
/// are in the gap.
fn plane_with_sparse_patch(scans: i32, patch: f32, step: Option<f32>) -> (MlsSamples, usize) {
    let (mut p, mut n) = (Vec::new(), Vec::new());
    let m = (1.0 / S) as i32;
    for k in 0..scans {
        for j in 0..=m {
            for i in 0..=m {
                let x = i as f32 * S + 0.3 * S * jitter(i, j, 10 * k);
                let y = j as f32 * S + 0.3 * S * jitter(i, j, 10 * k + 1);
                let r = ((x - CENTRE[0]).powi(2) + (y - CENTRE[1]).powi(2)).sqrt();
                if r >= patch {
                    p.push([x, y, 0.05 * S * jitter(i, j, 10 * k + 2)]);
                    n.push([0.0, 0.0, 1.0]);
                }
            }
        }
    }
    let step = step.unwrap_or(f32::INFINITY);
    let k = (patch / step).min(100.0) as i32;
    let mut sparse = 0;
    for j in -k..=k {
        for i in -k..=k {
            let (x, y) = (CENTRE[0] + i as f32 * step, CENTRE[1] + j as f32 * step);
            if ((x - CENTRE[0]).powi(2) + (y - CENTRE[1]).powi(2)).sqrt() >= patch - 0.5 * S {
                continue;
            }
            let (t, a) = (40f32.to_radians(), std::f32::consts::PI * jitter(i, j, 3));
            p.push([x, y, 0.5 * S * jitter(i, j, 4).signum()]);
            n.push([t.sin() * a.cos(), t.sin() * a.sin(), t.cos()]);
            sparse += 1;
        }
    }
    let w = vec![1.0; p.len()];
    let r = vec![1.5 * S; p.len()];
    (MlsSamples::new(&p, &n, &w, &r), sparse)
}

/// What one extraction gave.
struct Figures {
    faces: usize,
    off_data: usize,
    /// Vertices over the gap (within its radius of its centre, seen along z).
    inside: usize,
    /// Largest height of those over the plane, in h.
    bulge: f64,
    /// Largest distance of any vertex from its nearest sample, in h.
    farthest: f64,
    /// Triangles whose centroid lies over the gap.
    over: usize,
}

fn extract(
    samples: &MlsSamples,
    patch: f32,
    kind: OperatorKind,
    extractor: Extractor,
    support: impl Fn(SupportParams) -> SupportParams,
) -> (Figures, SupportParams) {
    let params = ReconstructParams {
        operator: kind,
        extractor,
        ..Default::default()
    };
    let bounds = Aabb::of_f32(&samples.points).unwrap();
    let scale = Scale::new(
        &params,
        S as f64,
        samples.h_max as f64,
        &bounds,
        samples.len(),
    )
    .unwrap();
    let mut setup = scale.field_setup(&params);
    setup.support = support(setup.support);
    let grid = scale.grid(samples);
    let ex = setup.extract_with(
        samples,
        &grid.cells(),
        &grid.corners(),
        extractor,
        &params.extractors,
        &NoProgress,
    );
    let h = scale.h;
    let (mut inside, mut bulge, mut farthest) = (0, 0.0f64, 0.0f64);
    for v in &ex.mesh.vertices {
        let nb = neighborhood(samples, v.map(f64::from));
        farthest = farthest.max(nb.nearest / h);
        let r = ((v[0] - CENTRE[0]).powi(2) + (v[1] - CENTRE[1]).powi(2)).sqrt() as f64;
        if r < patch as f64 {
            inside += 1;
            bulge = bulge.max(v[2].abs() as f64 / h);
        }
    }
    let over = ex
        .mesh
        .faces
        .iter()
        .filter(|f| {
            let t = f.map(|i| ex.mesh.vertices[i as usize]);
            let c = [0, 1].map(|a| (t[0][a] + t[1][a] + t[2][a]) / 3.0 - CENTRE[a]);
            (c[0] * c[0] + c[1] * c[1]).sqrt() < patch
        })
        .count();
    let f = Figures {
        over,
        faces: ex.mesh.faces.len(),
        off_data: ex.off_data,
        inside,
        bulge,
        farthest,
    };
    (f, setup.support)
}

/// Prints the figures of the absolute test alone (the rule before, for the record)
/// and of the full test, for every operator and extractor; returns the full test's
/// (operator, extractor, figures before and now, h).
type Run = (OperatorKind, Extractor, Figures, Figures, f64);

fn run(samples: &MlsSamples, patch: f32) -> Vec<Run> {
    let mut out = Vec::new();
    for kind in OperatorKind::ALL {
        for extractor in [Extractor::MarchingCubes, Extractor::Extended] {
            let (old, _) = extract(samples, patch, kind, extractor, |s| SupportParams {
                min_relative: 0.0,
                ..s
            });
            let (new, support) = extract(samples, patch, kind, extractor, |s| s);
            for (name, f) in [("absolute only", &old), ("relative", &new)] {
                println!(
                    "  {} + {extractor:?}, {name}: {} triangles ({} dropped off the data), {} vertices over the gap, highest {:.2} h, farthest from a sample {:.2} h, {} triangles over the gap",
                    kind.name(),
                    f.faces,
                    f.off_data,
                    f.inside,
                    f.bulge,
                    f.farthest,
                    f.over
                );
            }
            // The absolute test alone bounds the distance to the data as well.
            assert!(old.farthest <= 2.0, "{kind:?} {extractor:?}");
            out.push((kind, extractor, old, new, support.max_nearest / 2.0));
        }
    }
    out
}

/// A gap of radius 1.5 h in the data: with one scan, the absolute test alone and the
/// full test leave the same hole; where three scans overlap the coverage is three
/// times one scan's, and the absolute test alone bridges twice as much of the gap,
/// while the relative test leaves about the one scan's hole (measured 2026-12-25: 14
/// triangles over the gap with one scan, 10 with the robust operator; 30 and 16 with
/// three, every operator), for every operator and extractor.
#[test]
fn a_gap_in_overlapping_scans_is_the_hole_of_one_scan() {
    let gap = 1.5 * 1.5 * S;
    let mut over = Vec::new();
    for scans in [1, 3] {
        let (samples, _) = plane_with_sparse_patch(scans, gap, None);
        println!(
            "{scans} scans, {} samples, a gap of radius 1.5 h",
            samples.len()
        );
        for (kind, extractor, old, new, _) in run(&samples, gap) {
            assert!(new.faces > 15_000, "{kind:?} {extractor:?}: {}", new.faces);
            assert!(
                new.farthest <= 2.0,
                "{kind:?} {extractor:?}: {}",
                new.farthest
            );
            over.push((scans, kind, extractor, old.over, new.over));
        }
    }
    for &(scans, kind, extractor, old, new) in &over {
        if scans == 1 {
            assert_eq!(old, new, "{kind:?} {extractor:?}: one scan, the same hole");
            assert!(new <= 14, "{kind:?} {extractor:?}: {new}");
        } else {
            assert_eq!((old, new), (30, 16), "{kind:?} {extractor:?}");
        }
    }
}

/// A gap of radius 3 h in the data of three overlapping scans, holding a few samples
/// 2.5 S (1.7 h) apart, off the plane by 0.5 S (0.33 h) and with normals tilted by 40
/// degrees: no vertex farther from every sample than the support allows (2 h; measured
/// 1.27 h at most), and the surface over the gap no higher than those samples stand
/// (measured 0.33 h at most; 0.41 h with the absolute test alone and the one-pass
/// implicit), with every operator and extractor.
#[test]
fn no_surface_bulges_where_a_few_samples_stand_far_apart() {
    let (samples, sparse) = plane_with_sparse_patch(3, PATCH, Some(2.5 * S));
    println!("{} samples, {sparse} in the gap", samples.len());
    assert_eq!(sparse, 9);
    for (kind, extractor, _, f, _) in run(&samples, PATCH) {
        assert!(f.farthest <= 1.3, "{kind:?} {extractor:?}: {}", f.farthest);
        assert!(f.bulge <= 0.34, "{kind:?} {extractor:?}: {}", f.bulge);
        assert!(f.inside >= 40, "{kind:?} {extractor:?}: {}", f.inside);
        assert!(f.faces > 15_000, "{kind:?} {extractor:?}: {}", f.faces);
    }
}
