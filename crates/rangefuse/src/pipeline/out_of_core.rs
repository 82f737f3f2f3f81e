//! Out-of-core reconstruction (DESIGN.md section 7): the scans are streamed one range
//! map at a time into tile files in a work folder, each tile is reconstructed on its
//! own (any process, any machine that sees the folder), and the tiles' meshes are
//! welded into one PLY. The result is the in-core mesh of [`super::reconstruct()`]
//! with the same parameters (same vertices in the same order, same faces up to order).
//!
//! Three steps, each restartable:
//! - [`plan`]: streams the input and writes `samples/NNNNNN.bin` (the samples of each
//!   tile and its halo: position, normal, weight, radius as 8 little-endian f32) and,
//!   last, `plan.txt`. A rerun with the same inputs and parameters finds `plan.txt`
//!   (same fingerprint) and does nothing.
//! - [`run_tile`]: reconstructs one tile into `meshes/NNNNNN.mesh` (written atomically),
//!   or reuses it when present: idempotent.
//! - [`merge`]: welds every tile's mesh by global lattice edge id and writes the PLY,
//!   streamed ([`super::merge_streamed`]).
//!
//! The weights need two global figures, the scan set's spacing (the median of the
//! per-range-map spacings) and the median density measure that normalises the density
//! weights. The plan therefore streams the range maps several times: (1) world bounds,
//! for the frame origin; (2) normals and the per-range-map weights (with the paper's
//! sampling quality, which needs the set spacing, a cheaper spacing-only pass comes
//! first), spooled to `maps/`, keeping only the density measures in memory (4 bytes per
//! sample) for their median; (3) the final weights and the sample filter, spooled
//! again, with the bounds of the kept samples (the lattice origin); (4) samples per
//! brick, which choose the tile size; (5) binning into tile files. Peak memory is one
//! range map with its neighbourhood graph, the density measures, and the tile
//! writers' buffers.
//!
//! Not available here: adaptive support (its misalignment measure is global) is
//! refused.

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use thiserror::Error;

use super::field::FieldSetup;
use super::scale::lattice_setup;
use super::streamed_merge::merge_streamed;
use super::tiles::{
    plan_tiles, reconstruct_tile, BrickCounts, MergeReport, TileMesh, ADAPTIVE_REFUSED,
};
use super::{ReconstructError, ReconstructParams, TileParams, TilePlan, TileSpec, WeightUse};
use crate::extract::LatticeBuildHasher;
use crate::io::{origin_for, scan_list, AtomicFile, LoadError, WriteError};
use crate::mesh::TriMesh;
use crate::mls::{usable_samples, MlsSamples, OperatorKind, SupportParams, SurfelParams};
use crate::normals::NormalParams;
use crate::progress::Progress;
use crate::scan::Aabb;
use crate::weights::{
    combine, confidence_factors, density_median, density_weight, map_spacing, map_weights,
    DensityMode,
};

