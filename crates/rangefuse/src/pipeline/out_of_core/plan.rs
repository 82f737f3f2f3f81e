//! The plan step: streams the range maps, one at a time, into the tiles' sample files.
//!
//! The weights need two global figures, the scan set's spacing (the median of the
//! per-range-map spacings) and the median density measure that normalises the density
//! weights. The plan therefore streams the range maps several times, each pass a
//! function here: (1) world bounds, for the frame origin ([`scan_origin`]); (2) normals
//! and the per-range-map weights (with the paper's sampling quality, which needs the
//! set spacing, a cheaper spacing-only pass comes first), spooled to `maps/`, keeping
//! only the density measures in memory (4 bytes per sample) for their median
//! ([`weigh_map`]); with adaptive support, the misalignment measure box by box over
//! the spools ([`measure_spooled`], 4 bytes per sample kept until the filter turns them
//! into radii); (3) the final weights and the sample filter, spooled again,
//! with the bounds of the kept samples, the lattice origin ([`filter_samples`]); (4)
//! samples per brick, which choose the tile size ([`choose_tiles`]); (5) binning into
//! tile files ([`bin_samples`]). Peak memory is one range map with its neighbourhood
//! graph, the density measures, one box of the measure, and the tile writers' buffers.
//!
//! Pass (2), the costly one, is each range map's alone once pass (1) has set the frame
//! origin, so the plan is also three steps that a distributed engine runs as tasks:
//! [`plan_start`] (the reuse check and pass 1), [`plan_range_map`] for each range map
//! (in any order, in any process that sees the work folder) and [`plan_finish`]
//! (passes 3 to 5 and `plan.txt`). [`plan`] is those steps in one process, so both
//! write the same files, byte for byte.
//!
//! Colour travels with each sample (its record's colour field): the scanner's RGB, or
//! with `color intensity` the raw intensity until the filter pass has seen every kept
//! sample's, when the stretch onto grey ([`SampleColors::intensity`], a percentile over
//! the whole set) is known and the binning writes the grey levels. That stretch holds
//! every kept sample's intensity at once (about 16 bytes per sample, against the 4 of
//! the density measures); RGB needs nothing beyond the records.

use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Instant;

use super::error::io_err;
use super::misalignment::{measure_spooled, SpooledMeasure};
use super::plan_file::{write_plan, PlanColor, PlanMisalignment};
use super::registration::{register_spooled, PlanRegistrationRun};
use super::tile_file::{
    push_sample, read_all, read_samples, sample_point, set_sample_color, ColorField, SampleWriters,
    SAMPLE_RECORD,
};
use super::weight_spool::{read_spool, write_spool, SpooledWeights};
use super::work_dir::fingerprint;
use super::{OutOfCoreError, OutOfCoreParams, StoredPlan, WorkDir};
use crate::io::{origin_for, scan_list, ScanList};
use crate::mls::samples::along_samples;
use crate::mls::usable_samples;
use crate::mls::vertex_colors::SampleColors;
use crate::pipeline::reconstruct::resolve_color;
use crate::pipeline::scale::{refuse_sharp, Scale};
use crate::pipeline::tiles::{plan_tiles, BrickCounts};
use crate::pipeline::{
    AdaptiveSupport, AlignMode, ColorSource, ReconstructError, ReconstructParams, TilePlan,
    WeightUse,
};
use crate::progress::Progress;
use crate::scan::{Aabb, RangeMap, ScanSet};
use crate::spatial::LatticeBuildHasher;
use crate::weights::{
    adaptive_radii, combine, confidence_factors, density_median, density_weight, map_spacing,
    map_weights, DensityMode, WeightParams,
};

/// Estimated bytes per sample of one range map while its weights are computed: the
/// points, normals and attributes, the k-d tree and the k-epsilon graph (k = 16
/// neighbours, index and length, both directions).
pub const BYTES_PER_MAP_SAMPLE: u64 = 400;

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
    /// What the registration step found and did, when it ran now (a reused plan has
    /// only its record, [`StoredPlan::registration`]).
    pub registration: Option<PlanRegistrationRun>,
}

