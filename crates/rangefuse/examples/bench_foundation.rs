//! Whole-pipeline timings of the foundation stages on the Stanford bunny range scans
//! (10 ASCII PLY scans, 362,272 samples): loading (the ASCII files as shipped, and the
//! same scans written as binary PLY), normals, and the symmetric kNN graph (k = 16) of
//! the union of all samples, for 1 and 2 threads. Prints Markdown tables with
//! throughput in points per second.
//!
//! ```text
//! cargo run --release -p rangefuse --example bench_foundation -- \
//!     [--runs N] [--retries N] [--threads 1,2] [--conf path/to/bun.conf] [--proto] [--only WORD]
//! ```
//!
//! The data set is `--conf`, else `$RANGEFUSE_BUNNY_CONF`, else the first that exists of
//! `<repo>/data/bunny/bun.conf` and `<repo>/../shared/data/stanford-bunny-range/bun.conf`;
//! when there is none (or the given file does not exist) the benchmark says so and exits
//! with status 0: nothing to time.
//!
//! Every figure is the median of `--runs` runs (default 7) after one untimed warm-up
//! run. All files are read once before timing, so the figures are warm-cache. The
//! "other load" column is the share of the machine's CPU time that *other* processes
//! used while a stage was timed (from `/proc/stat`; `-` when the stage is too short for
//! its 10 ms resolution). A stage measured while others used more than 10 % is measured
//! again, up to `--retries` times (default 3), and the quietest measurement kept;
//! figures still showing other load well above 0 % are unreliable, 2-thread ones most.
//!
//! `--proto` also times prototypes of faster kNN-graph construction and PLY parsing
//! (modules `proto` and `proto_load`), candidates for `spatial/knn_graph.rs`,
//! `spatial/kdtree.rs` and `io/ply/read.rs`; each is checked against the library's
//! result before it is timed.

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use rangefuse::io::ply::{parse_ply, read_ply, write_ply, Encoding, PlyOutput, Positions};
use rangefuse::io::read_conf;
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::parallel;
use rangefuse::spatial::{KdTree, KnnGraph};
use rangefuse::{load, LoadOptions, NoProgress, ScanSet};

#[path = "common/cpu.rs"]
mod cpu;
use cpu::CpuSnapshot;

/// Neighbours per sample of the kNN graph (the issue's figure, and `NormalParams::k`).
const K: usize = 16;
/// The union graph's goal on the 2-core reference machine, seconds.
const KNN_GOAL_S: f64 = 0.5;

const USAGE: &str = "\
usage: bench_foundation [--runs N] [--retries N] [--threads 1,2] [--conf bun.conf] [--proto] [--only WORDS]
  --runs N        timed runs per figure, median reported (default 7)
  --retries N     repeat a stage up to N more times while other processes use more than
                  10 % of the CPU, keeping the quietest measurement (default 3)
  --threads LIST  thread counts to run every stage with (default 1,2; 0 = one per core)
  --conf PATH     the bunny bun.conf (default: see the example's docs)
  --proto         also time the prototypes (faster kNN graph and PLY parsing)
  --only WORDS    time only the stages whose name contains one of the '|'-separated
                  words, e.g. --only 'knn' or --only 'load|parse'";

struct Args {
    runs: usize,
    retries: usize,
    threads: Vec<usize>,
    conf: Option<PathBuf>,
    proto: bool,
    only: Option<Vec<String>>,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        runs: 7,
        retries: 3,
        threads: vec![1, 2],
        conf: None,
        proto: false,
        only: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| it.next().ok_or_else(|| format!("{name} needs a value"));
        match arg.as_str() {
            "--runs" => {
                let v = value("--runs")?;
                a.runs = v
                    .parse()
                    .map_err(|_| format!("--runs: '{v}' is not a number"))?;
                if a.runs == 0 {
                    return Err("--runs must be at least 1".into());
                }
            }
            "--retries" => {
                let v = value("--retries")?;
                a.retries = v
                    .parse()
                    .map_err(|_| format!("--retries: '{v}' is not a number"))?;
            }
            "--threads" => {
                let v = value("--threads")?;
                a.threads = v
                    .split(',')
                    .map(|t| {
                        t.trim()
                            .parse()
                            .map_err(|_| format!("--threads: '{t}' is not a number"))
                    })
                    .collect::<Result<_, _>>()?;
            }
            "--conf" => a.conf = Some(PathBuf::from(value("--conf")?)),
            "--proto" => a.proto = true,
            "--only" => {
                let v = value("--only")?.to_lowercase();
                a.only = Some(v.split('|').map(|w| w.trim().to_string()).collect());
            }
            // Passed by `cargo bench`-style runners: nothing to do.
            "--bench" => {}
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument '{other}'\n{USAGE}")),
        }
    }
    Ok(a)
}