/// Why an out-of-core step failed. Messages are one line naming the file.
#[derive(Debug, Error)]
pub enum OutOfCoreError {
    /// An input could not be read.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The parameters or the data do not allow a reconstruction.
    #[error(transparent)]
    Reconstruct(#[from] ReconstructError),
    /// An output could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// A work-folder file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The plan file is not one this version wrote.
    #[error("{}: line {line}: {message}", path.display())]
    BadPlan {
        /// The plan.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A tile file is truncated or not a tile file.
    #[error("{}: {message}; delete it and run the tile again", path.display())]
    BadTile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A tile index out of range.
    #[error("tile {index} does not exist: the plan has {count} tiles (0 to {})", count.saturating_sub(1))]
    NoTile {
        /// Index asked for.
        index: usize,
        /// Tiles in the plan.
        count: usize,
    },
    /// One range map alone needs more memory than the budget allows: range maps are
    /// processed whole (their weights need the whole map), so the budget must hold the
    /// largest one. Raise the budget or split the range map.
    #[error("{}", super::error::range_map_too_large(path, *samples, *needed, *limit, &crate::options::LibraryNames))]
    RangeMapTooLarge {
        /// The range map's file.
        path: PathBuf,
        /// Its samples.
        samples: usize,
        /// Estimated bytes of its weights pass ([`BYTES_PER_MAP_SAMPLE`] per sample).
        needed: u64,
        /// The memory limit, bytes.
        limit: u64,
    },
    /// [`merge`] found a tile not done.
    #[error("tile {index} is not done ({} is missing); run `rangefuse tile` for it first", path.display())]
    TileMissing {
        /// The tile.
        index: usize,
        /// Its mesh file.
        path: PathBuf,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutOfCoreError + '_ {
    move |source| OutOfCoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Everything that decides the result.
#[derive(Debug, Clone, Default)]
pub struct OutOfCoreParams {
    /// Reconstruction parameters (`adaptive` must be `None`).
    pub reconstruct: ReconstructParams,
    /// Normal estimation, for range maps without normals.
    pub normals: NormalParams,
    /// Tile size and memory budget.
    pub tiles: TileParams,
}

/// The work folder's layout.
#[derive(Debug, Clone)]
pub struct WorkDir {
    /// The folder.
    pub root: PathBuf,
}

impl WorkDir {
    /// The folder `root` (created by [`plan`] when missing).
    pub fn new(root: &Path) -> Self {
        WorkDir {
            root: root.to_path_buf(),
        }
    }
    /// `plan.txt`.
    pub fn plan(&self) -> PathBuf {
        self.root.join("plan.txt")
    }
    /// The samples of tile `i`.
    pub fn samples(&self, i: usize) -> PathBuf {
        self.root.join("samples").join(format!("{i:06}.bin"))
    }
    /// The mesh of tile `i`.
    pub fn mesh(&self, i: usize) -> PathBuf {
        self.root.join("meshes").join(format!("{i:06}.mesh"))
    }
    fn map_spool(&self, i: usize, what: &str) -> PathBuf {
        self.root.join("maps").join(format!("{i:06}.{what}"))
    }
}

/// A plan as stored in `plan.txt`.
#[derive(Debug, Clone)]
pub struct StoredPlan {
    /// Fingerprint of the inputs and parameters that made it.
    pub fingerprint: u64,
    /// World position of the scan set frame's zero.
    pub scan_origin: [f64; 3],
    /// Median sample spacing, world units.
    pub spacing: f64,
    /// Support radius, world units.
    pub h: f64,
    /// Smallest and largest radius over the samples.
    pub h_min: f32,
    /// Largest radius.
    pub h_max: f32,
    /// Samples kept.
    pub samples: u64,
    /// Range maps read.
    pub range_maps: usize,
    /// The tiles.
    pub plan: TilePlan,
}

/// FNV-1a, 64 bits: a stable fingerprint (the standard hasher may change between
/// Rust versions).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Fingerprint of a run: the inputs (name, size, modification time of every scan) and
/// every parameter.
pub fn fingerprint(inputs: &[PathBuf], params: &OutOfCoreParams) -> Result<u64, OutOfCoreError> {
    let list = scan_list(inputs)?;
    let mut text = format!(
        "{:?}|{:?}|{:?}",
        params.reconstruct, params.normals, params.tiles
    );
    for i in 0..list.len() {
        let p = list.path(i);
        let m = std::fs::metadata(p).map_err(io_err(p))?;
        let t = m
            .modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        text.push_str(&format!("|{}:{}:{t}", p.display(), m.len()));
    }
    Ok(fnv1a(text.as_bytes()))
}

/// What [`plan`] did.
#[derive(Debug, Clone)]
pub struct PlanSummary {
    /// The plan.
    pub stored: StoredPlan,
    /// True when an existing plan with the same fingerprint was reused.
    pub reused: bool,
    /// Load warnings.
    pub warnings: Vec<String>,
    /// Wall time of each pass, seconds.
    pub stages: Vec<(String, f64)>,
}

const RECORD: usize = 32;

/// Estimated bytes per sample of one range map while its weights are computed: the
/// points, normals and attributes, the k-d tree and the k-epsilon graph (k = 16
/// neighbours, index and length, both directions).
pub const BYTES_PER_MAP_SAMPLE: u64 = 400;

fn push_f32s(buf: &mut Vec<u8>, v: &[f32]) {
    for x in v {
        buf.extend_from_slice(&x.to_le_bytes());
    }
}

fn read_all(path: &Path) -> Result<Vec<u8>, OutOfCoreError> {
    let mut b = Vec::new();
    File::open(path)
        .and_then(|f| BufReader::new(f).read_to_end(&mut b))
        .map_err(io_err(path))?;
    Ok(b)
}

fn f32_at(b: &[u8], k: usize) -> f32 {
    f32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]])
}

/// Samples as arrays: points, normals, weights, radii.
type SampleArrays = (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<f32>, Vec<f32>);

/// Samples stored as 8 f32 per record (point, normal, weight, radius).
fn decode_samples(b: &[u8]) -> SampleArrays {
    let n = b.len() / RECORD;
    let (mut p, mut nn, mut w, mut r) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for rec in b.chunks_exact(RECORD) {
        let f = |k| f32_at(rec, k);
        p.push([f(0), f(1), f(2)]);
        nn.push([f(3), f(4), f(5)]);
        w.push(f(6));
        r.push(f(7));
    }
    (p, nn, w, r)
}

/// Streams `inputs` into the tiles of `work` (see the module docs). Reuses an
/// existing plan made from the same inputs and parameters.
pub fn plan(
    inputs: &[PathBuf],
    params: &OutOfCoreParams,
    work: &WorkDir,
    progress: &dyn Progress,
) -> Result<PlanSummary, OutOfCoreError> {
    let rp = &params.reconstruct;
    rp.validate().map_err(ReconstructError::from)?;
    if rp.adaptive.is_some() {
        return Err(ReconstructError::Unsupported(ADAPTIVE_REFUSED).into());
    }
    let fp = fingerprint(inputs, params)?;
    if let Ok(stored) = read_plan(work) {
        if stored.fingerprint == fp {
            return Ok(PlanSummary {
                stored,
                reused: true,
                warnings: Vec::new(),
                stages: Vec::new(),
            });
        }
    }
    for d in ["samples", "meshes", "maps"] {
        let p = work.root.join(d);
        // A plan of other inputs or parameters: its tiles are stale.
        if p.exists() {
            std::fs::remove_dir_all(&p).map_err(io_err(&p))?;
        }
        std::fs::create_dir_all(&p).map_err(io_err(&p))?;
    }
    let list = scan_list(inputs)?;
    let mut warnings = list.warnings.clone();
    let mut stages = Vec::new();
    let wp = &rp.weight_params;

    // (1) World bounds: the frame origin.
    let t = Instant::now();
    progress.start("bounds", list.len() as u64);
    let mut world: Option<Aabb> = None;
    for i in 0..list.len() {
        let b = list.world_bounds(i)?;
        world = Some(match world {
            Some(w) => w.union(&b),
            None => b,
        });
        progress.advance(1);
    }
    progress.finish();
    let scan_origin = origin_for(&world.expect("at least one scan"));
    stages.push(("bounds".to_string(), t.elapsed().as_secs_f64()));

    let read = |i: usize| -> Result<(crate::scan::RangeMap, Vec<String>), OutOfCoreError> {
        let (mut rm, w) = list.read(i, scan_origin)?;
        // Each range map is processed whole: refuse one that alone exceeds the budget,
        // before its normals and weights take that memory.
        let needed = rm.len() as u64 * BYTES_PER_MAP_SAMPLE;
        if needed > params.tiles.memory_limit {
            return Err(OutOfCoreError::RangeMapTooLarge {
                path: list.path(i).to_path_buf(),
                samples: rm.len(),
                needed,
                limit: params.tiles.memory_limit,
            });
        }
        crate::normals::estimate(&mut rm, &params.normals);
        Ok((rm, w))
    };
    let median_spacing = |mut s: Vec<f64>| {
        s.retain(|v| *v > 0.0);
        s.sort_by(|a, b| a.total_cmp(b));
        s.get(s.len() / 2).copied().unwrap_or(0.0)
    };

    // (2) Per-range-map weights, spooled.
    let t = Instant::now();
    let paper_spacing = if wp.density == DensityMode::Paper {
        progress.start("spacing", list.len() as u64);
        let mut s = Vec::with_capacity(list.len());
        for i in 0..list.len() {
            s.push(map_spacing(&read(i)?.0, wp));
            progress.advance(1);
        }
        progress.finish();
        median_spacing(s)
    } else {
        0.0
    };
    progress.start("weights", list.len() as u64);
    let mut spacings = Vec::with_capacity(list.len());
    let mut qualities: Vec<f32> = Vec::new();
    let mut with_normals = vec![false; list.len()];
    for i in 0..list.len() {
        let (rm, w) = read(i)?;
        warnings.extend(w);
        let ws = map_weights(&rm, paper_spacing, wp);
        spacings.push(ws.spacing);
        qualities.extend_from_slice(&ws.sampling_quality);
        if rm.has_normals() {
            with_normals[i] = true;
            let conf = confidence_factors(&rm, wp);
            let mut buf = Vec::with_capacity(rm.len() * 36);
            for k in 0..rm.len() {
                push_f32s(&mut buf, &rm.points[k]);
                push_f32s(&mut buf, &rm.normals[k]);
                push_f32s(
                    &mut buf,
                    &[ws.geodesic_weight[k], ws.sampling_quality[k], conf[k]],
                );
            }
            let path = work.map_spool(i, "raw");
            std::fs::write(&path, &buf).map_err(io_err(&path))?;
        }
        progress.advance(1);
    }
    progress.finish();
    let spacing = median_spacing(spacings);
    if spacing <= 0.0 {
        return Err(ReconstructError::NoSamples.into());
    }
    let h = rp.smoothing * spacing;
    let med = density_median(qualities, wp.density);
    stages.push(("weights".to_string(), t.elapsed().as_secs_f64()));

    // (3) Final weights and the sample filter.
    let t = Instant::now();
    let mut bounds: Option<Aabb> = None;
    let mut kept_total = 0u64;
    let (mut h_min, mut h_max) = (f32::INFINITY, 0.0f32);
    for i in (0..list.len()).filter(|&i| with_normals[i]) {
        let raw_path = work.map_spool(i, "raw");
        let b = read_all(&raw_path)?;
        let n = b.len() / 36;
        let (mut p, mut nn, mut g, mut d, mut c) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for rec in b.chunks_exact(36) {
            let f = |k| f32_at(rec, k);
            p.push([f(0), f(1), f(2)]);
            nn.push([f(3), f(4), f(5)]);
            g.push(f(6));
            d.push(density_weight(f(7), med, wp.density, wp.density_clamp));
            c.push(f(8));
        }
        drop(b);
        let w = match rp.weights {
            WeightUse::None => vec![1.0; n],
            WeightUse::Geodesic => g,
            WeightUse::Sampling => d,
            WeightUse::All => combine(&g, &d, &c),
        };
        let r = vec![h as f32; n];
        let (p, nn, w, r) = usable_samples(&p, &nn, &w, &r);
        if let Some(bb) = Aabb::of_f32(&p) {
            bounds = Some(match bounds {
                Some(a) => a.union(&bb),
                None => bb,
            });
        }
        for &x in &r {
            h_min = h_min.min(x);
            h_max = h_max.max(x);
        }
        kept_total += p.len() as u64;
        let mut buf = Vec::with_capacity(p.len() * RECORD);
        for k in 0..p.len() {
            push_f32s(&mut buf, &p[k]);
            push_f32s(&mut buf, &nn[k]);
            push_f32s(&mut buf, &[w[k], r[k]]);
        }
        let path = work.map_spool(i, "kept");
        std::fs::write(&path, &buf).map_err(io_err(&path))?;
        std::fs::remove_file(&raw_path).map_err(io_err(&raw_path))?;
    }
    let Some(bounds) = bounds else {
        return Err(ReconstructError::NoSamples.into());
    };
    stages.push(("filter".to_string(), t.elapsed().as_secs_f64()));

    // (4) The lattice, samples per brick, the tiles.
    let t = Instant::now();
    let (setup, dilate) = lattice_setup(rp, spacing, h_max as f64, &bounds, kept_total as usize)?;
    let kept: Vec<usize> = (0..list.len()).filter(|&i| with_normals[i]).collect();
    let mut counts = BrickCounts::new(setup.origin, setup.voxel);
    for &i in &kept {
        let path = work.map_spool(i, "kept");
        counts.add(&decode_samples(&read_all(&path)?).0);
    }
    let tile_plan = plan_tiles(
        &counts.sorted(),
        spacing,
        setup,
        dilate,
        h_max as f64,
        &params.tiles,
        rp.min_quality,
    )?;
    drop(counts);
    stages.push(("plan".to_string(), t.elapsed().as_secs_f64()));

    // (5) Binning, in global sample order (range map, then sample), which the tiles'
    // kernel sums rely on.
    let t = Instant::now();
    let index: HashMap<[i32; 3], usize, LatticeBuildHasher> = tile_plan
        .tiles
        .iter()
        .enumerate()
        .map(|(i, s)| (s.key, i))
        .collect();
    let mut writers: Vec<Option<BufWriter<File>>> =
        (0..tile_plan.tiles.len()).map(|_| None).collect();
    let partial = |i: usize| work.samples(i).with_extension("bin.partial");
    progress.start("binning", kept.len() as u64);
    for &m in &kept {
        let path = work.map_spool(m, "kept");
        let b = read_all(&path)?;
        for rec in b.chunks_exact(RECORD) {
            let p = [f32_at(rec, 0), f32_at(rec, 1), f32_at(rec, 2)];
            let mut failed = None;
            tile_plan.tiles_near(p, tile_plan.halo, |k| {
                if failed.is_some() {
                    return;
                }
                if let Some(&ti) = index.get(&k) {
                    if tile_plan.in_halo(k, p) {
                        let w = match &mut writers[ti] {
                            Some(w) => w,
                            slot => {
                                let path = partial(ti);
                                match File::create(&path) {
                                    Ok(f) => slot.insert(BufWriter::with_capacity(1 << 16, f)),
                                    Err(e) => {
                                        failed = Some((path, e));
                                        return;
                                    }
                                }
                            }
                        };
                        if let Err(e) = w.write_all(rec) {
                            failed = Some((partial(ti), e));
                        }
                    }
                }
            });
            if let Some((path, source)) = failed {
                return Err(OutOfCoreError::Io { path, source });
            }
        }
        std::fs::remove_file(&path).map_err(io_err(&path))?;
        progress.advance(1);
    }
    progress.finish();
    for (i, w) in writers.into_iter().enumerate() {
        let path = partial(i);
        match w {
            Some(w) => {
                w.into_inner()
                    .map_err(|e| e.into_error())
                    .and_then(|f| f.sync_all())
                    .map_err(io_err(&path))?;
            }
            None => {
                File::create(&path).map_err(io_err(&path))?;
            }
        }
        std::fs::rename(&path, work.samples(i)).map_err(io_err(&path))?;
    }
    stages.push(("binning".to_string(), t.elapsed().as_secs_f64()));
    let stored = StoredPlan {
        fingerprint: fp,
        scan_origin,
        spacing,
        h,
        h_min,
        h_max,
        samples: kept_total,
        range_maps: list.len(),
        plan: tile_plan,
    };
    write_plan(work, &stored)?;
    Ok(PlanSummary {
        stored,
        reused: false,
        warnings,
        stages,
    })
}

fn write_plan(work: &WorkDir, s: &StoredPlan) -> Result<(), OutOfCoreError> {
    let p = &s.plan;
    let f = &p.setup;
    let v3 = |v: [f64; 3]| format!("{} {} {}", v[0], v[1], v[2]);
    let mut t = String::new();
    t.push_str("rangefuse-plan 1\n");
    t.push_str(&format!("fingerprint {:016x}\n", s.fingerprint));
    t.push_str(&format!("scan_origin {}\n", v3(s.scan_origin)));
    t.push_str(&format!(
        "spacing {}\nh {}\nh_min {}\nh_max {}\n",
        s.spacing, s.h, s.h_min, s.h_max
    ));
    t.push_str(&format!(
        "samples {}\nrange_maps {}\n",
        s.samples, s.range_maps
    ));
    t.push_str(&format!(
        "lattice_origin {}\nvoxel {}\n",
        v3(f.origin),
        f.voxel
    ));
    t.push_str(&format!(
        "support {} {}\n",
        f.support.min_weight_sum, f.support.max_nearest
    ));
    t.push_str(&format!(
        "operator {}\n",
        match f.operator {
            OperatorKind::Surfel => "surfel",
            OperatorKind::Imls => "imls",
            OperatorKind::Rimls => "rimls",
        }
    ));
    t.push_str(&format!(
        "surfel {} {} {} {} {}\n",
        f.surfel.c, f.surfel.tolerance, f.surfel.max_iterations, f.surfel.far, f.surfel.max_travel
    ));
    t.push_str(&format!(
        "dilate {}\ntile_bricks {}\nhalo {}\nestimated_bytes {}\n",
        p.dilate, p.tile_bricks, p.halo, p.estimated_bytes
    ));
    t.push_str(&format!(
        "min_quality {}\n",
        p.min_quality.map_or("none".to_string(), |q| q.to_string())
    ));
    t.push_str(&format!("tiles {}\n", p.tiles.len()));
    for s in &p.tiles {
        t.push_str(&format!(
            "tile {} {} {} {} {}\n",
            s.key[0], s.key[1], s.key[2], s.samples, s.own_samples
        ));
    }
    let mut a = AtomicFile::create(&work.plan())?;
    a.write_all(t.as_bytes())?;
    a.commit()?;
    Ok(())
}

/// Reads `plan.txt` of `work`.
pub fn read_plan(work: &WorkDir) -> Result<StoredPlan, OutOfCoreError> {
    let path = work.plan();
    let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
    let mut fields: HashMap<&str, (usize, Vec<&str>)> = HashMap::new();
    let mut tiles = Vec::new();
    let bad = |line: usize, message: String| OutOfCoreError::BadPlan {
        path: path.clone(),
        line,
        message,
    };
    for (n, l) in text.lines().enumerate() {
        let mut w = l.split_whitespace();
        let Some(k) = w.next() else { continue };
        let rest: Vec<&str> = w.collect();
        if k == "tile" {
            let v: Vec<i64> = rest
                .iter()
                .map(|x| x.parse::<i64>())
                .collect::<Result<_, _>>()
                .map_err(|e| bad(n + 1, format!("tile: {e}")))?;
            if v.len() != 5 {
                return Err(bad(n + 1, "tile needs 5 numbers".into()));
            }
            tiles.push(TileSpec {
                key: [v[0] as i32, v[1] as i32, v[2] as i32],
                samples: v[3] as u64,
                own_samples: v[4] as u64,
            });
        } else {
            fields.insert(k, (n + 1, rest));
        }
    }
    if !fields.contains_key("rangefuse-plan") {
        return Err(bad(
            1,
            "not a rangefuse plan (first line 'rangefuse-plan 1')".into(),
        ));
    }
    let get = |k: &str, count: usize| -> Result<(usize, Vec<&str>), OutOfCoreError> {
        match fields.get(k) {
            Some((n, v)) if v.len() == count => Ok((*n, v.clone())),
            Some((n, _)) => Err(bad(*n, format!("{k} needs {count} values"))),
            None => Err(bad(0, format!("missing line '{k}'"))),
        }
    };
    fn num<T: std::str::FromStr>(
        v: &str,
        line: usize,
        k: &str,
        bad: &dyn Fn(usize, String) -> OutOfCoreError,
    ) -> Result<T, OutOfCoreError> {
        v.parse::<T>()
            .map_err(|_| bad(line, format!("{k}: '{v}' is not a number")))
    }
    let f64s = |k: &str, count: usize| -> Result<Vec<f64>, OutOfCoreError> {
        let (n, v) = get(k, count)?;
        v.iter().map(|x| num::<f64>(x, n, k, &bad)).collect()
    };
    let one = |k: &str| -> Result<f64, OutOfCoreError> { Ok(f64s(k, 1)?[0]) };
    let v3 = |k: &str| -> Result<[f64; 3], OutOfCoreError> {
        let v = f64s(k, 3)?;
        Ok([v[0], v[1], v[2]])
    };
    let (n, fp) = get("fingerprint", 1)?;
    let fingerprint =
        u64::from_str_radix(fp[0], 16).map_err(|_| bad(n, "fingerprint: not hex".into()))?;
    let (n, op) = get("operator", 1)?;
    let operator = match op[0] {
        "surfel" => OperatorKind::Surfel,
        "imls" => OperatorKind::Imls,
        "rimls" => OperatorKind::Rimls,
        o => return Err(bad(n, format!("operator '{o}': expected surfel or imls"))),
    };
    let sup = f64s("support", 2)?;
    let sf = f64s("surfel", 5)?;
    let (n, mq) = get("min_quality", 1)?;
    let min_quality = match mq[0] {
        "none" => None,
        q => Some(num::<f32>(q, n, "min_quality", &bad)?),
    };
    let count = one("tiles")? as usize;
    if count != tiles.len() {
        return Err(bad(
            0,
            format!("{} tile lines for 'tiles {count}'", tiles.len()),
        ));
    }
    let setup = FieldSetup {
        origin: v3("lattice_origin")?,
        voxel: one("voxel")?,
        support: SupportParams {
            min_weight_sum: sup[0],
            max_nearest: sup[1],
        },
        operator,
        surfel: SurfelParams {
            c: sf[0],
            tolerance: sf[1],
            max_iterations: sf[2] as usize,
            far: sf[3],
            max_travel: sf[4],
        },
        // The tiled path refuses the robust operator: its parameters are not stored.
        rimls: crate::mls::RimlsParams::default(),
    };
    Ok(StoredPlan {
        fingerprint,
        scan_origin: v3("scan_origin")?,
        spacing: one("spacing")?,
        h: one("h")?,
        h_min: one("h_min")? as f32,
        h_max: one("h_max")? as f32,
        samples: one("samples")? as u64,
        range_maps: one("range_maps")? as usize,
        plan: TilePlan {
            setup,
            dilate: one("dilate")? as i32,
            tile_bricks: one("tile_bricks")? as i32,
            halo: one("halo")?,
            tiles,
            estimated_bytes: one("estimated_bytes")? as u64,
            min_quality,
        },
    })
}

/// What [`run_tile`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TileOutcome {
    /// True when the tile's mesh was there already.
    pub reused: bool,
    /// Samples the tile read (0 when reused).
    pub samples: usize,
    /// Triangles of the tile.
    pub faces: usize,
}

