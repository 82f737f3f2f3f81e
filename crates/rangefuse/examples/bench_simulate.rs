//! Benchmark of the virtual range scanner and of the surface comparison on fixed
//! inputs: a closed bumpy sphere of about one million triangles (always available), or
//! a mesh given with `--mesh`.
//!
//! ```sh
//! cargo run --release -p rangefuse --example bench_simulate -- [--runs 5] [--threads 2] [--mesh m.ply] [--samples 1000000]
//! cargo run --release -p rangefuse --example bench_simulate -- --save-meshes DIR
//! ```
//!
//! `--save-meshes DIR` only writes the two bumpy spheres as `DIR/bumpy.ply` and
//! `DIR/bumpy2.ply`, for timing the `rangefuse simulate` and `rangefuse compare`
//! commands on them (`bench/simulate_compare.sh`).
//!
//! Reported, as the median (min - max) of `--runs` runs after one warm-up: the ray
//! hierarchy's build, the simulation of 10 views of 640 x 480 (hierarchy included),
//! writing its folder, and `compare_meshes` with `--samples` random points each way
//! between the mesh and a second tessellation of the same shape (its stages: preparing
//! the reference, comparing, and the topology check). Throughputs are rays per second
//! and queries (samples plus vertices, both ways) per second. `cpu s` is the CPU time of
//! this process during the median run, `others s` that of every other process on the
//! machine meanwhile (from `/proc/stat`, 10 ms resolution): on an idle 2-core machine a
//! stage that runs fully parallel takes about `cpu s / 2` of wall time.

use std::time::Instant;

use rangefuse::io::ply::{write_mesh, Positions};
use rangefuse::io::{read_mesh, MeshData};
use rangefuse::metrics::{
    compare_meshes, sample_surface, sample_surface_with_faces, CompareParams, Comparer,
    MeshDistance, MeshReport,
};
use rangefuse::shapes::bumpy_sphere;
use rangefuse::simulate::{write_simulation, RayBvh, Scanner, SimulateParams};
use rangefuse::{parallel, NoProgress};

struct Args {
    runs: usize,
    threads: usize,
    mesh: Option<std::path::PathBuf>,
    samples: usize,
    save: Option<std::path::PathBuf>,
}

fn args() -> Args {
    let mut a = Args {
        runs: 5,
        threads: 0,
        mesh: None,
        samples: 1_000_000,
        save: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let v = it.next().unwrap_or_default();
        match k.as_str() {
            "--runs" => a.runs = v.parse().expect("--runs N"),
            "--threads" => a.threads = v.parse().expect("--threads N"),
            "--mesh" => a.mesh = Some(v.into()),
            "--samples" => a.samples = v.parse().expect("--samples N"),
            "--save-meshes" => a.save = Some(v.into()),
            other => panic!("unknown option {other}"),
        }
    }
    a
}

/// CPU time (user + system) of this process so far, seconds, from `/proc/self/stat`.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which is in parentheses): utime is the 12th,
    // stime the 13th, in clock ticks of 1/100 s.
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    match (
        f.get(11).and_then(|v| v.parse::<f64>().ok()),
        f.get(12).and_then(|v| v.parse::<f64>().ok()),
    ) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

/// CPU time used by all processes of the machine so far (`/proc/stat`), seconds.
fn machine_cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let line = stat.lines().next().unwrap_or("");
    let v: Vec<f64> = line
        .split_whitespace()
        .skip(1)
        .filter_map(|w| w.parse().ok())
        .collect();
    // user nice system (idle iowait excluded) irq softirq steal.
    if v.len() >= 8 {
        (v[0] + v[1] + v[2] + v[5] + v[6] + v[7]) / 100.0
    } else {
        f64::NAN
    }
}

/// Wall seconds (median, min, max) and the median run's CPU seconds of this process
/// and of the rest of the machine, over `runs` runs of `f` after one warm-up.
fn time<T>(runs: usize, mut f: impl FnMut() -> T) -> [f64; 5] {
    drop(f());
    let mut t: Vec<[f64; 3]> = (0..runs.max(1))
        .map(|_| {
            let (c0, m0) = (cpu_seconds(), machine_cpu_seconds());
            let s = Instant::now();
            let r = f();
            let e = s.elapsed().as_secs_f64();
            let (c1, m1) = (cpu_seconds(), machine_cpu_seconds());
            drop(r);
            [e, c1 - c0, (m1 - m0) - (c1 - c0)]
        })
        .collect();
    t.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let m = t[t.len() / 2];
    [m[0], t[0][0], t[t.len() - 1][0], m[1], m[2]]
}

fn show(name: &str, [m, lo, hi, cpu, other]: [f64; 5], work: Option<(f64, &str)>) {
    let rate = work
        .map(|(n, unit)| format!("{:>8.2} M{unit}/s", n / m / 1e6))
        .unwrap_or_default();
    println!("| {name:<44} | {m:>8.3} | {lo:>7.3} - {hi:<7.3} | {cpu:>6.2} | {other:>8.2} | {rate:>16} |");
}

