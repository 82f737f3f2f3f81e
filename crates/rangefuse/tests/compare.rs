//! Surface comparison on analytic shapes: a mesh against itself, a sphere against a
//! larger one, the F-score around its threshold, the topology report; and a simulated
//! campaign reconstructed and scored against its truth.

use rangefuse::io::MeshData;
use rangefuse::metrics::{compare_meshes, CompareParams, MeshComparison};
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::pipeline::{reconstruct, ReconstructParams};
use rangefuse::shapes::{cuboid, icosphere};
use rangefuse::simulate::{simulate, write_simulation, SimulateParams};
use rangefuse::{load, LoadOptions, NoProgress};

fn run(
    mesh: &MeshData,
    reference: &MeshData,
    samples: usize,
    threshold: Option<f64>,
) -> MeshComparison {
    let p = CompareParams {
        samples,
        far: threshold,
        ..Default::default()
    };
    compare_meshes(mesh, reference, &p, &NoProgress).unwrap()
}

fn scaled(m: &MeshData, s: f64) -> MeshData {
    MeshData {
        vertices: m.vertices.iter().map(|p| p.map(|c| c * s)).collect(),
        ..m.clone()
    }
}

#[test]
fn a_mesh_against_itself_scores_zero_and_one() {
    for mesh in [icosphere(4, 1.0), cuboid([1.0, 2.0, 0.5], 4)] {
        let r = run(&mesh, &mesh, 50_000, None);
        let c = &r.comparison;
        for s in [c.accuracy, c.completeness] {
            for x in [s.mean, s.median, s.p95, s.max] {
                assert!(x < 1e-12, "{x}");
            }
        }
        assert!(c.chamfer < 1e-12 && c.hausdorff < 1e-12);
        assert_eq!((c.precision, c.recall, c.fscore), (1.0, 1.0, 1.0));
        assert!(
            (c.normal_consistency - 1.0).abs() < 1e-12,
            "{}",
            c.normal_consistency
        );
        let t = &r.topology;
        assert_eq!(
            (t.vertices, t.faces),
            (mesh.vertices.len(), mesh.faces.len())
        );
        assert_eq!(
            (
                t.boundary_loops,
                t.non_manifold_edges,
                t.components,
                t.euler_characteristic
            ),
            (0, 0, 1, 2)
        );
        // The default threshold: 1 % of the reference's diagonal.
        assert!((c.threshold - 0.01 * r.diagonal).abs() < 1e-15);
        let j = r.to_json();
        assert_eq!(
            j.get("topology").and_then(|t| t.get("watertight")),
            Some(&true.into())
        );
    }
}

#[test]
fn sphere_against_a_larger_sphere_gives_the_gap_everywhere() {
    let inner = icosphere(6, 1.0);
    let e = 0.01;
    let outer = scaled(&inner, 1.0 + e);
    let r = run(&inner, &outer, 100_000, Some(0.5 * e));
    let c = &r.comparison;
    // Same tessellation scaled: a point on one is (face plane distance) * e from the
    // other, within the faces' sag of 3e-5 of the radius; sampling adds nothing.
    for s in [c.accuracy, c.completeness] {
        for x in [s.mean, s.median, s.p90, s.p95, s.max] {
            assert!((x - e).abs() < 0.005 * e, "{x}");
        }
        assert_eq!(s.count, 100_000);
    }
    assert!((c.chamfer - e).abs() < 0.005 * e);
    assert!((c.hausdorff - e).abs() < 0.005 * e);
    assert!(c.normal_consistency > 0.9999, "{}", c.normal_consistency);
    // Relative to the reference's diagonal, 2 sqrt(3) (1 + e) for the icosphere's box.
    assert!((r.relative(c.chamfer) - c.chamfer / r.diagonal).abs() < 1e-18);
    assert!((r.diagonal - 2.0 * 1.01 * 3f64.sqrt()).abs() < 0.05);
    // F-score: nothing within half the gap, everything within twice it.
    assert_eq!((c.precision, c.recall, c.fscore), (0.0, 0.0, 0.0));
    let far = run(&inner, &outer, 20_000, Some(2.0 * e)).comparison;
    assert_eq!((far.precision, far.recall, far.fscore), (1.0, 1.0, 1.0));
    // Just around the gap: the share within tau rises from 0 to 1 over the sag.
    let below = run(&inner, &outer, 20_000, Some(0.995 * e)).comparison;
    let above = run(&inner, &outer, 20_000, Some(1.001 * e)).comparison;
    assert!(below.fscore < 0.01, "{}", below.fscore);
    assert!(above.fscore > 0.99, "{}", above.fscore);
}