/// First bytes of a tile mesh file.
pub(super) const MESH_MAGIC: &[u8; 8] = b"RFTILE1\n";

/// A tile mesh file: magic, counts (vertices, faces, corners, undefined corners,
/// cells; u64), vertex ids (u128), positions, normals (3 f32), quality (f32), faces
/// (3 u32), all little endian.
pub(super) fn encode_tile(m: &TileMesh) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(MESH_MAGIC);
    for n in [
        m.keys.len(),
        m.mesh.faces.len(),
        m.corners,
        m.undefined_corners,
        m.cells,
    ] {
        b.extend_from_slice(&(n as u64).to_le_bytes());
    }
    for k in &m.keys {
        b.extend_from_slice(&k.to_le_bytes());
    }
    for v in m.mesh.vertices.iter().chain(&m.mesh.normals) {
        push_f32s(&mut b, v);
    }
    push_f32s(&mut b, &m.mesh.quality);
    for f in &m.mesh.faces {
        for i in f {
            b.extend_from_slice(&i.to_le_bytes());
        }
    }
    b
}

fn decode_tile(path: &Path) -> Result<TileMesh, OutOfCoreError> {
    let b = read_all(path)?;
    let bad = |message: &str| OutOfCoreError::BadTile {
        path: path.to_path_buf(),
        message: message.to_string(),
    };
    if b.len() < 48 || &b[..8] != MESH_MAGIC {
        return Err(bad("not a rangefuse tile mesh"));
    }
    let u = |k: usize| u64::from_le_bytes(b[8 + 8 * k..16 + 8 * k].try_into().unwrap()) as usize;
    let (nv, nf) = (u(0), u(1));
    let need = 48usize
        .checked_add(nv.saturating_mul(16 + 12 + 12 + 4))
        .and_then(|x| x.checked_add(nf.saturating_mul(12)));
    if need != Some(b.len()) {
        return Err(bad("truncated"));
    }
    let mut at = 48;
    let keys = (0..nv)
        .map(|i| u128::from_le_bytes(b[at + 16 * i..at + 16 * i + 16].try_into().unwrap()))
        .collect();
    at += 16 * nv;
    let v3 = |at: usize, n: usize| -> Vec<[f32; 3]> {
        (0..n)
            .map(|i| {
                let s = &b[at + 12 * i..];
                [f32_at(s, 0), f32_at(s, 1), f32_at(s, 2)]
            })
            .collect()
    };
    let vertices = v3(at, nv);
    at += 12 * nv;
    let normals = v3(at, nv);
    at += 12 * nv;
    let quality = (0..nv).map(|i| f32_at(&b[at..], i)).collect();
    at += 4 * nv;
    let faces = (0..nf)
        .map(|i| {
            let s = &b[at + 12 * i..];
            let g = |k: usize| u32::from_le_bytes(s[4 * k..4 * k + 4].try_into().unwrap());
            [g(0), g(1), g(2)]
        })
        .collect::<Vec<[u32; 3]>>();
    if faces.iter().flatten().any(|&i| i as usize >= nv) {
        return Err(bad("face index out of range"));
    }
    Ok(TileMesh {
        keys,
        mesh: TriMesh {
            vertices,
            faces,
            normals,
            quality,
        },
        corners: u(2),
        undefined_corners: u(3),
        cells: u(4),
    })
}

