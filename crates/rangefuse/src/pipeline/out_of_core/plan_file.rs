//! `plan.txt`, the plan as the tile and merge steps read it: a text file, so that a
//! person can see what a work folder holds and a step on another machine needs nothing
//! else. One `option name value` line per reconstruction option set (the options
//! builder's [`ReconstructOptions::entries`], from which reading rebuilds the
//! parameters, so that a hand-edited option is checked as any front end's), one
//! `key values...` line per derived field, then one `tile` line per tile; floats are
//! written in Rust's shortest round-trip form, so that reading gives back every bit.

use std::collections::HashMap;
use std::path::Path;
use std::str::FromStr;

use super::error::io_err;
use super::params::supported;
use super::{OutOfCoreError, WorkDir};
use crate::io::AtomicFile;
use crate::mls::{OperatorKind, OperatorParams, SupportParams, SurfelParams};
use crate::options::OptionError;
use crate::pipeline::report::ColorReport;
use crate::pipeline::scale::{extraction_halo, halo_cells, refuse_sharp, tile_halo, WideBand};
use crate::pipeline::tiles::refused_cleanup;
use crate::pipeline::{
    AlignMode, BuiltParams, ColorSource, FieldSetup, NoiseSupport, ReconstructError,
    ReconstructOptions, TilePlan, TileSpec,
};
use crate::register::Motion;

/// A plan as stored in `plan.txt`.
#[derive(Debug, Clone)]
pub struct StoredPlan {
    /// Fingerprint of the inputs and parameters that made it.
    pub fingerprint: u64,
    /// The reconstruction options that made it (the derived fields below follow from
    /// them and the data).
    pub options: ReconstructOptions,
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
    /// The vertex colours' source and figures, when the mesh gets colours.
    pub color: Option<PlanColor>,
    /// What the registration step did (the refined poses, the decision).
    pub registration: PlanRegistration,
    /// What the misalignment measure found, with adaptive support.
    pub misalignment: Option<PlanMisalignment>,
    /// What `smoothing auto` measured and chose (`None` with a fixed smoothing), on the
    /// `smoothing` line (`smoothing fixed`, or `smoothing auto SMOOTHING PAIRS
    /// RESIDUAL`, the residual `none` when no pair was measured); `h` follows from it.
    pub support: Option<NoiseSupport>,
    /// The tiles.
    pub plan: TilePlan,
}

/// The registration step's record, on the plan's `registration` line (`registration
/// MODE kept|refined`, `off` alone for `align off`), one `motion K` line per range map
/// moved (its refinement's motion of the stored frame, `x -> R x + t`: the nine
/// entries of R row-major, then t, shortest round-trip floats) and one `dropped A B`
/// line per pair the refinement left out of the pose graph. The tiles' samples are at
/// the refined poses already; the record says which poses they are, and a hand-edited
/// one is refused if it disagrees with the options.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanRegistration {
    /// The option's mode.
    pub mode: AlignMode,
    /// True when the poses were refined (`on`, or `auto` deciding so).
    pub refined: bool,
    /// The refinement's motion of each range map (the identity for those it did not
    /// move), in range map order; empty unless refined.
    pub motions: Vec<Motion>,
    /// The pairs (range map indices) the refinement dropped from the pose graph.
    pub dropped: Vec<(usize, usize)>,
}

impl PlanRegistration {
    /// The record of `align off`.
    pub fn off() -> Self {
        PlanRegistration {
            mode: AlignMode::Off,
            ..Default::default()
        }
    }

    /// The decision in words: `off`, `kept` or `refined`.
    pub fn decision(&self) -> &'static str {
        match (self.mode, self.refined) {
            (AlignMode::Off, _) => "off",
            (_, false) => "kept",
            (_, true) => "refined",
        }
    }
}

impl StoredPlan {
    /// The colour figures of the mesh merged from this plan's tiles, whose merge found
    /// `uncoloured` vertices that no coloured sample reaches.
    pub fn color_report(&self, uncoloured: usize) -> Option<ColorReport> {
        self.color.map(|c| ColorReport {
            source: c.source,
            range_maps: c.range_maps,
            samples: c.samples as usize,
            uncoloured_vertices: uncoloured,
            intensity_range: c.intensity_range,
        })
    }
}