/// Streams `inputs` into the tiles of `work` (see the module docs). Reuses an
/// existing plan made from the same inputs and parameters. The same as
/// [`plan_start`], [`plan_range_map`] for every range map, then [`plan_finish`].
pub fn plan(
    inputs: &[PathBuf],
    params: &OutOfCoreParams,
    work: &WorkDir,
    progress: &dyn Progress,
) -> Result<PlanSummary, OutOfCoreError> {
    let start = plan_start(inputs, params, work, progress)?;
    if let Some(reused) = start.reused {
        return Ok(reused);
    }
    let t = Instant::now();
    progress.start("weights", start.range_maps as u64);
    let mut maps = Vec::with_capacity(start.range_maps);
    for i in 0..start.range_maps {
        maps.push(plan_range_map(inputs, params, work, &start, i)?);
        progress.advance(1);
    }
    progress.finish();
    let passes = t.elapsed().as_secs_f64();
    let mut summary = plan_finish(params, work, &start, maps, progress)?;
    // The weights stage counts the range maps' passes too (not the registration and
    // the rest of plan_finish, which have stages of their own).
    if let Some(s) = summary.stages.iter_mut().find(|(n, _)| n == "weights") {
        s.1 += passes;
    }
    Ok(summary)
}

/// The first step of a plan made range map by range map, for a caller that runs each
/// range map's pass ([`plan_range_map`]) as its own task, in any process that sees the
/// work folder, and then [`plan_finish`]: what every range map's pass needs.
#[derive(Debug, Clone)]
pub struct PlanStart {
    /// The plan already in the work folder, made from the same inputs and parameters:
    /// nothing is left to do (the other fields are then unset).
    pub reused: Option<PlanSummary>,
    /// The fingerprint of the inputs and parameters ([`fingerprint`]).
    pub fingerprint: u64,
    /// World position of the scan set frame's zero, from every scan's bounds.
    pub scan_origin: [f64; 3],
    /// The set spacing the paper's sampling quality needs, world units (0 for the
    /// other density modes).
    pub set_spacing: f64,
    /// Range maps of the inputs.
    pub range_maps: usize,
    /// Problems found in the lists and transforms.
    pub warnings: Vec<String>,
    /// Wall time of each pass, seconds.
    pub stages: Vec<(String, f64)>,
}

/// What one range map's pass ([`plan_range_map`]) found, for [`plan_finish`].
#[derive(Debug, Clone, Default)]
pub struct MapPass {
    /// The range map's name (the registration's reports name range maps).
    pub name: String,
    /// The range map's spacing, world units.
    pub spacing: f64,
    /// `#P` density measures of its samples (the sampling quality before
    /// normalisation), for the set's median.
    pub density: Vec<f32>,
    /// True when it was spooled (it has normals).
    pub spooled: bool,
    /// True when it has RGB colour.
    pub rgb: bool,
    /// True when it has intensity.
    pub intensity: bool,
    /// Its load warnings.
    pub warnings: Vec<String>,
}

/// The start of a plan: the reuse check (an existing plan of the same fingerprint is
/// returned in [`PlanStart::reused`]), the work folder emptied of a stale plan, the
/// frame origin from every scan's bounds (pass 1) and the paper density's set spacing.
pub fn plan_start(
    inputs: &[PathBuf],
    params: &OutOfCoreParams,
    work: &WorkDir,
    progress: &dyn Progress,
) -> Result<PlanStart, OutOfCoreError> {
    let rp = &params.reconstruct_params()?;
    let fp = fingerprint(inputs, params)?;
    if let Ok(stored) = super::read_plan(work) {
        if stored.fingerprint == fp {
            return Ok(PlanStart {
                reused: Some(PlanSummary {
                    stored,
                    reused: true,
                    warnings: Vec::new(),
                    stages: Vec::new(),
                    registration: None,
                }),
                fingerprint: fp,
                scan_origin: [0.0; 3],
                set_spacing: 0.0,
                range_maps: 0,
                warnings: Vec::new(),
                stages: Vec::new(),
            });
        }
    }
    clear(work)?;
    let list = scan_list(inputs)?;
    let t = Instant::now();
    let scan_origin = scan_origin(&list, progress)?;
    let mut stages = vec![("bounds".to_string(), t.elapsed().as_secs_f64())];
    let t = Instant::now();
    let maps = MapReader {
        list: &list,
        origin: scan_origin,
        params,
        weights: &rp.weight_params,
    };
    let set_spacing = paper_spacing(&maps, progress)?;
    stages.push(("weights".to_string(), t.elapsed().as_secs_f64()));
    Ok(PlanStart {
        reused: None,
        fingerprint: fp,
        scan_origin,
        set_spacing,
        range_maps: list.len(),
        warnings: list.warnings.clone(),
        stages,
    })
}