/// Reconstructs tile `index` of the plan in `work`, or reuses its mesh when present.
pub fn run_tile(
    work: &WorkDir,
    stored: &StoredPlan,
    index: usize,
    progress: &dyn Progress,
) -> Result<TileOutcome, OutOfCoreError> {
    let count = stored.plan.tiles.len();
    if index >= count {
        return Err(OutOfCoreError::NoTile { index, count });
    }
    let out = work.mesh(index);
    if out.is_file() {
        if let Ok(m) = decode_tile(&out) {
            return Ok(TileOutcome {
                reused: true,
                samples: 0,
                faces: m.mesh.faces.len(),
            });
        }
    }
    let path = work.samples(index);
    let b = read_all(&path)?;
    if b.len() % RECORD != 0 {
        return Err(OutOfCoreError::BadTile {
            path,
            message: "truncated sample file".into(),
        });
    }
    let (p, n, w, r) = decode_samples(&b);
    drop(b);
    let samples =
        MlsSamples::from_normalized(p, n, w, r).with_radius_range(stored.h_min, stored.h_max);
    let key = stored.plan.tiles[index].key;
    let mesh = reconstruct_tile(&stored.plan, key, &samples, progress);
    let faces = mesh.mesh.faces.len();
    let mut a = AtomicFile::create(&out)?;
    a.write_all(&encode_tile(&mesh))?;
    a.commit()?;
    Ok(TileOutcome {
        reused: false,
        samples: samples.len(),
        faces,
    })
}