/// What the plan's misalignment measure did (adaptive support, docs/design.md section
/// 9), on the plan's `misalignment` line: `misalignment none` without adaptive support,
/// else `misalignment MEASURED SPREAD LEAF NEAREST BLOCKS RETRIED LARGEST`. The samples'
/// radii are in the sample files; the figures are the in-core measure's
/// ([`crate::weights::Misalignment`]) and how the plan computed it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PlanMisalignment {
    /// Samples projected.
    pub measured: usize,
    /// Samples valued by spreading.
    pub spread: usize,
    /// Samples valued from their octree leaf.
    pub from_leaf: usize,
    /// Samples valued from the nearest valued sample.
    pub from_nearest: usize,
    /// Boxes computed (1: the whole set at once).
    pub blocks: usize,
    /// Samples computed again in a larger box.
    pub retried: usize,
    /// Most samples one box held.
    pub largest: usize,
}

/// Where the samples' colours came from: what the plan found, recorded on its `color`
/// line (`color none`, `color rgb MAPS SAMPLES`, `color intensity MAPS SAMPLES LO HI`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanColor {
    /// RGB or intensity (`color auto` resolved).
    pub source: ColorSource,
    /// Range maps that have it.
    pub range_maps: usize,
    /// Kept samples that have it.
    pub samples: u64,
    /// The intensities stretched onto grey (intensity only).
    pub intensity_range: Option<(f32, f32)>,
}

/// The plan file's version: 2 records the reconstruction options; 3 the colour; 4 the
/// registration; 5 the misalignment measure (adaptive support); 6 the support's choice
/// (`smoothing auto`). It goes with the sample and tile files of
/// [`super::tile_file::FORMAT_VERSION`] 5.
const VERSION: &str = "6";

/// The first line of a plan file.
const FIRST_LINE: &str = "rangefuse-plan 6";

/// The `smoothing` line's values.
fn smoothing_text(s: &Option<NoiseSupport>) -> String {
    match s {
        None => "fixed".to_string(),
        Some(s) => format!(
            "auto {} {} {}",
            s.smoothing,
            s.pairs,
            s.residual.map_or("none".to_string(), |r| r.to_string())
        ),
    }
}

/// The `misalignment` line's values.
fn misalignment_text(m: &Option<PlanMisalignment>) -> String {
    match m {
        None => "none".to_string(),
        Some(m) => format!(
            "{} {} {} {} {} {} {}",
            m.measured, m.spread, m.from_leaf, m.from_nearest, m.blocks, m.retried, m.largest
        ),
    }
}

/// The `color` line's values.
fn color_text(c: &Option<PlanColor>) -> String {
    match c {
        None => "none".to_string(),
        Some(c) => {
            let mut t = format!("{} {} {}", c.source.name(), c.range_maps, c.samples);
            if let Some((lo, hi)) = c.intensity_range {
                t += &format!(" {lo} {hi}");
            }
            t
        }
    }
}

/// The `registration` line.
fn registration_text(r: &PlanRegistration) -> String {
    match r.mode {
        AlignMode::Off => "registration off".to_string(),
        m => format!("registration {} {}", m.name(), r.decision()),
    }
}