/// Pass (2) of range map `index` (0 to [`PlanStart::range_maps`] - 1): read, normals,
/// raw weights, spooled to `maps/NNNNNN.raw` of `work`. Independent of the other range
/// maps' passes; `inputs` and `params` are those given to [`plan_start`].
pub fn plan_range_map(
    inputs: &[PathBuf],
    params: &OutOfCoreParams,
    work: &WorkDir,
    start: &PlanStart,
    index: usize,
) -> Result<MapPass, OutOfCoreError> {
    let rp = &params.reconstruct_params()?;
    let list = scan_list(inputs)?;
    if index >= list.len() {
        return Err(OutOfCoreError::NoRangeMap {
            index,
            count: list.len(),
        });
    }
    let maps = MapReader {
        list: &list,
        origin: start.scan_origin,
        params,
        weights: &rp.weight_params,
    };
    weigh_map(&maps, work, start.set_spacing, rp.color, index)
}

/// The rest of the plan once every range map's pass is done (`maps`, in range map
/// order): the weights' global figures, the registration step (`align auto` or `on`,
/// on the spools: [`register_spooled`]), the support, the sample filter, the tiles,
/// the binning into tile files and, last, `plan.txt`.
pub fn plan_finish(
    params: &OutOfCoreParams,
    work: &WorkDir,
    start: &PlanStart,
    maps: Vec<MapPass>,
    progress: &dyn Progress,
) -> Result<PlanSummary, OutOfCoreError> {
    if maps.len() != start.range_maps {
        return Err(OutOfCoreError::MapPasses {
            given: maps.len(),
            count: start.range_maps,
        });
    }
    let built = params.built()?;
    let fp = start.fingerprint;
    let mut warnings = start.warnings.clone();
    let mut stages = start.stages.clone();

    let t = Instant::now();
    let names: Vec<String> = maps.iter().map(|m| m.name.clone()).collect();
    let spooled: Vec<bool> = maps.iter().map(|m| m.spooled).collect();
    let weights = spooled_set(maps, &mut warnings, &built.params)?;
    let mut seconds = t.elapsed().as_secs_f64();
    let run = register_spooled(
        work,
        names,
        spooled,
        weights.spacing,
        start.scan_origin,
        built.align_mode,
        built.measures_noise(),
        &built.align.clone().unwrap_or_default(),
        params.tiles.memory_limit,
        progress,
    )?;
    // `smoothing auto`: h from the pairs' residuals the registration check measured.
    let (rp, support) = built.resolved(run.registration.evidence());
    let rp = &rp;
    let t = Instant::now();
    let h = plan_support(work, &weights, rp)?;
    seconds += t.elapsed().as_secs_f64();
    match stages.iter_mut().find(|(n, _)| n == "weights") {
        Some(s) => s.1 += seconds,
        None => stages.push(("weights".to_string(), seconds)),
    }
    stages.extend(run.registration.stages.iter().cloned());
    let mut timed =
        |name: &str, t: Instant| stages.push((name.to_string(), t.elapsed().as_secs_f64()));

    let t = Instant::now();
    let measure = match &rp.adaptive {
        Some(a) => Some(measure_spooled(
            work,
            &weights.spooled,
            weights.spacing,
            &a.measure,
            params.tiles.memory_limit,
            progress,
        )?),
        None => None,
    };
    if measure.is_some() {
        timed("misalignment", t);
    }

    let t = Instant::now();
    let radii = measure.as_ref().zip(rp.adaptive.as_ref());
    let mut filtered = filter_samples(work, &weights, h, radii, rp)?;
    timed("filter", t);

    let t = Instant::now();
    let tile_plan = choose_tiles(work, &weights, &filtered, rp, params)?;
    timed("plan", t);

    let t = Instant::now();
    let (color, greys) = filtered.colors(&weights);
    bin_samples(work, &weights.spooled, &tile_plan, greys, fp, progress)?;
    timed("binning", t);

    let stored = StoredPlan {
        fingerprint: fp,
        options: params.options.clone(),
        scan_origin: start.scan_origin,
        spacing: weights.spacing,
        h,
        h_min: filtered.h_min,
        h_max: filtered.h_max,
        samples: filtered.samples,
        range_maps: start.range_maps,
        color,
        registration: run.record.clone(),
        misalignment: measure.map(|m| PlanMisalignment {
            measured: m.counts.measured,
            spread: m.counts.spread,
            from_leaf: m.counts.from_leaf,
            from_nearest: m.counts.from_nearest,
            blocks: m.blocks,
            retried: m.retried,
            largest: m.largest,
        }),
        support,
        plan: tile_plan,
    };
    write_plan(work, &stored)?;
    Ok(PlanSummary {
        stored,
        reused: false,
        warnings,
        stages,
        registration: (built.align_mode != AlignMode::Off || built.measures_noise()).then_some(run),
    })
}

