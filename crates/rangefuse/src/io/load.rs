//! The one entry point that turns input paths into a [`ScanSet`].
//!
//! Inputs, in any mix: scan files (PLY, E57, PTX, LAS/LAZ, XYZ/PTS; already aligned,
//! or with a sibling `.xf` holding their transform) and alignment files naming scan
//! files with their transforms (Stanford `.conf`, MeshLab `.aln` and `.mlp`). Each
//! file's kind comes from its extension, checked against its first bytes
//! ([`super::kind::detect`]). A file may hold several scans (E57, PTX, PTS): each is a
//! range map, placed by its own pose in the file and then by the transform of the
//! alignment file or `.xf`. An alignment entry naming `file#k` places scan `k` alone
//! (0-based, in the file's order) of a file of several scans, by its transform after
//! that scan's own pose: what `align` and `perturb` write for such files, so that each
//! scan reloads where it was. Every named file is checked to exist before anything is
//! read, so a campaign with a missing scan fails at once, naming the first missing
//! file. Files are read in parallel, and so are the scans of one E57 or PTX file.

use std::path::{Path, PathBuf};

use super::align::{read_aln, read_conf, read_xf};
use super::error::LoadError;
use super::kind::{detect, InputKind};
use super::ply::{read_ply, PlyData};
use super::raw_scan::RawScan;
use crate::parallel;
use crate::progress::Progress;
use crate::scan::{
    choose_origin, Aabb, NormalSource, RangeMap, RigidCheck, ScanSet, Transform, Viewpoint,
};

/// Options of [`load`].
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// World position subtracted from every coordinate; `None` picks one with
    /// [`choose_origin`] from the union of the aligned scans (zero for ordinary data).
    pub origin: Option<[f64; 3]>,
}

/// One scan file to read and how to place it.
#[derive(Debug, Clone)]
struct ScanSpec {
    path: PathBuf,
    kind: InputKind,
    transform: Transform,
    /// Where the transform came from, for messages: (file, "line N").
    transform_from: Option<(PathBuf, String)>,
    /// `Some(k)`: only scan `k` of the file (an entry `file#k`).
    only: Option<usize>,
}

/// The scans named by `inputs`, checked (every file exists, every transform is a
/// valid rigid motion) but not read: for reading one at a time when the whole set does
/// not fit in memory (the out-of-core reconstruction reads its scans this way).
#[derive(Debug, Clone)]
pub struct ScanList {
    specs: Vec<ScanSpec>,
    /// Problems found in the lists and transforms.
    pub warnings: Vec<String>,
}

/// Resolves `inputs` into a [`ScanList`].
pub fn scan_list(inputs: &[PathBuf]) -> Result<ScanList, LoadError> {
    if inputs.is_empty() {
        return Err(LoadError::NoInput);
    }
    let mut warnings = Vec::new();
    let specs = resolve_inputs(inputs, &mut warnings)?;
    for s in &specs {
        match s.transform.check_rigid() {
            Ok(RigidCheck::Rigid) => {}
            Ok(RigidCheck::NotRigid(msg)) => {
                let (f, at) = s
                    .transform_from
                    .clone()
                    .unwrap_or((s.path.clone(), "transform".into()));
                warnings.push(format!("{}: {at}: {msg}", f.display()));
            }
            Err(message) => {
                let (path, location) = s
                    .transform_from
                    .clone()
                    .unwrap_or((s.path.clone(), "transform".into()));
                return Err(LoadError::Transform {
                    path,
                    location,
                    message,
                });
            }
        }
    }
    Ok(ScanList { specs, warnings })
}

impl ScanList {
    /// Number of scans.
    pub fn len(&self) -> usize {
        self.specs.len()
    }

    /// True when there is no scan.
    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// The file of scan `i`.
    pub fn path(&self, i: usize) -> &Path {
        &self.specs[i].path
    }

    /// The transform that places scan `i` (of its alignment file or `.xf`; the
    /// identity for a scan taken as aligned), before the file's own pose, and the scan
    /// of the file it names (`Some(k)` for an entry `file#k`).
    pub fn placement(&self, i: usize) -> (&Transform, Option<usize>) {
        (&self.specs[i].transform, self.specs[i].only)
    }