/// Welds the tiles of `work` into one mesh and writes it to `output` (binary PLY,
/// world coordinates, normals and quality per vertex), streamed: the mesh need not fit
/// in memory ([`super::merge_streamed`]; scratch files in `merge/` of the work folder).
/// Every tile must be done.
pub fn merge(
    work: &WorkDir,
    stored: &StoredPlan,
    output: &Path,
) -> Result<MergeReport, OutOfCoreError> {
    let mut paths = Vec::with_capacity(stored.plan.tiles.len());
    for i in 0..stored.plan.tiles.len() {
        let path = work.mesh(i);
        if !path.is_file() {
            return Err(OutOfCoreError::TileMissing { index: i, path });
        }
        paths.push(path);
    }
    merge_streamed(
        &paths,
        &work.root.join("merge"),
        stored.scan_origin,
        stored.plan.min_quality,
        output,
    )
}

/// What [`reconstruct_out_of_core`] did.
#[derive(Debug, Clone)]
pub struct OutOfCoreReport {
    /// The plan step.
    pub plan: PlanSummary,
    /// Tiles reconstructed now.
    pub tiles_run: usize,
    /// Tiles whose mesh a previous run left.
    pub tiles_reused: usize,
    /// Most samples one tile read.
    pub max_tile_samples: usize,
    /// The weld.
    pub merge: MergeReport,
    /// Wall time of each stage, seconds.
    pub stages: Vec<(String, f64)>,
}