/// Empties the folders of a plan of other inputs or parameters: its tiles are stale.
fn clear(work: &WorkDir) -> Result<(), OutOfCoreError> {
    for p in work.plan_folders() {
        if p.exists() {
            std::fs::remove_dir_all(&p).map_err(io_err(&p))?;
        }
        std::fs::create_dir_all(&p).map_err(io_err(&p))?;
    }
    Ok(())
}

/// Pass (1): the world bounds of every scan, and from them the frame origin.
fn scan_origin(list: &ScanList, progress: &dyn Progress) -> Result<[f64; 3], OutOfCoreError> {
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
    Ok(origin_for(&world.expect("at least one scan")))
}

/// Reads the range maps of a scan list one at a time, with normals.
struct MapReader<'a> {
    list: &'a ScanList,
    origin: [f64; 3],
    params: &'a OutOfCoreParams,
    weights: &'a WeightParams,
}

impl MapReader<'_> {
    fn len(&self) -> usize {
        self.list.len()
    }

    fn weight_params(&self) -> &WeightParams {
        self.weights
    }

    /// Range map `i` in the scan set frame, with normals estimated where it has none,
    /// and its load warnings.
    fn read(&self, i: usize) -> Result<(RangeMap, Vec<String>), OutOfCoreError> {
        let (mut rm, w) = self.list.read(i, self.origin)?;
        // Each range map is processed whole: refuse one that alone exceeds the budget,
        // before its normals and weights take that memory.
        let needed = rm.len() as u64 * BYTES_PER_MAP_SAMPLE;
        let limit = self.params.tiles.memory_limit;
        if needed > limit {
            return Err(OutOfCoreError::RangeMapTooLarge {
                path: self.list.path(i).to_path_buf(),
                samples: rm.len(),
                needed,
                limit,
            });
        }
        crate::normals::estimate(&mut rm, &self.params.normals);
        Ok((rm, w))
    }
}

/// The median of the positive spacings, 0 when there are none.
fn median_spacing(mut s: Vec<f64>) -> f64 {
    s.retain(|v| *v > 0.0);
    s.sort_by(|a, b| a.total_cmp(b));
    s.get(s.len() / 2).copied().unwrap_or(0.0)
}

/// The set spacing the paper's sampling quality needs (a spacing-only pass over the
/// range maps); 0 for the other density modes, which do not use it.
fn paper_spacing(maps: &MapReader, progress: &dyn Progress) -> Result<f64, OutOfCoreError> {
    let wp = maps.weight_params();
    if wp.density != DensityMode::Paper {
        return Ok(0.0);
    }
    progress.start("spacing", maps.len() as u64);
    let mut s = Vec::with_capacity(maps.len());
    for i in 0..maps.len() {
        s.push(map_spacing(&maps.read(i)?.0, wp));
        progress.advance(1);
    }
    progress.finish();
    Ok(median_spacing(s))
}

/// What the weights pass found.
struct SpooledSet {
    /// The set spacing (median of the range maps' spacings), world units.
    spacing: f64,
    /// The median density measure.
    density_median: f32,
    /// The range maps spooled (those with normals), ascending.
    spooled: Vec<usize>,
    /// The colour source (`color auto` resolved) and the range maps that have it.
    color: Option<(ColorSource, usize)>,
}

