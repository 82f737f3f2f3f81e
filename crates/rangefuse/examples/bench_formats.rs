//! Reading speed of the scanner formats: E57 (the `e57` crate) and LAS/LAZ (the `las`
//! crate), with PTX and XYZ for comparison, in samples per second, at 1 and 2 threads.
//!
//! ```text
//! cargo run --release -p rangefuse --example bench_formats -- [--points N] [--runs N] [--dir DIR] [--only WORD]
//! ```
//!
//! The files are synthetic and written by the benchmark into `--dir` (default: a
//! temporary folder, removed at the end): a terrestrial-scanner-like campaign of 4
//! gridded scans of a wavy surface, `--points` samples in all (default 10 million),
//! each scan with a pose. Written as
//! - E57 with coordinates as scaled integers of 0.1 mm, intensity and row/column
//!   indices (the typical structured export), and E57 with coordinates as doubles only;
//! - LAS 1.4 point format 0 (0.1 mm), one file of all samples, and LAZ of a fifth of
//!   them (LASzip decompression is far slower per sample);
//! - PTX and XYZ (ascii) of a tenth of them.
//!
//! The scaled E57 is also read with the `e57` crate's own record reader, for
//! comparison with the column decoder rangefuse uses (`io/e57_vector.rs`); its `load`
//! column is the default decoder's again.
//!
//! Two figures per file: the reader alone (`read_e57`, `read_las`, ... : file to scans
//! in their own frames) and `rangefuse::load` (file to a placed `ScanSet`: poses, origin,
//! f32 storage). Each is the median of `--runs` runs (default 5) after one warm-up
//! run: **warm cache** (the files were just written and read). The "other load"
//! column is the share of the machine's CPU time that other processes used while the
//! figures of that row were taken (from `/proc/stat`): the machine is shared, and
//! figures taken with other load well above 0 % understate the speed, 2-thread ones
//! most. The "per CPU-s" columns divide by the CPU time this process used instead
//! (all its threads), which other processes do not inflate: at 1 thread it is what one
//! free core gives.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use rangefuse::io::e57::{read_e57_with, Decoder, E57Scan};
use rangefuse::io::ptx::ptx_text;
use rangefuse::io::{read_e57, read_las, read_ptx, read_xyz, write_e57, write_las};
use rangefuse::{load, parallel, LoadOptions, NoProgress, Transform};

#[path = "common/cpu.rs"]
mod cpu;
use cpu::CpuSnapshot;

const USAGE: &str = "usage: bench_formats [--points N] [--runs N] [--dir DIR] [--only WORD]";

