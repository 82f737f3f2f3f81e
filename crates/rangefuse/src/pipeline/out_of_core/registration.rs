//! The registration step of the out-of-core plan (`align auto` or `on`): the in-core
//! registration ([`register_maps`]) run on the range maps spooled by the plan's
//! weights pass (`maps/NNNNNN.raw`: each sample's position, normal and geodesic
//! weight at the input poses), between that pass and the sample filter
//! ([`super::plan_finish`]). The refined motions move the spools themselves, so the
//! filter, the tiles and the binning see the refined range maps.
//!
//! The same poses, byte for byte, as in core: the registration touches the range maps
//! only pair by pair (each pair's overlap, residuals and ICP are functions of the two
//! prepared surfaces alone) and moves them one at a time by [`move_range_map`], the
//! function the in-core path moves them with; the spools hold the positions and normals
//! the in-core range maps hold (same reader, same normals), and the geodesic weights
//! and the spacing are those the in-core weights give (`tests/tiles_bunny.rs` shows the
//! samples equal). The global solve needs only each pair's virtual point pairs (at most
//! `pair_points`, 400 by default, a few tens of kilobytes a pair), never a range map.
//!
//! Held at once: the surfaces ([`ScanSurface`]: positions, normals, usable flags and
//! the k-d tree, about [`SURFACE_BYTES_PER_SAMPLE`] bytes a sample) of the range maps
//! of one group of pairs, taken in pair order while they fit the memory limit (at
//! least one pair; a group after the first keeps the surfaces it shares with the one
//! before), plus the spool of the range map being read or moved (about
//! [`LOAD_BYTES_PER_SAMPLE`] bytes a sample); and per range map its bounds, name and
//! motion, per pair its point pairs. The plan admits only range maps of at most the
//! limit over [`super::BYTES_PER_MAP_SAMPLE`] (400) bytes a sample, so two surfaces and
//! a load (2 x 64 + 80 = 208 bytes a sample) always fit.

use std::collections::{BTreeMap, BTreeSet};
use std::time::Instant;

use super::plan_file::PlanRegistration;
use super::weight_spool::{read_spool, write_spool};
use super::{OutOfCoreError, WorkDir};
use crate::parallel;
use crate::pipeline::{register_maps, AlignMode, Registration};
use crate::progress::Progress;
use crate::register::{AlignParams, MapSource, Motion, MovableMaps, ScanSurface};
use crate::scan::{move_range_map, Aabb, RangeMap};

/// Estimated bytes per sample of a prepared surface (positions and normals 24, the
/// usable flag, the k-d tree's points and indices about 20, the drawn subset).
pub const SURFACE_BYTES_PER_SAMPLE: u64 = 64;

/// Estimated bytes per sample while a spool is read or rewritten (the file's 40 bytes
/// and the arrays it is read into).
pub const LOAD_BYTES_PER_SAMPLE: u64 = 80;

/// The range maps of a plan, read from its spools (module docs).
pub(super) struct SpooledMaps<'a> {
    work: &'a WorkDir,
    names: Vec<String>,
    /// Per range map: spooled (it has normals).
    spooled: Vec<bool>,
    samples: Vec<u64>,
    bounds: Vec<Option<Aabb>>,
    spacing: f64,
    origin: [f64; 3],
    limit: u64,
    /// The most samples whose surfaces were held at once.
    pub(super) most_held: u64,
    /// Surfaces prepared (spool reads for pairwise work).
    pub(super) loads: usize,
}

impl<'a> SpooledMaps<'a> {
    /// The range maps of `work` (`names` and `spooled` per range map), the set's
    /// `spacing` and frame `origin`, within `limit` bytes: one pass over the spools
    /// for their bounds and sample counts.
    pub(super) fn new(
        work: &'a WorkDir,
        names: Vec<String>,
        spooled: Vec<bool>,
        spacing: f64,
        origin: [f64; 3],
        limit: u64,
    ) -> Result<Self, OutOfCoreError> {
        let n = names.len();
        let (mut samples, mut bounds) = (vec![0; n], vec![None; n]);
        for k in (0..n).filter(|&k| spooled[k]) {
            let s = read_spool(&work.map_spool(k, "raw"))?;
            samples[k] = s.points.len() as u64;
            bounds[k] = Aabb::of_f32(&s.points);
        }
        Ok(SpooledMaps {
            work,
            names,
            spooled,
            samples,
            bounds,
            spacing,
            origin,
            limit,
            most_held: 0,
            loads: 0,
        })
    }

    /// The surface of range map `k` from its spool.
    fn surface(&self, k: usize, draw: &AlignParams) -> Result<ScanSurface, OutOfCoreError> {
        let s = read_spool(&self.work.map_spool(k, "raw"))?;
        Ok(ScanSurface::from_parts(
            s.points,
            s.normals,
            k,
            &s.geodesic,
            draw.min_weight,
            draw.samples,
            draw.seed,
            draw.match_fitted,
        ))
    }

    fn held_bytes(&self, k: usize) -> u64 {
        self.samples[k] * SURFACE_BYTES_PER_SAMPLE
    }
}