/// The bunny `.conf`: `--conf`, else `$RANGEFUSE_BUNNY_CONF` (both must exist when
/// given), else the first of the repository's copy and the shared data folder beside the
/// repository that exists.
fn find_conf(explicit: Option<&Path>) -> Result<PathBuf, String> {
    let given = explicit.map(|p| ("--conf", p.to_path_buf())).or_else(|| {
        std::env::var_os("RANGEFUSE_BUNNY_CONF").map(|p| ("RANGEFUSE_BUNNY_CONF", p.into()))
    });
    if let Some((from, p)) = given {
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!("{from} {}: no such file", p.display()))
        };
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let tried = [
        repo.join("data/bunny/bun.conf"),
        repo.join("../shared/data/stanford-bunny-range/bun.conf"),
    ];
    for p in &tried {
        if p.is_file() {
            return Ok(p.canonicalize().unwrap_or_else(|_| p.clone()));
        }
    }
    let list: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
    Err(format!(
        "no bunny data set found (looked for {}); set RANGEFUSE_BUNNY_CONF or pass --conf",
        list.join(" and ")
    ))
}

/// Median, min and max of the timed runs of one stage.
#[derive(Clone, Copy)]
struct Stats {
    median: Duration,
    min: Duration,
    max: Duration,
    /// Share of the CPU time other processes used while the runs were timed.
    others: Option<f64>,
}

impl Stats {
    fn of(mut v: Vec<Duration>, others: Option<f64>) -> Stats {
        v.sort();
        let n = v.len();
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            (v[n / 2 - 1] + v[n / 2]) / 2
        };
        Stats {
            median,
            min: v[0],
            max: v[n - 1],
            others,
        }
    }

    fn s(&self) -> f64 {
        self.median.as_secs_f64()
    }

    fn ms(&self) -> f64 {
        self.s() * 1e3
    }
}

/// Times `f` `runs` times after one untimed warm-up; each run's result is dropped
/// outside the timed span.
fn time_runs<T>(runs: usize, mut f: impl FnMut() -> T) -> Stats {
    time_runs_with(runs, || (), |()| f())
}

/// Like [`time_runs`], but `setup` (untimed) makes a fresh input for every run.
fn time_runs_with<I, T>(
    runs: usize,
    mut setup: impl FnMut() -> I,
    mut f: impl FnMut(I) -> T,
) -> Stats {
    drop(f(setup()));
    let mut v = Vec::with_capacity(runs);
    let before = CpuSnapshot::take();
    for _ in 0..runs {
        let input = setup();
        let t = Instant::now();
        let out = std::hint::black_box(f(input));
        v.push(t.elapsed());
        drop(out);
    }
    let others = before
        .zip(CpuSnapshot::take())
        .and_then(|(a, b)| a.others_share(&b));
    Stats::of(v, others)
}

/// Other processes' share of the CPU above which a stage's measurement is repeated.
const BUSY: f64 = 0.10;

/// `time()`, repeated up to `retries` more times while other processes used more than
/// [`BUSY`] of the CPU during it; the quietest measurement is kept.
fn quiet(retries: usize, time: &mut dyn FnMut() -> Stats) -> Stats {
    let mut best = time();
    for _ in 0..retries {
        if best.others.is_none_or(|o| o <= BUSY) {
            break;
        }
        let s = time();
        if s.others.unwrap_or(0.0) < best.others.unwrap_or(0.0) {
            best = s;
        }
    }
    best
}

/// Reads every file's bytes with a plain `BufReader::read_to_end`, files in parallel as
/// `io::load` reads them. Returns the number of bytes.
fn raw_read(files: &[PathBuf]) -> std::io::Result<usize> {
    let sizes = parallel::map_slice(files, |p| -> std::io::Result<usize> {
        let mut buf = Vec::new();
        BufReader::new(File::open(p)?).read_to_end(&mut buf)?;
        Ok(std::hint::black_box(buf).len())
    });
    sizes.into_iter().sum()
}

/// Writes every scan named by `conf` as binary little-endian PLY into `dir` (f32
/// positions and the range grid, in the scan's own frame, as in the ASCII file), with a
/// copy of the `.conf` naming them. Returns the new `.conf` and the scan files.
fn write_binary_copy(conf: &Path, dir: &Path) -> Result<(PathBuf, Vec<PathBuf>), String> {
    let text = std::fs::read_to_string(conf).map_err(|e| format!("{}: {e}", conf.display()))?;
    let align = read_conf(conf).map_err(|e| e.to_string())?;
    let mut files = Vec::new();
    for s in &align.scans {
        let data = read_ply(&s.path).map_err(|e| e.to_string())?;
        let pts: Vec<[f32; 3]> = data.points.iter().map(|p| p.map(|v| v as f32)).collect();
        let mut out = PlyOutput::points(Positions::F32(&pts));
        out.grid = data.grid.as_ref();
        let name = s
            .path
            .file_name()
            .ok_or_else(|| format!("{}: no file name", s.path.display()))?;
        let dst = dir.join(name);
        write_ply(&dst, &out, Encoding::BinaryLittleEndian).map_err(|e| e.to_string())?;
        files.push(dst);
    }
    let dst_conf = dir.join(conf.file_name().unwrap_or("scans.conf".as_ref()));
    std::fs::write(&dst_conf, text).map_err(|e| format!("{}: {e}", dst_conf.display()))?;
    Ok((dst_conf, files))
}

/// `io::load` of one `.conf`. The set was loaded once before timing, so a failure here
/// means the files changed during the run.
fn load_set(conf: &Path) -> ScanSet {
    match load(&[conf.to_path_buf()], &LoadOptions::default(), &NoProgress) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("bench_foundation: load failed during timing: {e}");
            std::process::exit(1);
        }
    }
}