#[test]
fn open_and_split_meshes_report_their_topology() {
    let sphere = icosphere(3, 1.0);
    // The upper half only: a disk with one boundary loop.
    let keep: Vec<[u32; 3]> = sphere
        .faces
        .iter()
        .copied()
        .filter(|f| f.iter().all(|&i| sphere.vertices[i as usize][2] >= -1e-9))
        .collect();
    let half = MeshData {
        faces: keep,
        ..sphere.clone()
    };
    let r = run(&half, &sphere, 20_000, None);
    let t = &r.topology;
    assert_eq!(
        (t.boundary_loops, t.euler_characteristic, t.components),
        (1, 1, 1)
    );
    assert!(t.unreferenced_vertices > 0);
    // Half the reference is missing: completeness suffers, accuracy does not.
    let c = &r.comparison;
    assert!(c.accuracy.max < 1e-12);
    assert!((c.recall - 0.5).abs() < 0.05, "{}", c.recall);
    assert!(c.completeness.max > 0.9);
    // Two spheres: two components, Euler characteristic 4.
    let mut two = sphere.clone();
    let n = two.vertices.len() as u32;
    two.vertices
        .extend(sphere.vertices.iter().map(|p| [p[0] + 3.0, p[1], p[2]]));
    two.faces
        .extend(sphere.faces.iter().map(|f| f.map(|i| i + n)));
    let t = run(&two, &sphere, 1000, None).topology;
    assert_eq!(
        (t.components, t.euler_characteristic, t.boundary_loops),
        (2, 4, 0)
    );
}

#[test]
fn simulated_sphere_reconstructs_close_to_its_truth() {
    let truth = icosphere(5, 0.1);
    let dir = tempfile::tempdir().unwrap();
    let p = SimulateParams {
        views: 8,
        width: 160,
        height: 120,
        ..Default::default()
    };
    let sim = simulate(&truth, &p, &NoProgress).unwrap();
    let files = write_simulation(dir.path(), &sim, &truth, None, &NoProgress).unwrap();
    let mut set = load(&[files.conf], &LoadOptions::default(), &NoProgress).unwrap();
    estimate_all(&mut set, &NormalParams::default(), &NoProgress);
    let (mesh, _) = reconstruct(&set, &ReconstructParams::default(), &NoProgress).unwrap();
    let mesh = MeshData {
        vertices: mesh.vertices.iter().map(|v| set.to_world(*v)).collect(),
        faces: mesh.faces,
        degenerate_faces: 0,
    };
    let r = run(&mesh, &truth, 50_000, None);
    let c = &r.comparison;
    // Sample spacing: the pixel footprint at the sphere's front.
    let spacing = (sim.params.distance.unwrap() - 0.1) / sim.scans[0].camera.focal;
    println!(
        "simulated sphere: chamfer {:.3e} ({:.3} spacings), hausdorff {:.3e}, F {:.4}, NC {:.5}, {:?}",
        c.chamfer,
        c.chamfer / spacing,
        c.hausdorff,
        c.fscore,
        c.normal_consistency,
        r.topology
    );
    assert!(
        c.chamfer < 0.05 * spacing,
        "{} vs spacing {spacing}",
        c.chamfer
    );
    assert!(c.fscore > 0.99, "{}", c.fscore);
    assert!(c.normal_consistency > 0.99, "{}", c.normal_consistency);
    assert_eq!(r.topology.non_manifold_edges, 0);
}