/// The colour fields of range map `rm`'s samples for the colour `asked`: its RGB
/// (`auto`, `rgb`), its raw intensity (`intensity`), or none.
fn color_fields(rm: &RangeMap, asked: ColorSource) -> Vec<ColorField> {
    match asked {
        ColorSource::Auto | ColorSource::Rgb if rm.has_colors() => rm
            .colors
            .iter()
            .map(|&c| ColorField::color(Some(c)))
            .collect(),
        ColorSource::Intensity => match rm.attribute("intensity") {
            Some(v) => v
                .iter()
                .map(|&x| ColorField::of_intensity(Some(x)))
                .collect(),
            None => vec![ColorField::of_intensity(None); rm.len()],
        },
        _ => vec![ColorField::default(); rm.len()],
    }
}

/// Pass (2) of range map `i`: its raw weights and colour fields ([`color_fields`] of
/// `asked`), spooled to `maps/NNNNNN.raw` when it has normals; its spacing, density
/// measures and which colour sources it has.
fn weigh_map(
    maps: &MapReader,
    work: &WorkDir,
    set_spacing: f64,
    asked: ColorSource,
    i: usize,
) -> Result<MapPass, OutOfCoreError> {
    let wp = maps.weight_params();
    let (mut rm, warnings) = maps.read(i)?;
    let ws = map_weights(&rm, set_spacing, wp);
    let spooled = rm.has_normals();
    let (rgb, intensity) = (rm.has_colors(), rm.attribute("intensity").is_some());
    if spooled {
        let spool = SpooledWeights {
            colors: color_fields(&rm, asked),
            confidence: confidence_factors(&rm, wp),
            points: std::mem::take(&mut rm.points),
            normals: std::mem::take(&mut rm.normals),
            geodesic: ws.geodesic_weight,
            density: ws.sampling_quality.clone(),
        };
        write_spool(&work.map_spool(i, "raw"), &spool)?;
    }
    Ok(MapPass {
        name: rm.name.clone(),
        spacing: ws.spacing,
        density: ws.sampling_quality,
        spooled,
        rgb,
        intensity,
        warnings,
    })
}

/// The weights pass's result from every range map's (in range map order): the set
/// spacing and the median density measure; the load warnings added to `warnings`.
fn spooled_set(
    maps: Vec<MapPass>,
    warnings: &mut Vec<String>,
    rp: &ReconstructParams,
) -> Result<SpooledSet, OutOfCoreError> {
    let mut spacings = Vec::with_capacity(maps.len());
    let mut qualities: Vec<f32> = Vec::new();
    let mut spooled = Vec::new();
    let (mut rgb, mut intensity) = (0, 0);
    for (i, m) in maps.into_iter().enumerate() {
        warnings.extend(m.warnings);
        rgb += usize::from(m.rgb);
        intensity += usize::from(m.intensity);
        spacings.push(m.spacing);
        qualities.extend_from_slice(&m.density);
        if m.spooled {
            spooled.push(i);
        }
    }
    let spacing = median_spacing(spacings);
    if spacing <= 0.0 {
        return Err(ReconstructError::NoSamples.into());
    }
    let color = resolve_color(rp.color, rgb > 0, intensity > 0)?.map(|source| {
        let maps = if source == ColorSource::Intensity {
            intensity
        } else {
            rgb
        };
        (source, maps)
    });
    Ok(SpooledSet {
        spacing,
        density_median: density_median(qualities, rp.weight_params.density),
        spooled,
        color,
    })
}

/// The support radius h: it follows the voxel, and the voxel of a resolution is
/// measured on the kept samples' bounds, which then take a pass over the spooled range
/// maps before the filter pass ([`Scale::voxel_size`], [`Scale::support_radius`]).
fn plan_support(
    work: &WorkDir,
    set: &SpooledSet,
    rp: &ReconstructParams,
) -> Result<f64, OutOfCoreError> {
    let voxel = match rp.voxel.without_bounds(set.spacing) {
        Some(v) => v,
        None => {
            let mut bounds: Option<Aabb> = None;
            for &i in &set.spooled {
                let s = read_spool(&work.map_spool(i, "raw"))?;
                let w = final_weights(&s, set, rp);
                let r = vec![1.0f32; s.points.len()];
                if let Some(bb) = Aabb::of_f32(&usable_samples(&s.points, &s.normals, &w, &r).0) {
                    bounds = Some(bounds.map_or(bb, |a| a.union(&bb)));
                }
            }
            let bounds = bounds.ok_or(ReconstructError::NoSamples)?;
            Scale::voxel_size(rp, set.spacing, &bounds)
        }
    };
    Ok(Scale::support_radius(rp, set.spacing, voxel))
}