/// Every file's bytes, to time parsing alone.
fn in_memory(files: &[PathBuf]) -> std::io::Result<Vec<(PathBuf, Vec<u8>)>> {
    files
        .iter()
        .map(|f| Ok((f.clone(), std::fs::read(f)?)))
        .collect()
}

/// `parse_ply` of every in-memory file, files in parallel; the number of samples.
fn parse_all(mem: &[(PathBuf, Vec<u8>)]) -> usize {
    parallel::map_slice(mem, |(p, b)| {
        parse_ply(b, p).map(|d| d.points.len()).unwrap_or(0)
    })
    .iter()
    .sum()
}

/// One line of the results table.
struct Row {
    name: String,
    threads: usize,
    stats: Stats,
    points: usize,
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("bench_foundation: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<ExitCode, String> {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("bench_foundation: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let conf = match find_conf(args.conf.as_deref()) {
        Ok(c) => c,
        Err(e) => {
            println!("bench_foundation: SKIPPED: {e}");
            return Ok(ExitCode::SUCCESS);
        }
    };
    let files: Vec<PathBuf> = match read_conf(&conf) {
        Ok(a) => a.scans.into_iter().map(|s| s.path).collect(),
        Err(e) => {
            println!("bench_foundation: SKIPPED: {e}");
            return Ok(ExitCode::SUCCESS);
        }
    };
    if let Some(missing) = files.iter().find(|f| !f.is_file()) {
        println!(
            "bench_foundation: SKIPPED: {} names {}, which does not exist",
            conf.display(),
            missing.display()
        );
        return Ok(ExitCode::SUCCESS);
    }

    // Load once (checks the set, warms the page cache) and make the binary copy.
    let set = load(
        std::slice::from_ref(&conf),
        &LoadOptions::default(),
        &NoProgress,
    )
    .map_err(|e| e.to_string())?;
    let ascii_bytes = raw_read(&files).map_err(|e| format!("reading the scans: {e}"))?;
    let n_points = set.num_samples();
    let tmp = tempfile::tempdir().map_err(|e| format!("cannot make a temporary directory: {e}"))?;
    let (bin_conf, bin_files) = write_binary_copy(&conf, tmp.path())
        .map_err(|e| format!("writing the binary copy: {e}"))?;
    let bin_bytes = raw_read(&bin_files).map_err(|e| format!("reading the binary copy: {e}"))?;
    let bin_set = load_set(&bin_conf);
    // ASCII values are parsed to f64, binary ones stored as f32, so after the pose the
    // two differ by float rounding only.
    let max_diff = bin_set
        .range_maps
        .iter()
        .zip(&set.range_maps)
        .flat_map(|(a, b)| a.points.iter().zip(&b.points))
        .flat_map(|(p, q)| (0..3).map(move |i| (p[i] - q[i]).abs()))
        .fold(0f32, f32::max);
    if bin_set.num_samples() != n_points || max_diff > 1e-6 {
        return Err(format!(
            "the binary copy loads {} samples (ASCII {n_points}), max coordinate difference {max_diff}",
            bin_set.num_samples()
        ));
    }
    let points: Vec<[f32; 3]> = set
        .range_maps
        .iter()
        .flat_map(|r| r.points.iter().copied())
        .collect();
    let ascii_mem = in_memory(&files).map_err(|e| e.to_string())?;
    let bin_mem = in_memory(&bin_files).map_err(|e| e.to_string())?;
    if args.proto {
        // The prototype parser must read exactly what the library reads.
        for (path, bytes) in ascii_mem.iter().chain(&bin_mem) {
            let same = match (parse_ply(bytes, path), proto_load::parse(bytes, path)) {
                (Ok(l), Ok(p)) => l.points == p.points && l.grid.map(|g| g.cells) == Some(p.cells),
                _ => false,
            };
            if !same {
                return Err(format!(
                    "prototype parser disagrees with parse_ply on {}",
                    path.display()
                ));
            }
        }
        for (c, s) in [(&conf, &set), (&bin_conf, &bin_set)] {
            let lib: Vec<&Vec<[f32; 3]>> = s.range_maps.iter().map(|r| &r.points).collect();
            let dropped: usize = s.range_maps.iter().map(|r| r.dropped_nonfinite).sum();
            let same = proto_load::load_points(c).is_ok_and(|p| p.iter().eq(lib.iter().copied()));
            if !same || dropped > 0 {
                return Err(format!(
                    "prototype load disagrees with io::load on {}",
                    c.display()
                ));
            }
        }
    }

    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    println!("# rangefuse foundation benchmark");
    println!();
    println!(
        "- data: `{}`: {} scans, {} samples",
        conf.display(),
        files.len(),
        n_points
    );
    println!(
        "- bytes: ASCII {ascii_bytes} ({:.1} MB); binary little-endian copy {bin_bytes} ({:.1} MB)",
        ascii_bytes as f64 / 1e6,
        bin_bytes as f64 / 1e6
    );
    println!(
        "- median of {} timed runs after 1 warm-up; page cache warm; a stage is measured \
         again (up to {} times) while other processes use more than {:.0} % of the CPU",
        args.runs,
        args.retries,
        BUSY * 100.0
    );
    println!("- cores: {cores}; k = {K}");
    println!();

    let only = args.only.clone();
    let want = move |name: &str| {
        let name = name.to_lowercase();
        only.as_ref()
            .is_none_or(|ws| ws.iter().any(|w| name.contains(w.as_str())))
    };
    let mut rows: Vec<Row> = Vec::new();
    let mut splits: Vec<(usize, [Stats; 3])> = Vec::new();
    for &t in &args.threads {
        parallel::with_threads(t, || {
            let t_eff = parallel::current_threads();
            let (runs, retries) = (args.runs, args.retries);
            let mut stage = |name: &str, time: &mut dyn FnMut() -> Stats| {
                if want(name) {
                    rows.push(Row {
                        name: name.into(),
                        threads: t_eff,
                        stats: quiet(retries, time),
                        points: n_points,
                    });
                }
            };
            stage("raw read ASCII (BufReader::read_to_end)", &mut || {
                time_runs(runs, || raw_read(&files).ok())
            });
            stage("load ASCII (io::load)", &mut || {
                time_runs(runs, || load_set(&conf))
            });
            stage("load split: parse_ply ASCII from memory", &mut || {
                time_runs(runs, || parse_all(&ascii_mem))
            });
            stage("raw read binary (BufReader::read_to_end)", &mut || {
                time_runs(runs, || raw_read(&bin_files).ok())
            });
            stage("load binary (io::load)", &mut || {
                time_runs(runs, || load_set(&bin_conf))
            });
            stage("load split: parse_ply binary from memory", &mut || {
                time_runs(runs, || parse_all(&bin_mem))
            });
            stage("normals (normals::estimate_all)", &mut || {
                time_runs_with(
                    runs,
                    || set.clone(),
                    |mut s| {
                        estimate_all(&mut s, &NormalParams::default(), &NoProgress);
                        s
                    },
                )
            });
            stage("kNN graph, union (KnnGraph::build)", &mut || {
                time_runs(runs, || KnnGraph::build(&points, K))
            });
            stage("kNN graph, per range map, summed", &mut || {
                time_runs(runs, || {
                    set.range_maps
                        .iter()
                        .map(|r| KnnGraph::build(&r.points, K))
                        .collect::<Vec<_>>()
                })
            });
            if want("knn graph, union split") {
                let build = quiet(retries, &mut || time_runs(runs, || KdTree::new(&points)));
                let tree = KdTree::new(&points);
                let query = quiet(retries, &mut || {
                    time_runs(runs, || tree.knn_of_indexed(&points, K))
                });
                let (knn, d2) = tree.knn_of_indexed(&points, K);
                let sym = quiet(retries, &mut || {
                    time_runs(runs, || KnnGraph::from_knn(points.len(), K, &knn, &d2))
                });
                splits.push((t_eff, [build, query, sym]));
            }
            if !args.proto {
                return;
            }
            let proto_all = |mem: &[(PathBuf, Vec<u8>)]| -> usize {
                parallel::map_slice(mem, |(p, b)| {
                    proto_load::parse(b, p).map(|d| d.points.len()).unwrap_or(0)
                })
                .iter()
                .sum()
            };
            stage(
                "proto parse ASCII from memory (one loop per element)",
                &mut || time_runs(runs, || proto_all(&ascii_mem)),
            );
            stage(
                "proto parse binary from memory (one loop per element)",
                &mut || time_runs(runs, || proto_all(&bin_mem)),
            );
            stage(
                "proto load ASCII (proto parse; parse and place per file in parallel)",
                &mut || time_runs(runs, || proto_load::load_points(&conf).map(|p| p.len())),
            );
            stage(
                "proto load binary (proto parse; parse and place per file in parallel)",
                &mut || time_runs(runs, || proto_load::load_points(&bin_conf).map(|p| p.len())),
            );
            let reference = KnnGraph::build(&points, K);
            for (name, build) in proto::VARIANTS {
                if want(name) {
                    let same = if build(&points, K) == reference {
                        ""
                    } else {
                        " (DIFFERS from KnnGraph::build)"
                    };
                    stage(&format!("{name}{same}"), &mut || {
                        time_runs(runs, || build(&points, K))
                    });
                }
            }
            let (knn, d2) = KdTree::new(&points).knn_of_indexed(&points, K);
            stage(
                "proto part: KdTree::new + queries with scratch, in-place row sort",
                &mut || time_runs(runs, || proto::knn_rows(&points, K)),
            );
            stage("proto part: parallel symmetrise", &mut || {
                time_runs(runs, || {
                    proto::symmetrize(points.len(), K, |i| {
                        (&knn[i * K..i * K + K], &d2[i * K..i * K + K])
                    })
                })
            });
        });
    }

    println!("| stage | threads | median ms | min-max ms | Mpoints/s | other load |");
    println!("|---|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {} | {:.1} | {:.1}-{:.1} | {:.2} | {} |",
            r.name,
            r.threads,
            r.stats.ms(),
            r.stats.min.as_secs_f64() * 1e3,
            r.stats.max.as_secs_f64() * 1e3,
            r.points as f64 / r.stats.s() / 1e6,
            r.stats
                .others
                .map(|o| format!("{:.0} %", o * 100.0))
                .unwrap_or_else(|| "-".into())
        );
    }
    if !splits.is_empty() {
        println!();
        println!("Where the union graph's time goes (medians, ms):");
        println!();
        println!("| threads | KdTree::new | knn_of_indexed | from_knn | sum |");
        println!("|---:|---:|---:|---:|---:|");
        for (t, [b, q, s]) in &splits {
            println!(
                "| {t} | {:.1} | {:.1} | {:.1} | {:.1} |",
                b.ms(),
                q.ms(),
                s.ms(),
                b.ms() + q.ms() + s.ms()
            );
        }
    }