    /// Reads and places scan `i`: a file of exactly one non-empty scan.
    fn read_one(&self, i: usize) -> Result<Placed, LoadError> {
        let s = &self.specs[i];
        let mut scans = scans_of(s)?;
        if scans.len() != 1 {
            return Err(LoadError::format(
                &s.path,
                "scans",
                format!(
                    "holds {} scans; reading one range map at a time needs files of one scan (split the file, or reconstruct without a memory limit)",
                    scans.len()
                ),
            ));
        }
        let (k, raw, many) = scans.pop().expect("one scan");
        match place(s, raw, k, many)? {
            Ok(p) => Ok(p),
            Err(_) => Err(LoadError::Empty {
                path: s.path.clone(),
                dropped: 0,
            }),
        }
    }

    /// Reads scan `i` and returns its world-frame bounds.
    pub fn world_bounds(&self, i: usize) -> Result<Aabb, LoadError> {
        let p = self.read_one(i)?;
        Ok(Aabb::of_f64(&p.world).expect("place keeps at least one sample"))
    }

    /// Reads scan `i` into the frame whose zero is world point `origin` (as [`load`]
    /// would with that origin), with the problems found in it.
    pub fn read(&self, i: usize, origin: [f64; 3]) -> Result<(RangeMap, Vec<String>), LoadError> {
        let mut p = self.read_one(i)?;
        to_frame(&mut p, origin);
        Ok((p.range_map, p.warnings))
    }
}

/// The world origin [`load`] picks for scans of world bounds `b`.
pub fn origin_for(b: &Aabb) -> [f64; 3] {
    choose_origin(b)
}

/// Loads the range maps named by `inputs`.
pub fn load(
    inputs: &[PathBuf],
    opts: &LoadOptions,
    progress: &dyn Progress,
) -> Result<ScanSet, LoadError> {
    let list = scan_list(inputs)?;
    let specs = list.specs;
    let mut warnings = list.warnings;

    // Read and place each scan in the world frame (f64, non-finite samples dropped),
    // scans in parallel.
    progress.start("reading scans", specs.len() as u64);
    type Outcome = Result<Placed, Vec<String>>;
    // The entries `file#k` of one file are read together, the file once.
    let groups = by_file(&specs);
    let read: Vec<Result<Vec<Vec<Outcome>>, LoadError>> = parallel::map_slice(&groups, |g| {
        let r = scans_of_group(&specs, g).and_then(|per_spec| {
            per_spec
                .into_iter()
                .zip(g)
                .map(|(scans, &i)| {
                    scans
                        .into_iter()
                        .map(|(k, raw, many)| place(&specs[i], raw, k, many))
                        .collect::<Result<Vec<_>, _>>()
                })
                .collect::<Result<Vec<_>, _>>()
        });
        progress.advance(g.len() as u64);
        r
    });
    progress.finish();
    // Back in the order of the inputs and entries.
    let mut per_spec: Vec<Vec<Outcome>> = (0..specs.len()).map(|_| Vec::new()).collect();
    for (g, r) in groups.iter().zip(read) {
        for (&i, outcomes) in g.iter().zip(r?) {
            per_spec[i] = outcomes;
        }
    }
    let mut placed = Vec::with_capacity(specs.len());
    for r in per_spec {
        for p in r {
            match p {
                Ok(p) => {
                    warnings.extend(p.warnings.iter().cloned());
                    placed.push(p);
                }
                Err(w) => warnings.extend(w),
            }
        }
    }
    if placed.is_empty() {
        // Every scan of every file was empty.
        return Err(LoadError::Empty {
            path: specs[0].path.clone(),
            dropped: 0,
        });
    }
    Ok(assemble(placed, warnings, opts))
}

/// A scan set of scans given in memory (Python's `ScanSet.from_arrays`): each a name
/// and a [`RawScan`] in its own frame (its `pose` places it), placed as [`load`]
/// places the scans of files: non-finite samples dropped and the grid's cells made
/// holes, normals and the scanner turned into the world frame, the origin chosen.
/// The range maps have no file (`path` is `None`).
///
/// # Errors
/// [`LoadError::NoInput`] for no scan, [`LoadError::Transform`] for a pose that is
/// not a rigid motion, [`LoadError::Empty`] for a scan without a finite sample (each
/// naming the scan).
pub fn from_raw(scans: Vec<(String, RawScan)>, opts: &LoadOptions) -> Result<ScanSet, LoadError> {
    if scans.is_empty() {
        return Err(LoadError::NoInput);
    }
    let mut placed = Vec::with_capacity(scans.len());
    let mut warnings = Vec::new();
    for (name, raw) in scans {
        let spec = ScanSpec {
            path: PathBuf::from(&name),
            kind: InputKind::Ply,
            transform: Transform::identity(),
            transform_from: None,
            only: None,
        };
        let mut p = place(&spec, raw, 0, false)?.expect("a single scan is kept or an error");
        p.range_map.name = name;
        p.range_map.path = None;
        warnings.append(&mut p.warnings);
        placed.push(p);
    }
    Ok(assemble(placed, warnings, opts))
}