/// The text of `plan.txt` for `s`.
fn plan_text(s: &StoredPlan) -> String {
    let p = &s.plan;
    let f = &p.setup;
    let v3 = |v: [f64; 3]| format!("{} {} {}", v[0], v[1], v[2]);
    let su = &f.operators.surfel;
    let mut lines = vec![
        FIRST_LINE.to_string(),
        format!("fingerprint {:016x}", s.fingerprint),
    ];
    for (name, value) in s.options.entries() {
        lines.push(format!("option {name} {value}"));
    }
    lines.extend([
        format!("scan_origin {}", v3(s.scan_origin)),
        format!("spacing {}", s.spacing),
        format!("h {}", s.h),
        format!("h_min {}", s.h_min),
        format!("h_max {}", s.h_max),
        format!("samples {}", s.samples),
        format!("range_maps {}", s.range_maps),
        format!("color {}", color_text(&s.color)),
        format!("lattice_origin {}", v3(f.origin)),
        format!("voxel {}", f.voxel),
        format!(
            "support {} {} {}",
            f.support.min_weight_sum, f.support.min_relative, f.support.max_nearest
        ),
        format!("operator {}", OperatorKind::name(f.operator)),
        format!(
            "surfel {} {} {} {} {}",
            su.c, su.tolerance, su.max_iterations, su.far, su.max_travel
        ),
        format!("dilate {}", p.dilate),
        format!("tile_bricks {}", p.tile_bricks),
        format!("halo {}", p.halo),
        format!("estimated_bytes {}", p.estimated_bytes),
        format!(
            "min_quality {}",
            p.min_quality.map_or("none".to_string(), |q| q.to_string())
        ),
    ]);
    let r = &s.registration;
    lines.push(registration_text(r));
    for (k, m) in r.motions.iter().enumerate() {
        if *m != Motion::identity() {
            let v: Vec<String> =
                m.r.iter()
                    .flatten()
                    .chain(&m.t)
                    .map(|x| x.to_string())
                    .collect();
            lines.push(format!("motion {k} {}", v.join(" ")));
        }
    }
    for (a, b) in &r.dropped {
        lines.push(format!("dropped {a} {b}"));
    }
    lines.push(format!("tiles {}", p.tiles.len()));
    for t in &p.tiles {
        lines.push(format!(
            "tile {} {} {} {} {}",
            t.key[0], t.key[1], t.key[2], t.samples, t.own_samples
        ));
    }
    // Last, so that the line numbers above are those of plans before it.
    lines.push(format!(
        "misalignment {}",
        misalignment_text(&s.misalignment)
    ));
    lines.push(format!("smoothing {}", smoothing_text(&s.support)));
    let mut text = lines.join("\n");
    text.push('\n');
    text
}

/// Writes `plan.txt` of `work` (atomically: a reader sees the old plan or the new).
pub(super) fn write_plan(work: &WorkDir, s: &StoredPlan) -> Result<(), OutOfCoreError> {
    let mut a = AtomicFile::create(&work.plan())?;
    a.write_all(plan_text(s).as_bytes())?;
    a.commit()?;
    Ok(())
}