fn main() -> ExitCode {
    let mut points = 10_000_000usize;
    let mut runs = 5usize;
    let mut dir: Option<PathBuf> = None;
    let mut only: Option<String> = None;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut val = || it.next().unwrap_or_default();
        match a.as_str() {
            "--points" => points = val().parse().unwrap_or(points),
            "--runs" => runs = val().parse().unwrap_or(runs).max(1),
            "--dir" => dir = Some(PathBuf::from(val())),
            "--only" => only = Some(val()),
            _ => {
                eprintln!("{USAGE}");
                return ExitCode::from(2);
            }
        }
    }
    let tmp = tempfile::tempdir().expect("temporary folder");
    let dir = dir.unwrap_or_else(|| tmp.path().to_path_buf());
    std::fs::create_dir_all(&dir).expect("output folder");

    eprintln!(
        "writing the files ({points} samples) into {} ...",
        dir.display()
    );
    let scans = campaign(points);
    let files = write_files(&dir, &scans);
    println!("| file | samples | MB | threads | reader, ms | reader, Msamples/s | reader, Msamples per CPU-s | load, ms | load, Msamples/s | load, Msamples per CPU-s | other load |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for f in files
        .iter()
        .filter(|f| only.as_ref().is_none_or(|w| f.label.contains(w.as_str())))
    {
        let mb = std::fs::metadata(&f.path).map(|m| m.len()).unwrap_or(0) as f64 / 1e6;
        for threads in [1usize, 2] {
            let before = CpuSnapshot::take();
            let (read, load_t) = parallel::with_threads(threads, || {
                let read = timed(runs, || {
                    let n = (f.read)(&f.path);
                    assert_eq!(n, f.samples, "{}", f.path.display());
                });
                let load_t = timed(runs, || {
                    let set = load(
                        std::slice::from_ref(&f.path),
                        &LoadOptions::default(),
                        &NoProgress,
                    )
                    .expect("load");
                    assert_eq!(set.num_samples(), f.samples);
                });
                (read, load_t)
            });
            let others = match (before, CpuSnapshot::take()) {
                (Some(a), Some(b)) => a
                    .others_share(&b)
                    .map_or("-".to_string(), |v| format!("{:.0} %", v * 100.0)),
                _ => "-".to_string(),
            };
            let rate = |d: Duration| f.samples as f64 / d.as_secs_f64() / 1e6;
            let cpu_rate = |c: Option<f64>| {
                c.map_or("-".to_string(), |c| {
                    format!("{:.1}", f.samples as f64 / c / 1e6)
                })
            };
            println!(
                "| {} | {} | {mb:.0} | {threads} | {:.0} | {:.1} | {} | {:.0} | {:.1} | {} | {others} |",
                f.label,
                f.samples,
                read.0.as_secs_f64() * 1e3,
                rate(read.0),
                cpu_rate(read.1),
                load_t.0.as_secs_f64() * 1e3,
                rate(load_t.0),
                cpu_rate(load_t.1),
            );
        }
    }
    ExitCode::SUCCESS
}

/// Median wall time of `runs` calls after one warm-up call, and the mean CPU time of
/// this process per call (seconds, all threads; `None` below the clock's resolution).
fn timed(runs: usize, mut f: impl FnMut()) -> (Duration, Option<f64>) {
    f();
    let before = CpuSnapshot::take();
    let mut t: Vec<Duration> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed()
        })
        .collect();
    let cpu = match (before, CpuSnapshot::take()) {
        (Some(a), Some(b)) if b.own > a.own + 20 => {
            Some((b.own - a.own) as f64 / ticks_per_second() / runs as f64)
        }
        _ => None,
    };
    t.sort();
    (t[t.len() / 2], cpu)
}

/// The kernel's clock ticks per second for `/proc` CPU times (USER_HZ, 100 on Linux).
fn ticks_per_second() -> f64 {
    100.0
}

/// 4 gridded scans of a wavy surface, `total` samples in all, each with a pose.
fn campaign(total: usize) -> Vec<E57Scan> {
    let per = total / 4;
    let cols = ((per as f64 * 1.6).sqrt() as usize).max(2);
    let rows = per / cols;
    (0..4)
        .map(|k| {
            let mut s = E57Scan {
                name: format!("station{k}"),
                rotation: {
                    let a = 0.4 * k as f64;
                    [0.0, 0.0, (a / 2.0).sin(), (a / 2.0).cos()]
                },
                translation: [10.0 * k as f64, 3.0, 1.5],
                grid_size: Some([rows as u32, cols as u32]),
                step: Some(1e-4),
                ..Default::default()
            };
            s.points.reserve(rows * cols);
            for c in 0..cols {
                for r in 0..rows {
                    let (x, y) = (c as f64 * 0.002, r as f64 * 0.002);
                    let z = 5.0 + 0.05 * (x * 7.0).sin() * (y * 5.0).cos();
                    s.points.push([x, y, z]);
                    s.intensity.push(((c * 7 + r * 3) % 256) as f32 / 255.0);
                    s.row_column.push([r as u32, c as u32]);
                }
            }
            s
        })
        .collect()
}

struct BenchFile {
    label: &'static str,
    path: PathBuf,
    samples: usize,
    read: fn(&Path) -> usize,
}

