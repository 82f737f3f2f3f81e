//! Where the registration finds its range maps: all in memory ([`InMemoryMaps`], a
//! [`ScanSet`] with its weights), or wherever a caller keeps them (the out-of-core
//! plan reads them from its spools, a pair at a time).
//!
//! The registration ([`super::align_maps`], [`super::assess_maps`]) touches the range
//! maps in two ways only: pairwise work, each pair's result a function of the two
//! prepared surfaces ([`ScanSurface`]) alone ([`MapSource::pairwise`]), and moving one
//! range map by a rigid motion ([`MapSource::move_map`]). Everything else it keeps is
//! per range map and small (bounds, names, motions) or per pair (virtual point pairs).
//! So a source that prepares only the surfaces a group of pairs needs, group after
//! group, gives the same results, bit for bit, as one that holds them all.

use std::ops::{Deref, DerefMut};

use super::params::AlignParams;
use super::surface::{Motion, ScanSurface};
use super::RegisterError;
use crate::parallel;
use crate::scan::{move_range_map, Aabb, ScanSet};
use crate::weights::{scan_set_spacing, Weights};

/// The range maps of a registration (see the module docs).
pub trait MapSource {
    /// The error of reading or moving a range map (a [`RegisterError`] converts into it).
    type Error: From<RegisterError>;

    /// Range maps.
    fn len(&self) -> usize;

    /// True when there is no range map.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The name of range map `k`.
    fn name(&self, k: usize) -> String;

    /// The scan set's sample spacing (median of the range maps' spacings), world units.
    fn spacing(&self) -> f64;

    /// The world position of the stored frame's zero.
    fn origin(&self) -> [f64; 3];

    /// The bounds of range map `k` at its current pose (`None` when empty).
    fn bounds(&self, k: usize) -> Option<Aabb>;

    /// The first non-empty range map without normals, if any (by name).
    fn without_normals(&self) -> Option<String>;

    /// `f(pair, a, b)` for every pair `(a, b)` of `pairs`, with the surfaces of both
    /// range maps prepared at their current poses by [`ScanSurface::new`] with the
    /// drawing parameters of `draw` (`min_weight`, `samples`, `seed`); results in the
    /// order of `pairs`. Deterministic for any thread count.
    fn pairwise<T, F>(
        &mut self,
        pairs: &[(usize, usize)],
        draw: &AlignParams,
        f: F,
    ) -> Result<Vec<T>, Self::Error>
    where
        T: Send,
        F: Fn((usize, usize), &ScanSurface, &ScanSurface) -> T + Sync;
}

/// Range maps the refinement can move ([`super::align_maps`]; the check,
/// [`super::assess_maps`], only reads).
pub trait MovableMaps: MapSource {
    /// Moves range map `k` by `m` (stored frame) as [`move_range_map`] does.
    fn move_map(&mut self, k: usize, m: &Motion) -> Result<(), Self::Error>;
}

/// The range maps of a [`ScanSet`] in memory with their weights (`weights[i]` of range
/// map `i`; only the geodesic weights are used, which a rigid motion does not change):
/// `set` is a `&ScanSet` to read, a `&mut ScanSet` to move in place.
pub struct InMemoryMaps<'w, T> {
    /// The set.
    pub set: T,
    /// Its weights.
    pub weights: &'w [Weights],
}

impl<M: Deref<Target = ScanSet>> MapSource for InMemoryMaps<'_, M> {
    type Error = RegisterError;

    fn len(&self) -> usize {
        self.set.range_maps.len()
    }

    fn name(&self, k: usize) -> String {
        self.set.range_maps[k].name.clone()
    }

    fn spacing(&self) -> f64 {
        scan_set_spacing(self.weights)
    }

    fn origin(&self) -> [f64; 3] {
        self.set.origin
    }

    fn bounds(&self, k: usize) -> Option<Aabb> {
        self.set.range_maps[k].bounds()
    }

    fn without_normals(&self) -> Option<String> {
        self.set
            .range_maps
            .iter()
            .find(|r| !r.has_normals() && !r.is_empty())
            .map(|r| r.name.clone())
    }

    fn pairwise<T, F>(
        &mut self,
        pairs: &[(usize, usize)],
        draw: &AlignParams,
        f: F,
    ) -> Result<Vec<T>, RegisterError>
    where
        T: Send,
        F: Fn((usize, usize), &ScanSurface, &ScanSurface) -> T + Sync,
    {
        // Every range map's surface at once: memory is not the constraint here.
        let idx: Vec<usize> = (0..self.len()).collect();
        let (set, weights): (&ScanSet, _) = (&self.set, self.weights);
        let s = parallel::map_slice(&idx, |&i| {
            ScanSurface::new(
                &set.range_maps[i],
                i,
                &weights[i].geodesic_weight,
                draw.min_weight,
                draw.samples,
                draw.seed,
                draw.match_fitted,
            )
        });
        Ok(parallel::map_slice(pairs, |&(a, b)| {
            f((a, b), &s[a], &s[b])
        }))
    }
}

impl<M: DerefMut<Target = ScanSet>> MovableMaps for InMemoryMaps<'_, M> {
    fn move_map(&mut self, k: usize, m: &Motion) -> Result<(), RegisterError> {
        let origin = self.set.origin;
        move_range_map(&mut self.set.range_maps[k], origin, &m.to_world(origin));
        Ok(())
    }
}