/// The scan set of the scans `placed` (at least one): the origin chosen (or `opts`'s),
/// every scan moved into its frame.
fn assemble(mut placed: Vec<Placed>, warnings: Vec<String>, opts: &LoadOptions) -> ScanSet {
    let origin = match opts.origin {
        Some(o) => o,
        None => {
            // Bounds of blocks of samples in parallel (one large scan is common).
            const BLOCK: usize = 1 << 16;
            let blocks: Vec<&[[f64; 3]]> =
                placed.iter().flat_map(|p| p.world.chunks(BLOCK)).collect();
            let b = parallel::map_slice(&blocks, |w| Aabb::of_f64(w))
                .into_iter()
                .flatten()
                .reduce(|a, b| a.union(&b))
                .expect("non-empty scans");
            choose_origin(&b)
        }
    };
    let mut set = ScanSet::with_origin(origin);
    parallel::for_each_mut(&mut placed, |p| to_frame(p, origin));
    set.range_maps = placed.into_iter().map(|p| p.range_map).collect();
    set.warnings = warnings;
    set
}

/// Moves a placed scan's points (and viewpoint) into the frame of `origin`, in
/// parallel within the range map too: one large scan (a LAS tile, an E57 station) is
/// the common case of some formats.
fn to_frame(p: &mut Placed, origin: [f64; 3]) {
    let rm = &mut p.range_map;
    rm.points = parallel::map_slice(&p.world, |q| [0, 1, 2].map(|i| (q[i] - origin[i]) as f32));
    if let Some(Viewpoint::Position(c)) = rm.viewpoint {
        rm.viewpoint = Some(Viewpoint::Position([0, 1, 2].map(|i| c[i] - origin[i])));
    }
    p.world = Vec::new();
}

fn resolve_inputs(
    inputs: &[PathBuf],
    warnings: &mut Vec<String>,
) -> Result<Vec<ScanSpec>, LoadError> {
    let mut specs = Vec::new();
    for input in inputs {
        if std::fs::metadata(input).is_err() || input.is_dir() {
            let source = std::fs::metadata(input)
                .err()
                .unwrap_or_else(|| std::io::Error::from(std::io::ErrorKind::IsADirectory));
            return Err(LoadError::Read {
                path: input.clone(),
                source,
            });
        }
        let kind = detect(input, warnings)?;
        if !kind.is_list() {
            specs.push(scan_spec(input, kind, warnings)?);
            continue;
        }
        let a = match kind {
            InputKind::Conf => read_conf(input)?,
            InputKind::Aln => read_aln(input)?,
            _ => super::mlp::read_mlp(input)?,
        };
        warnings.extend(a.warnings);
        for mut s in a.scans {
            let only = match scan_of_file(&s.path) {
                Some((file, k)) if !s.path.is_file() => {
                    s.path = file;
                    Some(k)
                }
                _ => None,
            };
            if !s.path.is_file() {
                return Err(LoadError::MissingFile {
                    list: input.clone(),
                    line: s.line,
                    missing: s.path,
                });
            }
            if let Some(w) = s.weight {
                if w != 1.0 {
                    warnings.push(format!(
                        "{}: line {}: mesh weight {w} is not used yet",
                        input.display(),
                        s.line
                    ));
                }
            }
            let scan_kind = detect(&s.path, warnings)?;
            if scan_kind.is_list() {
                return Err(LoadError::format(
                    input,
                    format!("line {}", s.line),
                    format!(
                        "{} is a {} (an alignment file), not a scan",
                        s.path.display(),
                        scan_kind.name()
                    ),
                ));
            }
            specs.push(ScanSpec {
                path: s.path,
                kind: scan_kind,
                transform: s.transform,
                transform_from: Some((input.clone(), format!("line {}", s.line))),
                only,
            });
        }
    }
    Ok(specs)
}