fn write_files(dir: &Path, scans: &[E57Scan]) -> Vec<BenchFile> {
    let total: usize = scans.iter().map(|s| s.points.len()).sum();
    let mut out = Vec::new();

    let e57 = dir.join("campaign-scaled.e57");
    write_e57(&e57, scans).expect("write E57");
    out.push(BenchFile {
        label: "E57, 4 scans, scaled-integer xyz + intensity + row/column",
        path: e57,
        samples: total,
        read: |p| read_e57(p).expect("E57").iter().map(|s| s.len()).sum(),
    });
    out.push(BenchFile {
        label: "same E57, points decoded by the e57 crate's record reader",
        path: dir.join("campaign-scaled.e57"),
        samples: total,
        read: |p| {
            read_e57_with(p, Decoder::Crate)
                .expect("E57")
                .iter()
                .map(|s| s.len())
                .sum()
        },
    });
    let plain: Vec<E57Scan> = scans
        .iter()
        .map(|s| E57Scan {
            name: s.name.clone(),
            points: s.points.clone(),
            rotation: s.rotation,
            translation: s.translation,
            ..Default::default()
        })
        .collect();
    let e57d = dir.join("campaign-doubles.e57");
    write_e57(&e57d, &plain).expect("write E57");
    drop(plain);
    out.push(BenchFile {
        label: "E57, 4 scans, double xyz only",
        path: e57d,
        samples: total,
        read: |p| read_e57(p).expect("E57").iter().map(|s| s.len()).sum(),
    });

    // The campaign in the world frame, for the formats without poses.
    let world: Vec<[f64; 3]> = scans
        .iter()
        .flat_map(|s| {
            let t = Transform::from_rotation_translation(
                Transform::quaternion_matrix(s.rotation),
                s.translation,
            );
            s.points.iter().map(move |p| t.apply_point(*p))
        })
        .collect();
    let inten: Vec<u16> = (0..world.len()).map(|i| (i % 65536) as u16).collect();
    let las = dir.join("campaign.las");
    write_las(&las, &world, &inten, 1e-4).expect("write LAS");
    out.push(BenchFile {
        label: "LAS 1.4, format 0",
        path: las,
        samples: world.len(),
        read: |p| read_las(p).expect("LAS").len(),
    });
    let fifth = world.len() / 5;
    let laz = dir.join("campaign.laz");
    write_las(&laz, &world[..fifth], &inten[..fifth], 1e-4).expect("write LAZ");
    out.push(BenchFile {
        label: "LAZ, format 0",
        path: laz,
        samples: fifth,
        read: |p| read_las(p).expect("LAZ").len(),
    });

    // A tenth of the first scan as PTX (all cells valid) and as XYZ.
    let s = &scans[0];
    let [rows, cols] = s.grid_size.unwrap().map(|v| v as usize);
    let cols10 = (cols / 10).max(1);
    let n10 = cols10 * rows;
    let pts: Vec<Option<[f64; 4]>> = s.points[..n10]
        .iter()
        .zip(&s.intensity)
        .map(|(p, i)| Some([p[0], p[1], p[2], *i as f64]))
        .collect();
    let pose = Transform::from_rotation_translation(
        Transform::quaternion_matrix(s.rotation),
        s.translation,
    );
    let ptx = dir.join("station0.ptx");
    std::fs::write(&ptx, ptx_text(cols10, rows, &pose, &pts)).expect("write PTX");
    out.push(BenchFile {
        label: "PTX (ascii), 1 scan",
        path: ptx,
        samples: n10,
        read: |p| read_ptx(p).expect("PTX").iter().map(|s| s.len()).sum(),
    });
    let xyz = dir.join("station0.xyz");
    let text: String = s.points[..n10]
        .iter()
        .map(|p| format!("{:.4} {:.4} {:.4}\n", p[0], p[1], p[2]))
        .collect();
    std::fs::write(&xyz, text).expect("write XYZ");
    out.push(BenchFile {
        label: "XYZ (ascii)",
        path: xyz,
        samples: n10,
        read: |p| read_xyz(p).expect("XYZ").iter().map(|s| s.len()).sum(),
    });
    out
}