impl MapSource for SpooledMaps<'_> {
    type Error = OutOfCoreError;

    fn len(&self) -> usize {
        self.names.len()
    }

    fn name(&self, k: usize) -> String {
        self.names[k].clone()
    }

    fn spacing(&self) -> f64 {
        self.spacing
    }

    fn origin(&self) -> [f64; 3] {
        self.origin
    }

    fn bounds(&self, k: usize) -> Option<Aabb> {
        self.bounds[k]
    }

    fn without_normals(&self) -> Option<String> {
        (0..self.len())
            .find(|&k| !self.spooled[k])
            .map(|k| self.names[k].clone())
    }

    fn pairwise<T, F>(
        &mut self,
        pairs: &[(usize, usize)],
        draw: &AlignParams,
        f: F,
    ) -> Result<Vec<T>, OutOfCoreError>
    where
        T: Send,
        F: Fn((usize, usize), &ScanSurface, &ScanSurface) -> T + Sync,
    {
        let largest = self.samples.iter().copied().max().unwrap_or(0);
        let budget = self.limit.saturating_sub(largest * LOAD_BYTES_PER_SAMPLE);
        let mut held: BTreeMap<usize, ScanSurface> = BTreeMap::new();
        let mut out = Vec::with_capacity(pairs.len());
        let mut p = 0;
        while p < pairs.len() {
            // The next group: pairs in order while their range maps' surfaces fit.
            let mut need = BTreeSet::new();
            let mut bytes = 0;
            let mut q = p;
            while q < pairs.len() {
                let (a, b) = pairs[q];
                let extra: u64 = [a, b]
                    .into_iter()
                    .filter(|k| !need.contains(k))
                    .map(|k| self.held_bytes(k))
                    .sum();
                if q > p && bytes + extra > budget {
                    break;
                }
                need.insert(a);
                need.insert(b);
                bytes += extra;
                q += 1;
            }
            held.retain(|k, _| need.contains(k));
            for &k in &need {
                if let std::collections::btree_map::Entry::Vacant(e) = held.entry(k) {
                    e.insert(self.surface(k, draw)?);
                    self.loads += 1;
                }
            }
            self.most_held = self
                .most_held
                .max(need.iter().map(|&k| self.samples[k]).sum());
            out.extend(parallel::map_slice(&pairs[p..q], |&(a, b)| {
                f((a, b), &held[&a], &held[&b])
            }));
            p = q;
        }
        Ok(out)
    }
}

impl MovableMaps for SpooledMaps<'_> {
    fn move_map(&mut self, k: usize, m: &Motion) -> Result<(), OutOfCoreError> {
        let path = self.work.map_spool(k, "raw");
        let mut s = read_spool(&path)?;
        // The in-core motion of a range map, on the spooled positions and normals.
        let mut rm = RangeMap::from_points(self.names[k].clone(), std::mem::take(&mut s.points));
        rm.normals = std::mem::take(&mut s.normals);
        move_range_map(&mut rm, self.origin, &m.to_world(self.origin));
        self.bounds[k] = rm.bounds();
        s.points = rm.points;
        s.normals = rm.normals;
        write_spool(&path, &s)
    }
}

/// What the plan's registration step did: the record of the plan file, and the full
/// registration (the check's evidence, the refinement's report, the stages).
#[derive(Debug, Clone, Default)]
pub struct PlanRegistrationRun {
    /// What `plan.txt` records.
    pub record: PlanRegistration,
    /// The registration's reports.
    pub registration: Registration,
    /// The most samples whose surfaces were held at once.
    pub most_held_samples: u64,
    /// The samples of every range map.
    pub total_samples: u64,
    /// Surfaces prepared from the spools (each a read of one spool).
    pub surface_loads: usize,
}

/// Runs the registration step (`mode`, `params`; the check for the noise too when
/// `measure_noise`, `smoothing auto`) on the spooled range maps of `work` (`names` and
/// `spooled` per range map; the set's `spacing`, frame `origin`), within `limit`
/// bytes; the spools are moved to the refined poses.
#[allow(clippy::too_many_arguments)]
pub(super) fn register_spooled(
    work: &WorkDir,
    names: Vec<String>,
    spooled: Vec<bool>,
    spacing: f64,
    origin: [f64; 3],
    mode: AlignMode,
    measure_noise: bool,
    params: &AlignParams,
    limit: u64,
    progress: &dyn Progress,
) -> Result<PlanRegistrationRun, OutOfCoreError> {
    if mode == AlignMode::Off && !measure_noise {
        return Ok(PlanRegistrationRun {
            record: PlanRegistration::off(),
            ..Default::default()
        });
    }
    let t = Instant::now();
    let mut maps = SpooledMaps::new(work, names, spooled, spacing, origin, limit)?;
    let read = t.elapsed().as_secs_f64();
    let mut registration = register_maps(&mut maps, mode, measure_noise, params, progress)?;
    if let Some(s) = registration.stages.first_mut() {
        s.1 += read;
    }
    let motions = registration.refined.as_ref().map_or(Vec::new(), |rep| {
        rep.scans.iter().map(|s| s.motion).collect()
    });
    let record = PlanRegistration {
        mode,
        refined: registration.moved(),
        motions,
        dropped: registration
            .dropped()
            .into_iter()
            .map(|(a, b, _)| (a, b))
            .collect(),
    };
    Ok(PlanRegistrationRun {
        record,
        registration,
        most_held_samples: maps.most_held,
        total_samples: maps.samples.iter().sum(),
        surface_loads: maps.loads,
    })
}