    println!();
    println!("Ratios (of medians):");
    println!();
    let find = |name: &str, t: usize| {
        rows.iter()
            .find(|r| r.name.starts_with(name) && r.threads == t)
            .map(|r| r.stats.s())
    };
    let ratio = |label: &str, a: Option<f64>, b: Option<f64>| {
        if let (Some(a), Some(b)) = (a, b) {
            println!("- {label} = {:.2}", a / b);
        }
    };
    let mut counts: Vec<usize> = args
        .threads
        .iter()
        .map(|&t| if t == 0 { cores } else { t })
        .collect();
    counts.dedup();
    for &t in &counts {
        let f = |name: &str| find(name, t);
        ratio(
            &format!("{t} thread(s): load ASCII / raw read ASCII"),
            f("load ASCII"),
            f("raw read ASCII"),
        );
        ratio(
            &format!("{t} thread(s): load binary / raw read binary"),
            f("load binary"),
            f("raw read binary"),
        );
        ratio(
            &format!("{t} thread(s): load binary / raw read ASCII"),
            f("load binary"),
            f("raw read ASCII"),
        );
        ratio(
            &format!("{t} thread(s): load ASCII / load binary"),
            f("load ASCII"),
            f("load binary"),
        );
        ratio(
            &format!("{t} thread(s): kNN union / kNN per range map summed"),
            f("kNN graph, union"),
            f("kNN graph, per range map"),
        );
        if let Some(u) = f("kNN graph, union") {
            let verdict = if u <= KNN_GOAL_S { "meets" } else { "MISSES" };
            println!("- {t} thread(s): kNN graph of the union, {u:.3} s, {verdict} the {KNN_GOAL_S} s goal");
        }
    }
    if let (Some(&a), Some(&b)) = (counts.first(), counts.get(1)) {
        for name in [
            "load ASCII",
            "load binary",
            "normals",
            "kNN graph, union",
            "kNN graph, per range map",
        ] {
            ratio(
                &format!("{name}: {a} thread(s) / {b} threads"),
                find(name, a),
                find(name, b),
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Prototype kNN-graph construction, candidates for `spatial/kdtree.rs` and
/// `spatial/knn_graph.rs`; `main` checks each against `KnnGraph::build`. They use
/// `kiddo` and `rayon` directly only because this is a prototype: in the library they
/// belong behind `spatial/kdtree.rs` and `parallel.rs` (habits 6 and 7).
mod proto {
    use std::num::NonZero;

    use kiddo::{ImmutableKdTree, SquaredEuclidean};
    use rayon::prelude::*;

    use super::*;

    type Builder = fn(&[[f32; 3]], usize) -> KnnGraph;

    pub const VARIANTS: &[(&str, Builder)] = &[
        (
            "proto A: queries with scratch, in-place row sort; from_knn",
            a,
        ),
        ("proto B: knn_of_indexed; parallel symmetrise", b),
        ("proto C: A's queries + parallel symmetrise", c),
    ];

    fn a(points: &[[f32; 3]], k: usize) -> KnnGraph {
        let (knn, d2) = knn_rows(points, k);
        KnnGraph::from_knn(points.len(), k, &knn, &d2)
    }

    fn b(points: &[[f32; 3]], k: usize) -> KnnGraph {
        let (knn, d2) = KdTree::new(points).knn_of_indexed(points, k);
        symmetrize(points.len(), k, |i| {
            (&knn[i * k..i * k + k], &d2[i * k..i * k + k])
        })
    }

    fn c(points: &[[f32; 3]], k: usize) -> KnnGraph {
        let (knn, d2) = knn_rows(points, k);
        symmetrize(points.len(), k, |i| {
            (&knn[i * k..i * k + k], &d2[i * k..i * k + k])
        })
    }

    /// `KdTree::knn_of_indexed` with one kiddo query scratch per rayon task and the
    /// rows sorted in place (the library's `sort_row` goes through a temporary vector,
    /// and `nearest` copies kiddo's result into a second one).
    pub fn knn_rows(points: &[[f32; 3]], k: usize) -> (Vec<u32>, Vec<f32>) {
        let n = points.len();
        let mut idx = vec![u32::MAX; n * k];
        let mut d2 = vec![f32::INFINITY; n * k];
        let (Some(q), false) = (NonZero::new((k + 1).min(n)), k == 0) else {
            return (idx, d2);
        };
        let Ok(tree) = ImmutableKdTree::<f32, 3>::new_from_slice(points) else {
            return (idx, d2);
        };
        idx.par_chunks_mut(k)
            .zip(d2.par_chunks_mut(k))
            .enumerate()
            .for_each_init(
                || tree.create_scratch::<SquaredEuclidean<f32>>(),
                |scratch, (i, (ri, rd))| {
                    let found = tree
                        .query(&points[i])
                        .nearest_n::<SquaredEuclidean<f32>>(q)
                        .with_scratch(scratch)
                        .execute();
                    let mut m = 0;
                    for nb in found {
                        // Skip the query point itself (but keep exact duplicates of it).
                        if nb.item as usize != i && m < k {
                            ri[m] = nb.item;
                            rd[m] = nb.distance;
                            m += 1;
                        }
                    }
                    // By (distance, index); kiddo's rows are sorted by distance already, so
                    // this insertion sort is linear.
                    for a in 1..m {
                        let (d, x) = (rd[a], ri[a]);
                        let mut b = a;
                        while b > 0 && rd[b - 1].total_cmp(&d).then(ri[b - 1].cmp(&x)).is_gt() {
                            rd[b] = rd[b - 1];
                            ri[b] = ri[b - 1];
                            b -= 1;
                        }
                        rd[b] = d;
                        ri[b] = x;
                    }
                },
            );
        (idx, d2)
    }

    /// Rows per parallel task of [`symmetrize`].
    const CHUNK: usize = 2048;

    /// The symmetric graph of directed rows, equal to `KnnGraph::from_directed`'s:
    /// `row(i)` gives the neighbour indices and squared lengths of `i` (entries
    /// `u32::MAX` are padding; a row never lists itself nor a neighbour twice). Three
    /// passes, each edge touched once:
    ///
    /// 1. rows in parallel, in chunks of [`CHUNK`]: the row sorted by neighbour index,
    ///    and for each edge i -> j that j does not list (7 % of the bunny's edges) the
    ///    reverse edge (j, i, length), in increasing i;
    /// 2. the (few) reverse edges bucketed by target with a counting sort, stable so
    ///    that each target's sources stay increasing; the CSR offsets summed;
    /// 3. chunks in parallel, each writing its own slice of the output: a row is the
    ///    merge of its sorted own row with its reverse edges (disjoint sets).
    ///
    /// `from_directed` scans row j for i twice per edge and sorts every row through a
    /// temporary vector, all on one thread.
    pub fn symmetrize<'a>(
        n: usize,
        k: usize,
        row: impl Fn(usize) -> (&'a [u32], &'a [f32]) + Sync,
    ) -> KnnGraph {
        struct Part {
            own_count: Vec<u32>,
            own: Vec<(u32, f32)>,
            rev: Vec<(u32, u32, f32)>,
        }
        let chunks = n.div_ceil(CHUNK);
        let parts: Vec<Part> = (0..chunks)
            .into_par_iter()
            .map(|c| {
                let rows = c * CHUNK..((c + 1) * CHUNK).min(n);
                let mut p = Part {
                    own_count: Vec::with_capacity(rows.len()),
                    own: Vec::new(),
                    rev: Vec::new(),
                };
                p.own.reserve(rows.len() * k);
                for i in rows {
                    let start = p.own.len();
                    let (nb, d2) = row(i);
                    for (&j, &d) in nb.iter().zip(d2) {
                        if j == u32::MAX {
                            continue;
                        }
                        let len = d.sqrt();
                        p.own.push((j, len));
                        if !row(j as usize).0.contains(&(i as u32)) {
                            p.rev.push((j, i as u32, len));
                        }
                    }
                    insertion_sort_by_index(&mut p.own[start..]);
                    p.own_count.push((p.own.len() - start) as u32);
                }
                p
            })
            .collect();
        let mut rev_off = vec![0usize; n + 1];
        for r in parts.iter().flat_map(|p| &p.rev) {
            rev_off[r.0 as usize + 1] += 1;
        }
        for i in 0..n {
            rev_off[i + 1] += rev_off[i];
        }
        let mut rev: Vec<(u32, f32)> = vec![(0, 0.0); rev_off[n]];
        let mut fill = rev_off[..n].to_vec();
        for &(j, i, len) in parts.iter().flat_map(|p| &p.rev) {
            rev[fill[j as usize]] = (i, len);
            fill[j as usize] += 1;
        }
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0usize);
        for (i, &own) in parts.iter().flat_map(|p| &p.own_count).enumerate() {
            offsets.push(offsets[i] + own as usize + rev_off[i + 1] - rev_off[i]);
        }
        let total = offsets[n];
        let mut neighbors = vec![0u32; total];
        let mut lengths = vec![0f32; total];
        let mut slices = Vec::with_capacity(chunks);
        let (mut nb_rest, mut ln_rest) = (&mut neighbors[..], &mut lengths[..]);
        for c in 0..chunks {
            let len = offsets[((c + 1) * CHUNK).min(n)] - offsets[c * CHUNK];
            let (nb, nr) = std::mem::take(&mut nb_rest).split_at_mut(len);
            let (ln, lr) = std::mem::take(&mut ln_rest).split_at_mut(len);
            slices.push((nb, ln));
            (nb_rest, ln_rest) = (nr, lr);
        }
        parts
            .par_iter()
            .zip(slices)
            .enumerate()
            .for_each(|(c, (p, (nb, ln)))| {
                let (mut o, mut w) = (0usize, 0usize);
                for (r, &count) in p.own_count.iter().enumerate() {
                    let i = c * CHUNK + r;
                    let own = &p.own[o..o + count as usize];
                    o += own.len();
                    let back = &rev[rev_off[i]..rev_off[i + 1]];
                    let (mut a, mut b) = (0, 0);
                    while a < own.len() || b < back.len() {
                        let e = if b == back.len() || (a < own.len() && own[a].0 < back[b].0) {
                            a += 1;
                            own[a - 1]
                        } else {
                            b += 1;
                            back[b - 1]
                        };
                        (nb[w], ln[w]) = e;
                        w += 1;
                    }
                }
            });
        KnnGraph {
            offsets,
            neighbors,
            lengths,
            k,
        }
    }

    fn insertion_sort_by_index(v: &mut [(u32, f32)]) {
        for a in 1..v.len() {
            let x = v[a];
            let mut b = a;
            while b > 0 && v[b - 1].0 > x.0 {
                v[b] = v[b - 1];
                b -= 1;
            }
            v[b] = x;
        }
    }
}

/// A prototype PLY body parser with one tight loop per element kind, to measure how far
/// `io::ply::parse_ply` is from what the bytes allow. It reads what the Stanford scans
/// and their binary copies hold (a `vertex` element of scalars with float positions, a
/// `range_grid` element of one integer list) and refuses anything else; it keeps the
/// checks that cost time (numbers well formed, indices in range, counts against the
/// bytes present). `main` checks it against `parse_ply` on every file.
mod proto_load {
    use std::path::Path;

    use rangefuse::io::ply::header::{Element, PropertyType, Scalar};
    use rangefuse::io::ply::{Encoding, Header};
    use rangefuse::io::read_conf;
    use rangefuse::parallel;
    use rangefuse::scan::choose_origin;
    use rangefuse::{Aabb, Grid};

    /// The samples of every scan of `conf`, as `io::load` stores them (world frame minus
    /// the origin, f32), with parsing *and* placing done per file in parallel: what
    /// `load` would cost with [`parse`] and its serial placing loop moved into the
    /// parallel per-file closure. Assumes no sample is dropped (checked by `main`).
    pub fn load_points(conf: &Path) -> Result<Vec<Vec<[f32; 3]>>, String> {
        let scans = read_conf(conf).map_err(|e| e.to_string())?.scans;
        let placed = parallel::map_slice(
            &scans,
            |s| -> Result<(Vec<[f64; 3]>, Option<Aabb>), String> {
                let bytes =
                    std::fs::read(&s.path).map_err(|e| format!("{}: {e}", s.path.display()))?;
                let world: Vec<[f64; 3]> = parse(&bytes, &s.path)?
                    .points
                    .iter()
                    .map(|p| s.transform.apply_point(*p))
                    .collect();
                let bounds = Aabb::of_f64(&world);
                Ok((world, bounds))
            },
        );
        let placed: Vec<(Vec<[f64; 3]>, Option<Aabb>)> =
            placed.into_iter().collect::<Result<_, _>>()?;
        let bounds = placed
            .iter()
            .filter_map(|p| p.1)
            .reduce(|a, b| a.union(&b))
            .ok_or("no samples")?;
        let o = choose_origin(&bounds);
        Ok(parallel::map_slice(&placed, |(world, _)| {
            world
                .iter()
                .map(|p| [0, 1, 2].map(|i| (p[i] - o[i]) as f32))
                .collect()
        }))
    }

    /// Vertex positions (f64, as the library reads them) and range-grid cells.
    pub struct Parsed {
        pub points: Vec<[f64; 3]>,
        pub cells: Vec<u32>,
    }

    pub fn parse(bytes: &[u8], path: &Path) -> Result<Parsed, String> {
        let header = Header::parse(bytes, path).map_err(|e| e.to_string())?;
        let mut pos = header.body_offset;
        let mut out = Parsed {
            points: Vec::new(),
            cells: Vec::new(),
        };
        for el in &header.elements {
            let n = out.points.len();
            match (el.name.as_str(), header.encoding) {
                ("vertex", Encoding::Ascii) => out.points = ascii_vertices(bytes, &mut pos, el)?,
                ("vertex", Encoding::BinaryLittleEndian) => {
                    out.points = binary_vertices(bytes, &mut pos, el)?
                }
                ("range_grid", Encoding::Ascii) => out.cells = ascii_grid(bytes, &mut pos, el, n)?,
                ("range_grid", Encoding::BinaryLittleEndian) => {
                    out.cells = binary_grid(bytes, &mut pos, el, n)?
                }
                (name, _) => return Err(format!("prototype: element {name} not handled")),
            }
        }
        Ok(out)
    }

    fn xyz(el: &Element) -> Result<[usize; 3], String> {
        let f = |n: &str| el.find(n).ok_or_else(|| format!("no property {n}"));
        if el
            .properties
            .iter()
            .any(|p| !matches!(p.ty, PropertyType::Scalar(_)))
        {
            return Err("prototype: list property in vertex".into());
        }
        Ok([f("x")?, f("y")?, f("z")?])
    }

    fn skip_ws(b: &[u8], pos: &mut usize) {
        while *pos < b.len() && b[*pos].is_ascii_whitespace() {
            *pos += 1;
        }
    }

    fn ascii_f64(b: &[u8], pos: &mut usize) -> Result<f64, String> {
        skip_ws(b, pos);
        match fast_float2::parse_partial::<f64, _>(&b[*pos..]) {
            Ok((v, n)) if *pos + n == b.len() || b[*pos + n].is_ascii_whitespace() => {
                *pos += n;
                Ok(v)
            }
            _ => Err(format!("byte {pos}: expected a number")),
        }
    }

    fn ascii_int(b: &[u8], pos: &mut usize) -> Result<i64, String> {
        skip_ws(b, pos);
        let neg = b.get(*pos) == Some(&b'-');
        *pos += neg as usize;
        let start = *pos;
        let mut v: i64 = 0;
        while *pos < b.len() && b[*pos].is_ascii_digit() {
            v = v
                .checked_mul(10)
                .and_then(|v| v.checked_add((b[*pos] - b'0') as i64))
                .ok_or("integer overflow")?;
            *pos += 1;
        }
        if *pos == start || (*pos < b.len() && !b[*pos].is_ascii_whitespace()) {
            return Err(format!("byte {pos}: expected an integer"));
        }
        Ok(if neg { -v } else { v })
    }

    fn ascii_vertices(b: &[u8], pos: &mut usize, el: &Element) -> Result<Vec<[f64; 3]>, String> {
        let [x, y, z] = xyz(el)?;
        let (count, np) = (el.count as usize, el.properties.len());
        if count.saturating_mul(2 * np) > b.len() - *pos + 1 {
            return Err("vertex count larger than the file".into());
        }
        let mut pts = Vec::with_capacity(count);
        let mut row = vec![0f64; np];
        for _ in 0..count {
            for v in row.iter_mut() {
                *v = ascii_f64(b, pos)?;
            }
            pts.push([row[x], row[y], row[z]]);
        }
        Ok(pts)
    }

    fn binary_vertices(b: &[u8], pos: &mut usize, el: &Element) -> Result<Vec<[f64; 3]>, String> {
        let want = xyz(el)?;
        let stride = el.fixed_stride().ok_or("no fixed stride")?;
        let (mut off, mut o) = ([0usize; 3], 0);
        for (pi, p) in el.properties.iter().enumerate() {
            let PropertyType::Scalar(s) = p.ty else {
                return Err("list in vertex".into());
            };
            if let Some(a) = want.iter().position(|&w| w == pi) {
                if s != Scalar::F32 {
                    return Err("prototype: positions must be float".into());
                }
                off[a] = o;
            }
            o += s.size();
        }
        let need = (el.count as usize).checked_mul(stride).ok_or("overflow")?;
        let body = b.get(*pos..*pos + need).ok_or("truncated vertex element")?;
        *pos += need;
        let f =
            |r: &[u8], o: usize| f32::from_le_bytes([r[o], r[o + 1], r[o + 2], r[o + 3]]) as f64;
        Ok(body
            .chunks_exact(stride)
            .map(|r| [f(r, off[0]), f(r, off[1]), f(r, off[2])])
            .collect())
    }

    fn ascii_grid(b: &[u8], pos: &mut usize, el: &Element, n: usize) -> Result<Vec<u32>, String> {
        let count = el.count as usize;
        if count.saturating_mul(2) > b.len() - *pos + 1 {
            return Err("range_grid count larger than the file".into());
        }
        let mut cells = Vec::with_capacity(count);
        for _ in 0..count {
            match ascii_int(b, pos)? {
                0 => cells.push(Grid::HOLE),
                1 => {
                    let v = ascii_int(b, pos)?;
                    if v < 0 || v as usize >= n {
                        return Err(format!("vertex index {v} out of range"));
                    }
                    cells.push(v as u32);
                }
                c => return Err(format!("cell lists {c} vertices")),
            }
        }
        Ok(cells)
    }

    fn binary_grid(b: &[u8], pos: &mut usize, el: &Element, n: usize) -> Result<Vec<u32>, String> {
        match el.properties.as_slice() {
            [p] if p.ty
                == (PropertyType::List {
                    count: Scalar::U8,
                    item: Scalar::I32,
                }) => {}
            _ => return Err("prototype: range_grid must be one 'list uchar int'".into()),
        }
        let count = el.count as usize;
        if count > b.len() - *pos {
            return Err("range_grid count larger than the file".into());
        }
        let mut cells = Vec::with_capacity(count);
        let mut p = *pos;
        for _ in 0..count {
            match b.get(p) {
                Some(0) => {
                    cells.push(Grid::HOLE);
                    p += 1;
                }
                Some(1) => {
                    let v = b.get(p + 1..p + 5).ok_or("truncated range_grid")?;
                    let v = i32::from_le_bytes([v[0], v[1], v[2], v[3]]);
                    if v < 0 || v as usize >= n {
                        return Err(format!("vertex index {v} out of range"));
                    }
                    cells.push(v as u32);
                    p += 5;
                }
                Some(c) => return Err(format!("cell lists {c} vertices")),
                None => return Err("truncated range_grid".into()),
            }
        }
        *pos = p;
        Ok(cells)
    }
}