fn main() {
    let a = args();
    if let Some(dir) = &a.save {
        std::fs::create_dir_all(dir).expect("folder");
        for (name, m) in [
            ("bumpy.ply", bumpy_sphere(500, 1000)),
            ("bumpy2.ply", bumpy_sphere(490, 1010)),
        ] {
            let v: Vec<[f32; 3]> = m.vertices.iter().map(|p| p.map(|c| c as f32)).collect();
            write_mesh(
                &dir.join(name),
                Positions::F32(&v),
                None,
                None,
                None,
                &m.faces,
            )
            .expect("write");
            println!(
                "{}: {} vertices, {} triangles",
                dir.join(name).display(),
                v.len(),
                m.faces.len()
            );
        }
        return;
    }
    parallel::with_threads(a.threads, || run(&a));
}

fn run(a: &Args) {
    let (mesh, name): (MeshData, String) = match &a.mesh {
        Some(p) => (read_mesh(p).expect("mesh"), p.display().to_string()),
        None => (bumpy_sphere(500, 1000), "bumpy sphere 500 x 1000".into()),
    };
    // The second tessellation: a slightly different grid of the same bumpy sphere.
    let other = bumpy_sphere(490, 1010);
    println!(
        "mesh: {name}, {} vertices, {} triangles; threads {}; runs {}",
        mesh.vertices.len(),
        mesh.faces.len(),
        parallel::current_threads(),
        a.runs
    );
    println!(
        "| {:<44} | {:>8} | {:^17} | {:>6} | {:>8} | {:>16} |",
        "stage", "median s", "min - max", "cpu s", "others s", "throughput"
    );
    println!(
        "|{:-<46}|{:-<10}|{:-<19}|{:-<8}|{:-<10}|{:-<18}|",
        "", "", "", "", "", ""
    );
    let p = SimulateParams::default();
    let rays = 10.0 * 640.0 * 480.0;
    show(
        "ray hierarchy build",
        time(a.runs, || RayBvh::new(&mesh).unwrap()),
        Some((mesh.faces.len() as f64, "tri")),
    );
    show(
        "simulate 10 views 640x480 (with build)",
        time(a.runs, || {
            Scanner::new(&mesh)
                .unwrap()
                .simulate(&p, &NoProgress)
                .unwrap()
        }),
        Some((rays, "ray")),
    );
    let sim = Scanner::new(&mesh)
        .unwrap()
        .simulate(&p, &NoProgress)
        .unwrap();
    let samples: usize = sim.scans.iter().map(|s| s.stats.samples).sum();
    let dir = tempfile::tempdir().unwrap();
    show(
        &format!("write the folder ({samples} samples)"),
        time(a.runs, || {
            write_simulation(dir.path(), &sim, &mesh, None, &NoProgress).unwrap()
        }),
        None,
    );

    let cp = CompareParams {
        samples: a.samples,
        vertices: true,
        ..Default::default()
    };
    let queries = (2 * a.samples + mesh.vertices.len() + other.vertices.len()) as f64;
    show(
        &format!("compare, {} samples each way (all)", a.samples),
        time(a.runs, || {
            compare_meshes(&other, &mesh, &cp, &NoProgress).unwrap()
        }),
        Some((queries, "query")),
    );
    show(
        "  prepare the reference",
        time(a.runs, || Comparer::new(&mesh, &cp).unwrap()),
        None,
    );
    let comparer = Comparer::new(&mesh, &cp).unwrap();
    show(
        "  compare (build, sample, query)",
        time(a.runs, || comparer.compare(&other).unwrap()),
        None,
    );
    show(
        "  topology",
        time(a.runs, || MeshReport::new(&other).unwrap()),
        None,
    );
    show(
        "  distance hierarchy build",
        time(a.runs, || MeshDistance::new(&other).unwrap()),
        Some((other.faces.len() as f64, "tri")),
    );
    show(
        &format!("  {} random samples", a.samples),
        time(a.runs, || {
            sample_surface_with_faces(&other, a.samples, 7).unwrap()
        }),
        Some((a.samples as f64, "sample")),
    );
    let md = MeshDistance::new(&mesh).unwrap();
    let pts = sample_surface(&other, a.samples, 7).unwrap();
    show(
        &format!("  {} closest-point queries", a.samples),
        time(a.runs, || md.closest_all(&pts)),
        Some((a.samples as f64, "query")),
    );
    let r = compare_meshes(&other, &mesh, &cp, &NoProgress).unwrap();
    println!(
        "\ncheck: chamfer {:.3e}, hausdorff {:.3e}, F {:.4}, normal consistency {:.5}, diagonal {:.4}",
        r.comparison.chamfer, r.comparison.hausdorff, r.comparison.fscore, r.comparison.normal_consistency, r.diagonal
    );
}
