//! Parameters of the registration refinement.

use super::RegisterError;

/// Parameters of [`align`](super::align). Lengths are multiples of the scan set's
/// sample spacing (the median of the range maps' median spacings) unless stated.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignParams {
    /// Rounds of pairwise ICP followed by the global solve. Default 3 (the second round
    /// typically moves the poses by a hundredth of the first; the third confirms).
    pub rounds: usize,
    /// Samples drawn per range map for matching (a seeded random subset of those with
    /// a geodesic weight of at least `min_weight`). Default 4000.
    pub samples: usize,
    /// Smallest geodesic weight of a sample used for matching, on both sides of a
    /// match: samples near a scan border are the noisiest and their nearest neighbour
    /// on the other scan is often across the other scan's border. Default 0.5 (about
    /// four spacings inside the border with the default blend of 8).
    pub min_weight: f32,
    /// Largest motion of a range map from its input pose, in spacings. A range map that
    /// the refinement would move farther is held at its input pose and reported; a pair
    /// whose ICP needs more than twice this is left out. Default 6.
    pub max_motion: f64,
    /// Largest distance of a match in the first ICP iteration, in spacings; later
    /// iterations narrow it to four times the median match distance (at least
    /// `min_distance`). Default 8.
    pub max_distance: f64,
    /// Smallest match distance gate, in spacings. Default 1.5.
    pub min_distance: f64,
    /// Largest angle between the normals of a match, degrees. Default 45.
    pub max_normal_angle: f64,
    /// Smallest overlap of a pair: the fraction of either range map's drawn samples with
    /// a match on the other within `max_distance`. Default 0.05.
    pub min_overlap: f64,
    /// Smallest number of matches of a pair. Default 100.
    pub min_matches: usize,
    /// ICP iterations per pair at most. Default 40.
    pub iterations: usize,
    /// Virtual point pairs kept per aligned pair for the global solve. Default 400.
    pub pair_points: usize,
    /// The range map held fixed (its index). Default 0, the first, as in a MeshLab
    /// `.aln` whose first mesh is the reference.
    pub fixed: usize,
    /// Seed of the sample subsets. Default 1.
    pub seed: u64,
    /// Match a noisy range map on the surface fitted to its samples' neighbours
    /// ([`super::surface`]'s module docs) rather than on its samples. Default true; the
    /// registration check ([`super::assess_alignment`]) measures the samples themselves,
    /// since its threshold and the support rule's noise estimate are calibrated on them.
    pub match_fitted: bool,
}

impl Default for AlignParams {
    fn default() -> Self {
        AlignParams {
            rounds: 3,
            samples: 4000,
            min_weight: 0.5,
            max_motion: 6.0,
            max_distance: 8.0,
            min_distance: 1.5,
            max_normal_angle: 45.0,
            min_overlap: 0.05,
            min_matches: 100,
            iterations: 40,
            pair_points: 400,
            fixed: 0,
            seed: 1,
            match_fitted: true,
        }
    }
}

impl AlignParams {
    /// Checks every value; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), RegisterError> {
        let bad = |name: &'static str, value: String, expected: &'static str| {
            Err(RegisterError::Param {
                name,
                value,
                expected,
            })
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if self.rounds == 0 || self.rounds > 100 {
            return bad("rounds", self.rounds.to_string(), "must be 1 to 100");
        }
        if self.samples < 10 {
            return bad("samples", self.samples.to_string(), "must be at least 10");
        }
        if !(0.0..=1.0).contains(&self.min_weight) {
            return bad(
                "min_weight",
                self.min_weight.to_string(),
                "must be within [0, 1]",
            );
        }
        for (name, v) in [
            ("max_motion", self.max_motion),
            ("max_distance", self.max_distance),
            ("min_distance", self.min_distance),
        ] {
            if !positive(v) {
                return bad(
                    name,
                    v.to_string(),
                    "must be a finite number of spacings > 0",
                );
            }
        }
        if self.min_distance > self.max_distance {
            return bad(
                "min_distance",
                self.min_distance.to_string(),
                "must not exceed max_distance",
            );
        }
        if !(self.max_normal_angle > 0.0 && self.max_normal_angle <= 90.0) {
            return bad(
                "max_normal_angle",
                self.max_normal_angle.to_string(),
                "must be within (0, 90] degrees",
            );
        }
        if !(0.0..=1.0).contains(&self.min_overlap) {
            return bad(
                "min_overlap",
                self.min_overlap.to_string(),
                "must be within [0, 1]",
            );
        }
        if self.min_matches < 6 {
            return bad(
                "min_matches",
                self.min_matches.to_string(),
                "must be at least 6",
            );
        }
        if self.iterations == 0 || self.iterations > 1000 {
            return bad(
                "iterations",
                self.iterations.to_string(),
                "must be 1 to 1000",
            );
        }
        if self.pair_points < 3 {
            return bad(
                "pair_points",
                self.pair_points.to_string(),
                "must be at least 3",
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_each_bad_value_is_named() {
        assert_eq!(AlignParams::default().validate(), Ok(()));
        let cases: Vec<(AlignParams, &str)> = vec![
            (
                AlignParams {
                    rounds: 0,
                    ..Default::default()
                },
                "rounds",
            ),
            (
                AlignParams {
                    samples: 3,
                    ..Default::default()
                },
                "samples",
            ),
            (
                AlignParams {
                    min_weight: 1.5,
                    ..Default::default()
                },
                "min_weight",
            ),
            (
                AlignParams {
                    max_motion: f64::NAN,
                    ..Default::default()
                },
                "max_motion",
            ),
            (
                AlignParams {
                    min_distance: 9.0,
                    ..Default::default()
                },
                "min_distance",
            ),
            (
                AlignParams {
                    max_normal_angle: 0.0,
                    ..Default::default()
                },
                "max_normal_angle",
            ),
            (
                AlignParams {
                    min_overlap: -0.1,
                    ..Default::default()
                },
                "min_overlap",
            ),
            (
                AlignParams {
                    iterations: 0,
                    ..Default::default()
                },
                "iterations",
            ),
        ];
        for (p, name) in cases {
            match p.validate() {
                Err(RegisterError::Param { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name}: {other:?}"),
            }
        }
    }
}