/// Plan, every tile, merge: the whole out-of-core run, restartable (a rerun with the
/// same inputs and parameters reuses the plan and the finished tiles).
pub fn reconstruct_out_of_core(
    inputs: &[PathBuf],
    params: &OutOfCoreParams,
    work: &WorkDir,
    output: &Path,
    progress: &dyn Progress,
) -> Result<OutOfCoreReport, OutOfCoreError> {
    let summary = plan(inputs, params, work, progress)?;
    let mut stages = summary.stages.clone();
    let t = Instant::now();
    let (mut run, mut reused, mut most) = (0, 0, 0);
    let count = summary.stored.plan.tiles.len();
    for i in 0..count {
        let o = run_tile(work, &summary.stored, i, progress)?;
        if o.reused {
            reused += 1;
        } else {
            run += 1;
        }
        most = most.max(o.samples);
    }
    stages.push(("tiles".to_string(), t.elapsed().as_secs_f64()));
    let t = Instant::now();
    let report = merge(work, &summary.stored, output)?;
    stages.push(("merge".to_string(), t.elapsed().as_secs_f64()));
    Ok(OutOfCoreReport {
        plan: summary,
        tiles_run: run,
        tiles_reused: reused,
        max_tile_samples: most,
        merge: report,
        stages,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> FieldSetup {
        FieldSetup {
            origin: [-0.1 / 3.0, 1e-17, 12_345.678_901_234_5],
            voxel: 0.000_548_999_1,
            support: SupportParams {
                min_weight_sum: 1.0 / 7.0,
                max_nearest: 2.0f64.sqrt(),
            },
            operator: OperatorKind::Surfel,
            surfel: SurfelParams {
                far: 0.001,
                max_travel: 0.003_3,
                ..Default::default()
            },
            rimls: crate::mls::RimlsParams::default(),
        }
    }

    #[test]
    fn plan_file_round_trips_every_bit() {
        let dir = tempfile::tempdir().unwrap();
        let work = WorkDir::new(dir.path());
        let stored = StoredPlan {
            fingerprint: 0xdead_beef_0123_4567,
            scan_origin: [1e6, -2.5, 0.0],
            spacing: 0.000_499_1,
            h: 1.5 * 0.000_499_1,
            h_min: 0.000_748_65,
            h_max: 0.000_748_65,
            samples: 362_272,
            range_maps: 10,
            plan: TilePlan {
                setup: setup(),
                dilate: 2,
                tile_bricks: 3,
                halo: 0.008_24,
                tiles: vec![
                    TileSpec {
                        key: [-1, 0, 7],
                        samples: 100,
                        own_samples: 40,
                    },
                    TileSpec {
                        key: [2, -3, 0],
                        samples: 5,
                        own_samples: 0,
                    },
                ],
                estimated_bytes: 123_456_789,
                min_quality: Some(0.25),
            },
        };
        write_plan(&work, &stored).unwrap();
        let back = read_plan(&work).unwrap();
        assert_eq!(back.plan.setup, stored.plan.setup);
        assert_eq!(back.plan.tiles, stored.plan.tiles);
        assert_eq!(
            (back.fingerprint, back.scan_origin, back.spacing, back.h),
            (
                stored.fingerprint,
                stored.scan_origin,
                stored.spacing,
                stored.h
            )
        );
        assert_eq!((back.h_min, back.h_max), (stored.h_min, stored.h_max));
        assert_eq!(
            (back.plan.dilate, back.plan.tile_bricks, back.plan.halo),
            (2, 3, 0.008_24)
        );
        assert_eq!(back.plan.min_quality, Some(0.25));
        // A damaged plan names the line.
        let text = std::fs::read_to_string(work.plan()).unwrap();
        std::fs::write(work.plan(), text.replace("voxel 0.", "voxel x0.")).unwrap();
        let e = read_plan(&work).unwrap_err().to_string();
        assert!(e.contains("line") && e.contains("voxel: 'x0."), "{e}");
    }

    #[test]
    fn tile_mesh_round_trips_and_truncation_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let m = TileMesh {
            keys: vec![3, 1 << 100, u128::MAX],
            mesh: TriMesh {
                vertices: vec![[0.5, -1.0, 2.0], [f32::MIN_POSITIVE, 0.0, -0.0], [1.0; 3]],
                faces: vec![[0, 1, 2]],
                normals: vec![[0.0, 0.0, 1.0]; 3],
                quality: vec![1.5, 2.5, 0.0],
            },
            corners: 27,
            undefined_corners: 2,
            cells: 8,
        };
        let path = dir.path().join("t.mesh");
        std::fs::write(&path, encode_tile(&m)).unwrap();
        assert_eq!(decode_tile(&path).unwrap(), m);
        let b = encode_tile(&m);
        std::fs::write(&path, &b[..b.len() - 1]).unwrap();
        let e = decode_tile(&path).unwrap_err().to_string();
        assert!(e.contains("truncated") && e.contains("t.mesh"), "{e}");
    }
}