/// The final weights of one spooled range map (`#S`, before the sample filter).
fn final_weights(s: &SpooledWeights, set: &SpooledSet, rp: &ReconstructParams) -> Vec<f32> {
    let wp = &rp.weight_params;
    let d: Vec<f32> = s
        .density
        .iter()
        .map(|&q| density_weight(q, set.density_median, wp.density, wp.density_clamp))
        .collect();
    match rp.weights {
        WeightUse::None => vec![1.0; s.points.len()],
        WeightUse::Geodesic => s.geodesic.clone(),
        WeightUse::Sampling => d,
        WeightUse::All => combine(&s.geodesic, &d, &s.confidence),
    }
}

/// What the filter pass kept.
struct Filtered {
    /// Bounds of the kept samples.
    bounds: Aabb,
    /// Samples kept.
    samples: u64,
    /// Smallest radius.
    h_min: f32,
    /// Largest radius.
    h_max: f32,
    /// Kept samples with RGB (RGB runs).
    rgb_samples: u64,
    /// Each kept sample's intensity, in global order (intensity runs; empty otherwise).
    intensities: Vec<Option<f32>>,
}

impl Filtered {
    /// The plan's colour figures, and for an intensity run the grey level of every kept
    /// sample in global order (the in-core stretch, [`SampleColors::intensity`]).
    fn colors(&mut self, set: &SpooledSet) -> (Option<PlanColor>, Option<SampleColors>) {
        let Some((source, range_maps)) = set.color else {
            return (None, None);
        };
        let mut color = PlanColor {
            source,
            range_maps,
            samples: self.rgb_samples,
            intensity_range: None,
        };
        if source != ColorSource::Intensity {
            return (Some(color), None);
        }
        let (greys, range) = SampleColors::intensity(&std::mem::take(&mut self.intensities));
        color.samples = greys.coloured() as u64;
        color.intensity_range = range;
        (Some(color), Some(greys))
    }
}

/// The colour fields of the samples [`usable_samples`] keeps of one spooled range map
/// (`points`, `normals`, the final weights `w`, the radius `h`), in their order: the
/// in-core rule ([`along_samples`]) on a set of that range map alone.
fn kept_colors(
    points: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    w: &[f32],
    h: f32,
    colors: &[ColorField],
) -> Vec<ColorField> {
    let mut rm = RangeMap::from_points("spool", points);
    rm.normals = normals;
    let mut one = ScanSet::with_origin([0.0; 3]);
    one.range_maps.push(rm);
    along_samples(&one, Some(&[w]), None, h, &[Some(colors)])
        .into_iter()
        .map(Option::unwrap_or_default)
        .collect()
}