/// A scan file given by itself: placed by a sibling `.xf` when there is one.
fn scan_spec(
    input: &Path,
    kind: InputKind,
    _warnings: &mut [String],
) -> Result<ScanSpec, LoadError> {
    let xf = input.with_extension("xf");
    let (transform, from) = if xf.is_file() {
        (read_xf(&xf)?, Some((xf, "matrix".to_string())))
    } else {
        (Transform::identity(), None)
    };
    Ok(ScanSpec {
        path: input.to_path_buf(),
        kind,
        transform,
        transform_from: from,
        only: None,
    })
}

/// The specs in groups read together: each entry `file#k` with the other entries of
/// the same file, every other spec alone; in the order of their first spec.
fn by_file(specs: &[ScanSpec]) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut of_file: std::collections::HashMap<&Path, usize> = std::collections::HashMap::new();
    for (i, s) in specs.iter().enumerate() {
        if s.only.is_none() {
            groups.push(vec![i]);
            continue;
        }
        match of_file.get(s.path.as_path()) {
            Some(&g) => groups[g].push(i),
            None => {
                of_file.insert(&s.path, groups.len());
                groups.push(vec![i]);
            }
        }
    }
    groups
}

/// The scans a spec names: (index in the file, the scan, whether the file holds
/// several).
type NamedScans = Vec<(usize, RawScan, bool)>;

/// [`scans_of`] for each spec of the group `g` (indices into `specs`), reading a file
/// of several entries `file#k` once.
fn scans_of_group(specs: &[ScanSpec], g: &[usize]) -> Result<Vec<NamedScans>, LoadError> {
    if g.len() == 1 {
        return Ok(vec![scans_of(&specs[g[0]])?]);
    }
    let scans = read_scans(&specs[g[0]])?;
    let (count, many) = (scans.len(), scans.len() > 1);
    // Each scan is handed on, not copied; copied only for a second entry naming it.
    let mut last_use = vec![usize::MAX; count];
    for (j, &i) in g.iter().enumerate() {
        if let Some(k) = specs[i].only.filter(|&k| k < count) {
            last_use[k] = j;
        }
    }
    let mut scans: Vec<Option<RawScan>> = scans.into_iter().map(Some).collect();
    g.iter()
        .enumerate()
        .map(|(j, &i)| {
            let k = specs[i].only.expect("grouped specs name one scan");
            if k >= count {
                return Err(no_scan(&specs[i], k, count));
            }
            let s = if last_use[k] == j {
                scans[k].take()
            } else {
                scans[k].clone()
            };
            Ok(vec![(
                k,
                s.expect("a scan is taken at its last entry only"),
                many,
            )])
        })
        .collect()
}

/// The error of an entry `file#k` whose file holds fewer scans.
fn no_scan(spec: &ScanSpec, k: usize, count: usize) -> LoadError {
    let what = format!(
        "{}#{k}: the file holds {count} scan(s) (0 to {})",
        spec.path.display(),
        count.saturating_sub(1)
    );
    match &spec.transform_from {
        Some((list, at)) => LoadError::format(list, at.clone(), what),
        None => LoadError::format(&spec.path, "scans", what),
    }
}

/// `(file, k)` of an alignment entry's path `file#k`.
fn scan_of_file(p: &Path) -> Option<(PathBuf, usize)> {
    let s = p.to_str()?;
    let (file, k) = s.rsplit_once('#')?;
    let k = k
        .parse()
        .ok()
        .filter(|_| k.bytes().all(|b| b.is_ascii_digit()))?;
    Some((PathBuf::from(file), k))
}

/// The scans of one file that `spec` names, each with its index in the file and
/// whether the file holds several: all of them, or scan `k` of an entry `file#k`.
fn scans_of(spec: &ScanSpec) -> Result<Vec<(usize, RawScan, bool)>, LoadError> {
    let scans = read_scans(spec)?;
    let many = scans.len() > 1;
    match spec.only {
        None => Ok(scans
            .into_iter()
            .enumerate()
            .map(|(i, s)| (i, s, many))
            .collect()),
        Some(k) => {
            let count = scans.len();
            match scans.into_iter().nth(k) {
                Some(s) => Ok(vec![(k, s, many)]),
                None => Err(no_scan(spec, k, count)),
            }
        }
    }
}