/// The lines of a plan file by key: line number (1-based) and values; the `option`
/// and `tile` lines apart, in order.
struct Fields<'a> {
    path: &'a Path,
    lines: HashMap<&'a str, (usize, Vec<&'a str>)>,
    options: Vec<(usize, Vec<&'a str>)>,
    motions: Vec<(usize, Vec<&'a str>)>,
    dropped: Vec<(usize, Vec<&'a str>)>,
    tiles: Vec<TileSpec>,
}

impl<'a> Fields<'a> {
    fn parse(path: &'a Path, text: &'a str) -> Result<Self, OutOfCoreError> {
        let mut f = Fields {
            path,
            lines: HashMap::new(),
            options: Vec::new(),
            motions: Vec::new(),
            dropped: Vec::new(),
            tiles: Vec::new(),
        };
        for (n, l) in text.lines().enumerate() {
            let mut w = l.split_whitespace();
            let Some(k) = w.next() else { continue };
            let rest: Vec<&str> = w.collect();
            if k == "tile" {
                f.tiles.push(f.tile(n + 1, &rest)?);
            } else if k == "option" {
                f.options.push((n + 1, rest));
            } else if k == "motion" {
                f.motions.push((n + 1, rest));
            } else if k == "dropped" {
                f.dropped.push((n + 1, rest));
            } else {
                f.lines.insert(k, (n + 1, rest));
            }
        }
        match f.lines.get("rangefuse-plan") {
            None => Err(f.bad(
                1,
                format!("not a rangefuse plan (first line '{FIRST_LINE}')"),
            )),
            Some((n, v)) if v[..] != [VERSION] => Err(f.bad(
                *n,
                format!(
                    "a plan of version {}, this version reads '{FIRST_LINE}': make the plan again",
                    v.join(" ")
                ),
            )),
            Some(_) => Ok(f),
        }
    }

    /// The error for line `line` (0 when the whole file is at fault).
    fn bad(&self, line: usize, message: String) -> OutOfCoreError {
        OutOfCoreError::BadPlan {
            path: self.path.to_path_buf(),
            line,
            message,
        }
    }

    /// A `tile` line's values: key, samples, own samples.
    fn tile(&self, line: usize, v: &[&str]) -> Result<TileSpec, OutOfCoreError> {
        let v: Vec<i64> = v
            .iter()
            .map(|x| x.parse::<i64>())
            .collect::<Result<_, _>>()
            .map_err(|e| self.bad(line, format!("tile: {e}")))?;
        if v.len() != 5 {
            return Err(self.bad(line, "tile needs 5 numbers".into()));
        }
        Ok(TileSpec {
            key: [v[0] as i32, v[1] as i32, v[2] as i32],
            samples: v[3] as u64,
            own_samples: v[4] as u64,
        })
    }

    /// Line number and the `count` values of line `k`.
    fn values(&self, k: &str, count: usize) -> Result<(usize, &[&'a str]), OutOfCoreError> {
        match self.lines.get(k) {
            Some((n, v)) if v.len() == count => Ok((*n, v)),
            Some((n, _)) => Err(self.bad(*n, format!("{k} needs {count} values"))),
            None => Err(self.bad(0, format!("missing line '{k}'"))),
        }
    }

    /// Value `v` of line `k` (line number `line`), parsed.
    fn number<T: FromStr>(&self, v: &str, line: usize, k: &str) -> Result<T, OutOfCoreError> {
        v.parse::<T>()
            .map_err(|_| self.bad(line, format!("{k}: '{v}' is not a number")))
    }

    /// The `count` numbers of line `k`.
    fn numbers<T: FromStr>(&self, k: &str, count: usize) -> Result<Vec<T>, OutOfCoreError> {
        let (n, v) = self.values(k, count)?;
        v.iter().map(|x| self.number(x, n, k)).collect()
    }

    /// The one number of line `k`.
    fn one<T: FromStr>(&self, k: &str) -> Result<T, OutOfCoreError> {
        let (n, v) = self.values(k, 1)?;
        self.number(v[0], n, k)
    }

    /// The three numbers of line `k`.
    fn v3(&self, k: &str) -> Result<[f64; 3], OutOfCoreError> {
        let v = self.numbers(k, 3)?;
        Ok([v[0], v[1], v[2]])
    }

    /// The one word of line `k`, with its line number.
    fn word(&self, k: &str) -> Result<(usize, &'a str), OutOfCoreError> {
        let (n, v) = self.values(k, 1)?;
        Ok((n, v[0]))
    }

    /// The error of the options builder for line `line`.
    fn bad_option(&self, line: usize, error: OptionError) -> OutOfCoreError {
        OutOfCoreError::PlanOption {
            path: self.path.to_path_buf(),
            line,
            error,
        }
    }

    /// The line of option `name` (0 when it is not set: a default is at fault).
    fn option_line(&self, name: &str) -> usize {
        self.options
            .iter()
            .find(|(_, v)| v.first() == Some(&name))
            .map_or(0, |(n, _)| *n)
    }

    /// The `option` lines through the options builder: the options and the parameters
    /// they build. An unknown option, a bad value or an option twice is an error naming
    /// its line; a cross-option rule or a range check names the line of the option it
    /// names; options the out-of-core path does not run (a plan cannot have been made
    /// with them) name the line of the option refused.
    fn options(&self) -> Result<(ReconstructOptions, BuiltParams), OutOfCoreError> {
        let mut o = ReconstructOptions::new();
        for (n, v) in &self.options {
            let [name, value] = v[..] else {
                return Err(self.bad(*n, "option needs a name and a value".into()));
            };
            let first = self.option_line(name);
            if first != *n {
                let message = format!("option {name} is given on line {first} already");
                return Err(self.bad(*n, message));
            }
            o.set(name, value).map_err(|e| self.bad_option(*n, e))?;
        }
        let built = o.build().map_err(|e| {
            let named = match &e {
                OptionError::Value { name, .. } => Some(*name),
                OptionError::Needs { option, .. } | OptionError::Conflicts { option, .. } => {
                    Some(*option)
                }
                OptionError::Param(p) => Some(p.name),
                _ => None,
            };
            self.bad_option(named.map_or(0, |m| self.option_line(m)), e)
        })?;
        let refused = |e: ReconstructError, name: &str| {
            self.bad(
                self.option_line(name),
                format!("not an option of a plan: {e}"),
            )
        };
        supported(&built).map_err(|e| {
            refused(
                e,
                refused_cleanup(&built.params.cleanup).map_or("", |r| r.0),
            )
        })?;
        refuse_sharp(&built.params).map_err(|e| {
            refused(
                e,
                if built.params.operator.tiles() {
                    "extractor"
                } else {
                    "operator"
                },
            )
        })?;
        Ok((o, built))
    }

    /// The `color` line, checked against the colour the options ask for.
    fn color(&self, built: &BuiltParams) -> Result<Option<PlanColor>, OutOfCoreError> {
        let (n, v) = match self.lines.get("color") {
            Some((n, v)) => (*n, v),
            None => return Err(self.bad(0, "missing line 'color'".into())),
        };
        let source =
            match v.first() {
                Some(&"none") if v.len() == 1 => None,
                Some(&"rgb") if v.len() == 3 => Some(ColorSource::Rgb),
                Some(&"intensity") if v.len() == 3 || v.len() == 5 => Some(ColorSource::Intensity),
                _ => return Err(self.bad(
                    n,
                    "color needs 'none', 'rgb MAPS SAMPLES' or 'intensity MAPS SAMPLES [LO HI]'"
                        .into(),
                )),
            };
        let asked = built.params.color;
        let fits = match source {
            None => matches!(asked, ColorSource::Auto | ColorSource::None),
            Some(s) => s == asked || (s == ColorSource::Rgb && asked == ColorSource::Auto),
        };
        if !fits {
            let message = format!(
                "color {}, but the options give color {}",
                v[0],
                asked.name()
            );
            return Err(self.bad(n, message));
        }
        let Some(source) = source else {
            return Ok(None);
        };
        let intensity_range = if v.len() == 5 {
            Some((
                self.number(v[3], n, "color")?,
                self.number(v[4], n, "color")?,
            ))
        } else {
            None
        };
        Ok(Some(PlanColor {
            source,
            range_maps: self.number(v[1], n, "color")?,
            samples: self.number(v[2], n, "color")?,
            intensity_range,
        }))
    }

    /// The `smoothing` line, `auto` exactly when the options ask for it.
    fn support(
        &self,
        built: &BuiltParams,
        spacing: f64,
    ) -> Result<Option<NoiseSupport>, OutOfCoreError> {
        let (n, v) = match self.lines.get("smoothing") {
            Some((n, v)) => (*n, v),
            None => return Err(self.bad(0, "missing line 'smoothing'".into())),
        };
        let s = match v[..] {
            ["fixed"] => None,
            ["auto", smoothing, pairs, residual] => {
                let residual = match residual {
                    "none" => None,
                    r => Some(self.number::<f64>(r, n, "smoothing")?),
                };
                Some(NoiseSupport::new(
                    self.number(smoothing, n, "smoothing")?,
                    residual,
                    spacing,
                    self.number(pairs, n, "smoothing")?,
                ))
            }
            _ => {
                let message = "smoothing needs 'fixed' or 'auto SMOOTHING PAIRS RESIDUAL'";
                return Err(self.bad(n, message.into()));
            }
        };
        if s.is_some() != built.measures_noise() {
            let message = format!(
                "smoothing {}, but the options give smoothing {}",
                v[0],
                built.smoothing.name()
            );
            return Err(self.bad(n, message));
        }
        Ok(s)
    }

    /// The `misalignment` line, present exactly when the options ask for adaptive
    /// support.
    fn misalignment(
        &self,
        built: &BuiltParams,
    ) -> Result<Option<PlanMisalignment>, OutOfCoreError> {
        let (n, v) = match self.lines.get("misalignment") {
            Some((n, v)) => (*n, v),
            None => return Err(self.bad(0, "missing line 'misalignment'".into())),
        };
        let adaptive = built.params.adaptive.is_some();
        let m = match v[..] {
            ["none"] => None,
            _ if v.len() == 7 => {
                let f = |i: usize| self.number::<usize>(v[i], n, "misalignment");
                Some(PlanMisalignment {
                    measured: f(0)?,
                    spread: f(1)?,
                    from_leaf: f(2)?,
                    from_nearest: f(3)?,
                    blocks: f(4)?,
                    retried: f(5)?,
                    largest: f(6)?,
                })
            }
            _ => {
                let message = "misalignment needs 'none' or 'MEASURED SPREAD LEAF NEAREST BLOCKS RETRIED LARGEST'";
                return Err(self.bad(n, message.into()));
            }
        };
        if m.is_some() != adaptive {
            let message = format!(
                "misalignment {}, but the options give adaptive {adaptive}",
                v.join(" ")
            );
            return Err(self.bad(n, message));
        }
        Ok(m)
    }

    /// Checks that the derived setup that follows from the options (the operator, the
    /// quality trim) is what the options rebuild, and that the halo holds what the
    /// operator and the extractor need (from the plan's own lines and `h_max`).
    fn agrees(
        &self,
        plan: &TilePlan,
        built: &BuiltParams,
        h_max: f32,
    ) -> Result<(), OutOfCoreError> {
        let p = &built.params;
        let f = &plan.setup;
        let needed = extraction_halo(
            tile_halo(
                f.operator,
                f.operators.surfel.max_travel,
                f64::from(h_max),
                // The band of the widest sample (adaptive support).
                plan.wide.map_or(plan.dilate, |w| {
                    w.dilation_of(f64::from(h_max)).max(plan.dilate)
                }),
                f.voxel,
            ),
            halo_cells(f.operator, p.extractor, &f.operators.features),
            f.voxel,
        );
        if plan.halo < needed {
            let (n, _) = self.word("halo")?;
            let message = format!(
                "halo {}, less than the {needed} that the options need (operator {}, extractor {})",
                plan.halo,
                p.operator.name(),
                p.extractor.name()
            );
            return Err(self.bad(n, message));
        }
        if plan.setup.operator != p.operator {
            let (n, _) = self.word("operator")?;
            let message = format!(
                "operator {}, but the options give operator {}",
                plan.setup.operator.name(),
                p.operator.name()
            );
            return Err(self.bad(n, message));
        }
        if plan.min_quality != p.min_quality {
            let (n, _) = self.word("min_quality")?;
            let q = |q: Option<f32>| q.map_or("none".to_string(), |q| q.to_string());
            let message = format!(
                "min_quality {}, but the options give min_quality {}",
                q(plan.min_quality),
                q(p.min_quality)
            );
            return Err(self.bad(n, message));
        }
        Ok(())
    }

    /// The `registration`, `motion` and `dropped` lines, checked against the options'
    /// mode and the range maps' count.
    fn registration(
        &self,
        built: &BuiltParams,
        range_maps: usize,
    ) -> Result<PlanRegistration, OutOfCoreError> {
        let (n, v) = match self.lines.get("registration") {
            Some((n, v)) => (*n, v),
            None => return Err(self.bad(0, "missing line 'registration'".into())),
        };
        let (mode, refined) = match v[..] {
            ["off"] => (AlignMode::Off, false),
            ["auto", "kept"] => (AlignMode::Auto, false),
            ["auto", "refined"] => (AlignMode::Auto, true),
            ["on", "refined"] => (AlignMode::On, true),
            _ => {
                return Err(self.bad(
                    n,
                    "registration needs 'off', 'auto kept', 'auto refined' or 'on refined'".into(),
                ))
            }
        };
        if mode != built.align_mode {
            let message = format!(
                "registration {}, but the options give align {}",
                mode.name(),
                built.align_mode.name()
            );
            return Err(self.bad(n, message));
        }
        let index = |line: usize, v: &str, what: &str| -> Result<usize, OutOfCoreError> {
            let k: usize = self.number(v, line, what)?;
            if k >= range_maps {
                return Err(self.bad(line, format!("{what}: range map {k} of {range_maps}")));
            }
            Ok(k)
        };
        let mut motions = Vec::new();
        if refined {
            motions = vec![Motion::identity(); range_maps];
        }
        for (line, v) in &self.motions {
            if !refined {
                return Err(self.bad(
                    *line,
                    "motion of a plan whose poses were not refined".into(),
                ));
            }
            if v.len() != 13 {
                return Err(self.bad(*line, "motion needs a range map and 12 numbers".into()));
            }
            let k = index(*line, v[0], "motion")?;
            let x: Vec<f64> = v[1..]
                .iter()
                .map(|t| self.number(t, *line, "motion"))
                .collect::<Result<_, _>>()?;
            motions[k] = Motion {
                r: [[x[0], x[1], x[2]], [x[3], x[4], x[5]], [x[6], x[7], x[8]]],
                t: [x[9], x[10], x[11]],
            };
        }
        let mut dropped = Vec::new();
        for (line, v) in &self.dropped {
            if v.len() != 2 || !refined {
                return Err(self.bad(
                    *line,
                    "dropped needs two range maps of a refined plan".into(),
                ));
            }
            dropped.push((
                index(*line, v[0], "dropped")?,
                index(*line, v[1], "dropped")?,
            ));
        }
        Ok(PlanRegistration {
            mode,
            refined,
            motions,
            dropped,
        })
    }

    fn fingerprint(&self) -> Result<u64, OutOfCoreError> {
        let (n, fp) = self.word("fingerprint")?;
        u64::from_str_radix(fp, 16).map_err(|_| self.bad(n, "fingerprint: not hex".into()))
    }

    fn operator(&self) -> Result<OperatorKind, OutOfCoreError> {
        let (n, o) = self.word("operator")?;
        OperatorKind::from_name(o)
            .filter(|k| k.tiles())
            .ok_or_else(|| {
                self.bad(
                    n,
                    format!("operator '{o}': expected surfel, imls, rimls or auto"),
                )
            })
    }

    fn min_quality(&self) -> Result<Option<f32>, OutOfCoreError> {
        match self.word("min_quality")? {
            (_, "none") => Ok(None),
            (n, q) => Ok(Some(self.number(q, n, "min_quality")?)),
        }
    }

    /// The field set-up of the plan's lines; the robust operator's parameters, which
    /// follow from the options alone, from the options `built`.
    fn setup(&self, built: &BuiltParams) -> Result<FieldSetup, OutOfCoreError> {
        let sup: Vec<f64> = self.numbers("support", 3)?;
        let (n, sf) = self.values("surfel", 5)?;
        let f = |i: usize| self.number::<f64>(sf[i], n, "surfel");
        Ok(FieldSetup {
            origin: self.v3("lattice_origin")?,
            voxel: self.one("voxel")?,
            support: SupportParams {
                min_weight_sum: sup[0],
                min_relative: sup[1],
                max_nearest: sup[2],
            },
            operator: self.operator()?,
            operators: OperatorParams {
                surfel: SurfelParams {
                    c: f(0)?,
                    tolerance: f(1)?,
                    max_iterations: self.number(sf[2], n, "surfel")?,
                    far: f(3)?,
                    max_travel: f(4)?,
                },
                // Not a line of their own: the options give them (the set-up copies
                // them unscaled, `Scale::field_setup`).
                rimls: built.params.operators.rimls,
                features: built.params.operators.features,
            },
        })
    }

    /// The tile plan, checked against the parameters the options `built`.
    fn tile_plan(self, built: &BuiltParams) -> Result<TilePlan, OutOfCoreError> {
        let count: usize = self.one("tiles")?;
        if count != self.tiles.len() {
            let message = format!("{} tile lines for 'tiles {count}'", self.tiles.len());
            return Err(self.bad(0, message));
        }
        let setup = self.setup(built)?;
        let (h, spacing, h_max): (f64, f64, f32) =
            (self.one("h")?, self.one("spacing")?, self.one("h_max")?);
        let plan = TilePlan {
            wide: WideBand::for_radii(h, spacing, setup.voxel, f64::from(h_max)),
            setup,
            dilate: self.one("dilate")?,
            tile_bricks: self.one("tile_bricks")?,
            halo: self.one("halo")?,
            estimated_bytes: self.one("estimated_bytes")?,
            min_quality: self.min_quality()?,
            trim: built.params.cleanup.trim,
            extractor: built.params.extractor,
            extractors: built.params.extractors,
            tiles: Vec::new(),
        };
        self.agrees(&plan, built, self.one("h_max")?)?;
        Ok(TilePlan {
            tiles: self.tiles,
            ..plan
        })
    }
}

/// Reads `plan.txt` of `work`.
pub fn read_plan(work: &WorkDir) -> Result<StoredPlan, OutOfCoreError> {
    let path = work.plan();
    let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
    let f = Fields::parse(&path, &text)?;
    let (options, built) = f.options()?;
    let range_maps = f.one("range_maps")?;
    let spacing = f.one("spacing")?;
    Ok(StoredPlan {
        support: f.support(&built, spacing)?,
        registration: f.registration(&built, range_maps)?,
        misalignment: f.misalignment(&built)?,
        fingerprint: f.fingerprint()?,
        options,
        scan_origin: f.v3("scan_origin")?,
        spacing,
        h: f.one("h")?,
        h_min: f.one("h_min")?,
        h_max: f.one("h_max")?,
        samples: f.one("samples")?,
        range_maps,
        color: f.color(&built)?,
        plan: f.tile_plan(&built)?,
    })
}

#[cfg(test)]
mod tests;