/// Pass (3): the final weights and the sample filter, each spooled range map rewritten
/// as sample records (`maps/NNNNNN.kept`), with radius `h` or, with adaptive support,
/// the in-core radii of the measure `radii` ([`adaptive_radii`]).
fn filter_samples(
    work: &WorkDir,
    set: &SpooledSet,
    h: f64,
    radii: Option<(&SpooledMeasure, &AdaptiveSupport)>,
    rp: &ReconstructParams,
) -> Result<Filtered, OutOfCoreError> {
    let mut bounds: Option<Aabb> = None;
    let mut samples = 0u64;
    let (mut h_min, mut h_max) = (f32::INFINITY, 0.0f32);
    let (mut rgb_samples, mut intensities) = (0u64, Vec::new());
    let source = set.color.map(|c| c.0);
    for (slot, &i) in set.spooled.iter().enumerate() {
        let raw_path = work.map_spool(i, "raw");
        let s = read_spool(&raw_path)?;
        let n = s.points.len();
        let weights = final_weights(&s, set, rp);
        let r = match radii {
            Some((m, a)) => adaptive_radii(&m.values[slot], a.kappa, h, a.max_factor * h),
            None => vec![h as f32; n],
        };
        debug_assert_eq!(r.len(), n);
        let (p, nn, w, r) = usable_samples(&s.points, &s.normals, &weights, &r);
        let c = match source {
            Some(_) => kept_colors(s.points, s.normals, &weights, h as f32, &s.colors),
            None => vec![ColorField::default(); p.len()],
        };
        debug_assert_eq!(c.len(), p.len());
        match source {
            Some(ColorSource::Intensity) => {
                intensities.extend(c.iter().map(|f| f.intensity()));
            }
            Some(_) => rgb_samples += c.iter().filter(|f| f.get().is_some()).count() as u64,
            None => {}
        }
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
        samples += p.len() as u64;
        let mut buf = Vec::with_capacity(p.len() * SAMPLE_RECORD);
        for k in 0..p.len() {
            push_sample(&mut buf, &p[k], &nn[k], w[k], r[k], c[k]);
        }
        let path = work.map_spool(i, "kept");
        std::fs::write(&path, &buf).map_err(io_err(&path))?;
        std::fs::remove_file(&raw_path).map_err(io_err(&raw_path))?;
    }
    let Some(bounds) = bounds else {
        return Err(ReconstructError::NoSamples.into());
    };
    Ok(Filtered {
        bounds,
        samples,
        h_min,
        h_max,
        rgb_samples,
        intensities,
    })
}

/// Pass (4): the lattice, samples per brick, the tiles.
fn choose_tiles(
    work: &WorkDir,
    set: &SpooledSet,
    kept: &Filtered,
    rp: &ReconstructParams,
    params: &OutOfCoreParams,
) -> Result<TilePlan, OutOfCoreError> {
    let h_max = kept.h_max as f64;
    refuse_sharp(rp)?;
    let scale = Scale::new(rp, set.spacing, h_max, &kept.bounds, kept.samples as usize)?;
    let setup = scale.field_setup(rp);
    let mut counts = BrickCounts::new(setup.origin, setup.voxel);
    for &i in &set.spooled {
        counts.add(&read_samples(&work.map_spool(i, "kept"))?.points);
    }
    Ok(plan_tiles(
        &counts.sorted(),
        &scale,
        setup,
        &params.tiles,
        rp,
    )?)
}

/// Pass (5): binning into the tiles' sample files, in global sample order (range map,
/// then sample), which the tiles' kernel sums rely on; with `greys` (an intensity run:
/// one per kept sample, in that order) the records' colour fields become the grey
/// levels.
fn bin_samples(
    work: &WorkDir,
    spooled: &[usize],
    tile_plan: &TilePlan,
    greys: Option<SampleColors>,
    fingerprint: u64,
    progress: &dyn Progress,
) -> Result<(), OutOfCoreError> {
    let mut next = 0usize;
    let index: HashMap<[i32; 3], usize, LatticeBuildHasher> = tile_plan
        .tiles
        .iter()
        .enumerate()
        .map(|(i, s)| (s.key, i))
        .collect();
    let mut writers = SampleWriters::new(
        (0..tile_plan.tiles.len())
            .map(|i| work.samples(i))
            .collect(),
        fingerprint,
    );
    progress.start("binning", spooled.len() as u64);
    for &m in spooled {
        let path = work.map_spool(m, "kept");
        let mut b = read_all(&path)?;
        for rec in b.chunks_exact_mut(SAMPLE_RECORD) {
            if let Some(g) = &greys {
                set_sample_color(rec, ColorField::color(g.colors[next]));
                next += 1;
            }
            let rec = &*rec;
            let mut failed = None;
            tile_plan.tiles_holding(sample_point(rec), |k| {
                if let (None, Some(&ti)) = (&failed, index.get(&k)) {
                    failed = writers.write(ti, rec).err();
                }
            });
            if let Some(e) = failed {
                return Err(e);
            }
        }
        std::fs::remove_file(&path).map_err(io_err(&path))?;
        progress.advance(1);
    }
    progress.finish();
    writers.finish()
}

#[cfg(test)]
mod tests;