/// Reads the scans of one file with the reader of its kind.
fn read_scans(spec: &ScanSpec) -> Result<Vec<RawScan>, LoadError> {
    let path = &spec.path;
    match spec.kind {
        InputKind::Ply => read_ply(path).map(|d| vec![from_ply(path, d)]),
        InputKind::E57 => super::e57::read_e57(path),
        InputKind::Ptx => super::ptx::read_ptx(path),
        InputKind::Las => super::las::read_las(path).map(|s| vec![s]),
        InputKind::Xyz | InputKind::Pts => super::xyz::read_xyz(path),
        InputKind::Conf | InputKind::Aln | InputKind::Mlp => {
            Err(LoadError::Unsupported { path: path.clone() })
        }
    }
}

/// A PLY file's content as a scan; its header oddities become warnings.
fn from_ply(path: &Path, data: PlyData) -> RawScan {
    let mut warnings = data.warnings;
    if let Some((line, text)) = data.unknown_header_lines.first() {
        warnings.push(format!(
            "{}: header line {line}: skipped {} unknown header line(s) (first: '{text}')",
            path.display(),
            data.unknown_header_lines.len()
        ));
    }
    if data.degenerate_faces > 0 {
        warnings.push(format!(
            "{}: skipped {} faces with fewer than 3 vertices",
            path.display(),
            data.degenerate_faces
        ));
    }
    // The scanner's position when the file has a camera element. Else, for a range
    // grid: the scan frame's scanner looks down -z (Stanford / Cyberware convention,
    // checked on the real scans), so the direction toward it is the scan frame's +z.
    let viewpoint = match data.viewpoint {
        Some(c) => Some(Viewpoint::Position(c)),
        None => data
            .grid
            .as_ref()
            .map(|_| Viewpoint::Direction([0.0, 0.0, 1.0])),
    };
    RawScan {
        name: None,
        points: data.points,
        normals: data.normals,
        attributes: data.attributes,
        colors: data.colors,
        faces: data.faces,
        grid: data.grid,
        pose: Transform::identity(),
        pose_location: "transform".into(),
        viewpoint,
        warnings,
    }
}

/// Keeps letters, digits, `-`, `_` and `.` of a scan name (range map names become
/// file names, for example in `rangefuse weights`).
fn clean_name(s: &str) -> String {
    let c: String = s
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if c.is_empty() {
        "scan".into()
    } else {
        c
    }
}

/// A scan read and placed in the world frame, before the origin is known.
struct Placed {
    /// Everything but the points.
    range_map: RangeMap,
    /// `#P by 3` world-frame points (f64).
    world: Vec<[f64; 3]>,
    /// Problems found in this scan.
    warnings: Vec<String>,
}

