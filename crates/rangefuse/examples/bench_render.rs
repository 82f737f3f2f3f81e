//! Benchmark of the renderer on fixed inputs: a point cloud of one million samples and
//! a closed mesh of two million triangles (bumpy spheres, always available), or the
//! files given with `--points` and `--mesh`, each drawn at 1024 x 1024 (default 2 x 2
//! supersampling) coloured by an attribute with its legend.
//!
//! ```sh
//! cargo run --release -p rangefuse --example bench_render -- [--runs 5] [--threads 2] [--size 1024] [--points p.ply] [--mesh m.ply] [--save DIR]
//! ```
//!
//! Reported per case, as the median (min - max) of `--runs` runs after one warm-up: the
//! wall time of `render` (projection, z-buffer, shading, downsampling, legend; not the
//! PNG encoding, reported apart), the CPU time of this process per run (on an idle
//! 2-core machine a fully parallel stage takes about half of it in wall time), the
//! throughput (primitives per second), and whether the picture is the same bytes on one
//! thread. `--save DIR` writes the pictures.

use std::time::Instant;

use rangefuse::io::ply::read_ply;
use rangefuse::parallel;
use rangefuse::render::{encode_png, render, write_png, Image, RenderParams, Scene};
use rangefuse::shapes::bumpy_sphere;

struct Args {
    runs: usize,
    threads: usize,
    size: usize,
    points: Option<std::path::PathBuf>,
    mesh: Option<std::path::PathBuf>,
    save: Option<std::path::PathBuf>,
}

fn args() -> Args {
    let mut a = Args {
        runs: 5,
        threads: 0,
        size: 1024,
        points: None,
        mesh: None,
        save: None,
    };
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < v.len() {
        let next = v.get(i + 1).cloned().unwrap_or_default();
        match v[i].as_str() {
            "--runs" => a.runs = next.parse().expect("--runs N"),
            "--threads" => a.threads = next.parse().expect("--threads N"),
            "--size" => a.size = next.parse().expect("--size N"),
            "--points" => a.points = Some(next.into()),
            "--mesh" => a.mesh = Some(next.into()),
            "--save" => a.save = Some(next.into()),
            other => panic!("unknown argument {other}"),
        }
        i += 2;
    }
    a
}

struct Case {
    name: String,
    positions: Vec<[f64; 3]>,
    normals: Option<Vec<[f32; 3]>>,
    faces: Vec<[u32; 3]>,
    values: Vec<f32>,
}

/// CPU seconds (user + system) of this process so far, from `/proc/self/stat`.
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // Fields 14 and 15 of the file (utime, stime), 11 and 12 after the name.
    (ticks(11) + ticks(12)) / 100.0
}

fn median(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(|a, b| a.total_cmp(b));
    (v[v.len() / 2], v[0], v[v.len() - 1])
}

fn main() {
    let a = args();
    let threads = if a.threads == 0 {
        parallel::current_threads()
    } else {
        a.threads
    };
    let mut cases = Vec::new();
    // One million points: the vertices of a bumpy sphere with their radial normals,
    // coloured by height.
    let pts = match &a.points {
        Some(p) => {
            let d = read_ply(p).expect("points");
            let values = d.points.iter().map(|p| p[1] as f32).collect();
            Case {
                name: p.display().to_string(),
                positions: d.points,
                normals: d.normals,
                faces: Vec::new(),
                values,
            }
        }
        None => {
            let m = bumpy_sphere(1001, 1000);
            let normals = m
                .vertices
                .iter()
                .map(|v| {
                    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    [(v[0] / n) as f32, (v[1] / n) as f32, (v[2] / n) as f32]
                })
                .collect();
            let values = m.vertices.iter().map(|v| v[1] as f32).collect();
            Case {
                name: "bumpy sphere points".into(),
                positions: m.vertices,
                normals: Some(normals),
                faces: Vec::new(),
                values,
            }
        }
    };
    cases.push(pts);
    let mesh = match &a.mesh {
        Some(p) => {
            let d = read_ply(p).expect("mesh");
            let values = d.points.iter().map(|p| p[1] as f32).collect();
            Case {
                name: p.display().to_string(),
                positions: d.points,
                normals: d.normals,
                faces: d.faces,
                values,
            }
        }
        None => {
            let m = bumpy_sphere(1001, 1000);
            let values = m.vertices.iter().map(|v| v[2] as f32).collect();
            Case {
                name: "bumpy sphere mesh".into(),
                positions: m.vertices,
                normals: None,
                faces: m.faces,
                values,
            }
        }
    };
    cases.push(mesh);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "threads {threads}, size {0}x{0}, runs {1}; load average before: {2}",
        a.size,
        a.runs,
        load.trim()
    );
    println!(
        "{:<22} {:>10} {:>20} {:>8} {:>8} {:>7} {:>10}",
        "case", "primitives", "render s", "cpu s", "Mprim/s", "png s", "1 thread ="
    );
    for c in &cases {
        let scene = Scene {
            positions: &c.positions,
            normals: c.normals.as_deref(),
            faces: &c.faces,
            values: Some(&c.values),
            colors: None,
        };
        let params = RenderParams {
            width: a.size,
            height: a.size,
            title: "height".into(),
            ..Default::default()
        };
        let go = || render(&scene, &params).expect("render");
        let mut img: Image = parallel::with_threads(threads, go);
        let mut times = Vec::new();
        let cpu0 = cpu_seconds();
        for _ in 0..a.runs {
            let t = Instant::now();
            img = parallel::with_threads(threads, go);
            times.push(t.elapsed().as_secs_f64());
        }
        let cpu = (cpu_seconds() - cpu0) / a.runs as f64;
        let t = Instant::now();
        let png = encode_png(&img).expect("png");
        let png_s = t.elapsed().as_secs_f64();
        let one = parallel::with_threads(1, go);
        let (m, lo, hi) = median(times);
        let n = if c.faces.is_empty() {
            c.positions.len()
        } else {
            c.faces.len()
        };
        println!(
            "{:<22} {:>10} {:>6.3} ({:.3}-{:.3}) {:>8.3} {:>8.2} {:>7.3} {:>10}",
            c.name,
            n,
            m,
            lo,
            hi,
            cpu,
            n as f64 / m / 1e6,
            png_s,
            if one == img { "yes" } else { "NO" }
        );
        if let Some(dir) = &a.save {
            std::fs::create_dir_all(dir).expect("folder");
            let name = if c.faces.is_empty() {
                "points.png"
            } else {
                "mesh.png"
            };
            write_png(&dir.join(name), &img).expect("write");
            let _ = png;
        }
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average after: {}", load.trim());
}