/// Applies the file's pose and then the spec's transform, drops non-finite samples,
/// names the range map (`stem`, or `stem-scan` when the file holds several scans).
/// `index` is the scan's place in its file, `many` whether the file holds several.
/// `Ok(Err(warnings))` when the scan is skipped (an empty scan among several).
fn place(
    spec: &ScanSpec,
    mut data: RawScan,
    index: usize,
    many: bool,
) -> Result<Result<Placed, Vec<String>>, LoadError> {
    let mut warnings = std::mem::take(&mut data.warnings);
    let path = &spec.path;
    let pose = &data.pose;
    if !pose.is_identity() {
        match pose.check_rigid() {
            Ok(RigidCheck::Rigid) => {}
            Ok(RigidCheck::NotRigid(msg)) => {
                warnings.push(format!("{}: {}: {msg}", path.display(), data.pose_location))
            }
            Err(message) => {
                return Err(LoadError::Transform {
                    path: path.clone(),
                    location: data.pose_location.clone(),
                    message,
                })
            }
        }
    }
    let t = spec.transform.compose(pose);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match (&data.name, many) {
        (Some(n), _) => format!("{stem}-{}", clean_name(n)),
        (None, _) => stem,
    };
    let n = data.points.len();
    let finite = |p: &[f64; 3]| p.iter().all(|v| v.is_finite());
    // `keep` only when some sample is dropped (the rare case): the common path moves
    // the arrays without copying them.
    let keep: Option<Vec<bool>> =
        (!data.points.iter().all(finite)).then(|| data.points.iter().map(finite).collect());
    let dropped = keep
        .as_ref()
        .map_or(0, |k| k.iter().filter(|k| !**k).count());
    if n - dropped == 0 {
        if many {
            // One empty scan of several (all cells invalid) is not worth failing for.
            warnings.push(format!(
                "{}: scan '{}' has no valid samples; skipped",
                path.display(),
                data.name.as_deref().unwrap_or("")
            ));
            return Ok(Err(warnings));
        }
        return Err(LoadError::Empty {
            path: path.clone(),
            dropped,
        });
    }
    let select = |v: Vec<f32>| -> Vec<f32> {
        match &keep {
            None => v,
            Some(keep) => v
                .into_iter()
                .zip(keep)
                .filter(|(_, k)| **k)
                .map(|(x, _)| x)
                .collect(),
        }
    };
    let mut world = std::mem::take(&mut data.points);
    if let Some(keep) = &keep {
        let mut i = 0;
        world.retain(|_| {
            i += 1;
            keep[i - 1]
        });
    }
    if !t.is_identity() {
        parallel::for_each_mut(&mut world, |p| *p = t.apply_point(*p));
    }

    let mut normals = Vec::new();
    let mut normal_source = NormalSource::None;
    if let Some(ns) = data.normals.take() {
        let ns = match &keep {
            None => ns,
            Some(keep) => ns
                .into_iter()
                .zip(keep)
                .filter(|(_, k)| **k)
                .map(|(v, _)| v)
                .collect(),
        };
        let rotated: Vec<Option<[f32; 3]>> = ns
            .iter()
            .map(|v| crate::linalg::unit_f32(t.apply_vector(v.map(f64::from))))
            .collect();
        let bad = rotated.iter().filter(|v| v.is_none()).count();
        if bad == 0 {
            normals = rotated.into_iter().map(|v| v.unwrap()).collect();
            normal_source = NormalSource::File;
        } else {
            warnings.push(format!(
                "{}: {bad} normals are zero or not finite; normals will be estimated instead",
                path.display()
            ));
        }
    }
    // Indices need remapping only when samples were dropped.
    let (faces, grid) = match &keep {
        None => (std::mem::take(&mut data.faces), data.grid.take()),
        Some(keep) => {
            let mut remap = vec![u32::MAX; n];
            let mut next = 0u32;
            for i in 0..n {
                if keep[i] {
                    remap[i] = next;
                    next += 1;
                }
            }
            let faces: Vec<[u32; 3]> = data
                .faces
                .iter()
                .map(|f| f.map(|i| remap[i as usize]))
                .filter(|f| f.iter().all(|&i| i != u32::MAX))
                .collect();
            let grid = data.grid.take().map(|mut g| {
                for c in g.cells.iter_mut() {
                    if *c != crate::scan::Grid::HOLE {
                        *c = remap[*c as usize];
                    }
                }
                g
            });
            (faces, grid)
        }
    };
    if dropped > 0 {
        warnings.push(format!(
            "{}: dropped {dropped} samples with NaN or infinite coordinates",
            path.display()
        ));
    }
    // The scanner, from the scan frame to the world frame (the origin is subtracted
    // later, with the points).
    let viewpoint = data.viewpoint.and_then(|vp| match vp {
        Viewpoint::Position(c) => Some(Viewpoint::Position(t.apply_point(c))),
        Viewpoint::Direction(d) => {
            let d = t.apply_vector(d);
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            (l > 0.0 && l.is_finite()).then(|| Viewpoint::Direction(d.map(|v| v / l)))
        }
    });
    let rm = RangeMap {
        name,
        path: Some(path.clone()),
        points: Vec::new(),
        normals,
        normal_source,
        grid,
        faces,
        attributes: std::mem::take(&mut data.attributes)
            .into_iter()
            .map(|(k, v)| (k, select(v)))
            .collect(),
        colors: match (data.colors.take(), &keep) {
            (None, _) => Vec::new(),
            (Some(c), None) => c,
            (Some(c), Some(keep)) => c
                .into_iter()
                .zip(keep)
                .filter(|(_, k)| **k)
                .map(|(x, _)| x)
                .collect(),
        },
        transform: t,
        file_pose: data.pose,
        scan_in_file: many.then_some(index),
        viewpoint,
        dropped_nonfinite: dropped,
    };
    Ok(Ok(Placed {
        range_map: rm,
        world,
        warnings,
    }))
}
