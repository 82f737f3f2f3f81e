//! Where an operator gets its kernel sums from: the one interface between the MLS
//! operators and the samples, so that each operator's logic (the surfel projection's
//! iterations, the implicit's foot point, the robust refits) is written once and runs
//! over either source:
//!
//! - [`ScalarSource`]: one k-d tree query per point and `f64` sums over the samples in
//!   their order ([`super::kernel`]): the reference, used for single evaluations
//!   ([`super::MlsOperator::evaluate`]) and by the tests;
//! - [`BlockSource`]: the samples of one brick gathered once ([`SampleBlock`]), each
//!   point's candidates picked from them, the sums in `f32` lanes: the field stage's.
//!
//! An accelerator back end would be a third source (or evaluate a whole brick's
//! corners against [`BlockSource::block`] at once): the pipeline only hands over a
//! brick's corners and its samples ([`crate::pipeline::field`]).

use super::block::{KernelScratch, KernelSums, SampleBlock};
use super::kernel::{candidates, neighborhood_among, Neighborhood};
use super::samples::MlsSamples;

/// Kernel sums at points, from some layout of the samples.
pub trait KernelSource {
    /// The samples.
    fn samples(&self) -> &MlsSamples;
    /// Prepares for points within `reach` of `c` (world units), forgetting earlier
    /// points (an evaluation starts with it).
    fn gather(&mut self, c: [f64; 3], reach: f64);
    /// The kernel sums at `p`; when `p` lies farther than the reach of the last
    /// [`Self::gather`] from where the candidates were gathered, they are gathered
    /// again around `p` with the same reach.
    fn sums(&mut self, p: [f64; 3]) -> KernelSums;
    /// After [`Self::sums`] at `p`: the surfel step's sums along the unit normal `n`
    /// with tangential weight `c` ([`super::surfel`]).
    fn surfel_step(&mut self, p: [f64; 3], n: [f64; 3], c: f64) -> (f64, f64);
    /// The samples whose kernel may reach the points of the last [`Self::gather`], in
    /// the samples' order (for operators with loops of their own).
    fn candidates(&self) -> &[u32];
}

/// The reference source: a tree query per [`KernelSource::gather`], `f64` sums.
pub struct ScalarSource<'a> {
    s: &'a MlsSamples,
    centre: [f64; 3],
    reach: f64,
    cand: Vec<u32>,
    nb: Neighborhood,
}

impl<'a> ScalarSource<'a> {
    /// Over `s`.
    pub fn new(s: &'a MlsSamples) -> Self {
        ScalarSource {
            s,
            centre: [0.0; 3],
            reach: -1.0,
            cand: Vec::new(),
            nb: Neighborhood {
                index: Vec::new(),
                phi: Vec::new(),
                sum: 0.0,
                coverage: 0.0,
                nearest: f64::INFINITY,
            },
        }
    }
}

impl KernelSource for ScalarSource<'_> {
    fn samples(&self) -> &MlsSamples {
        self.s
    }

    fn gather(&mut self, c: [f64; 3], reach: f64) {
        self.cand = candidates(self.s, c, reach);
        self.centre = c;
        self.reach = reach;
    }

    fn sums(&mut self, p: [f64; 3]) -> KernelSums {
        if distance(p, self.centre) > self.reach {
            self.gather(p, self.reach);
        }
        let s = self.s;
        self.nb = neighborhood_among(s, p, &self.cand);
        let mut n = [0.0f64; 3];
        let mut plane = 0.0;
        for (&i, &phi) in self.nb.index.iter().zip(&self.nb.phi) {
            let (x, ni) = (s.points[i as usize], s.normals[i as usize]);
            let d = [p[0] - x[0] as f64, p[1] - x[1] as f64, p[2] - x[2] as f64];
            plane += phi * (d[0] * ni[0] as f64 + d[1] * ni[1] as f64 + d[2] * ni[2] as f64);
            for a in 0..3 {
                n[a] += phi * ni[a] as f64;
            }
        }
        KernelSums {
            sum: self.nb.sum,
            coverage: self.nb.coverage,
            count: self.nb.index.len() as f64,
            nearest: self.nb.nearest,
            normal: n,
            plane,
        }
    }

    fn surfel_step(&mut self, p: [f64; 3], n: [f64; 3], c: f64) -> (f64, f64) {
        let s = self.s;
        let (mut num, mut den) = (0.0, 0.0);
        for (&i, &phi) in self.nb.index.iter().zip(&self.nb.phi) {
            let (x, ni) = (s.points[i as usize], s.normals[i as usize]);
            let d = [p[0] - x[0] as f64, p[1] - x[1] as f64, p[2] - x[2] as f64];
            let a = d[0] * ni[0] as f64 + d[1] * ni[1] as f64 + d[2] * ni[2] as f64;
            let b = n[0] * ni[0] as f64 + n[1] * ni[1] as f64 + n[2] * ni[2] as f64;
            let dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
            num += phi * ((1.0 - c) * a * b + c * dn);
            den += phi * ((1.0 - c) * b * b + c);
        }
        (num, den)
    }

    fn candidates(&self) -> &[u32] {
        &self.cand
    }
}

/// The work a [`BlockSource`] did, counted for the benchmarks.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FieldWork {
    /// k-d tree queries (one per region, and one per point that left its region).
    pub tree_queries: u64,
    /// Candidate selections by a linear scan of a block (one per group, and one per
    /// point that left its group).
    pub selections: u64,
    /// Entries those scans tested.
    pub selection_tests: u64,
    /// Kernel sums taken (one per point and iteration).
    pub sums: u64,
    /// Kernel evaluations `phi_i(p)` of those sums (candidates tested, padding
    /// included).
    pub kernel_evaluations: u64,
}

impl std::ops::Add for FieldWork {
    type Output = FieldWork;

    /// The sum of two counts.
    fn add(self, o: FieldWork) -> FieldWork {
        FieldWork {
            tree_queries: self.tree_queries + o.tree_queries,
            selections: self.selections + o.selections,
            selection_tests: self.selection_tests + o.selection_tests,
            sums: self.sums + o.sums,
            kernel_evaluations: self.kernel_evaluations + o.kernel_evaluations,
        }
    }
}

/// The field stage's source, in two levels: the samples a region (a brick of the
/// lattice) can reach, gathered once from the tree ([`Self::set_region`]); among them,
/// those a group of nearby points (eight corners of a cell) can reach
/// ([`Self::set_group`]), over which the kernel runs for every point of the group while
/// the point and its reach stay within the group's extent. A point that wandered
/// farther (an iterate that moved) gets its own candidates, selected from the region or,
/// beyond it, gathered from the tree; both ways pick the same samples by the same test
/// ([`SampleBlock::select`]), and whether a point is served by its group, the region or
/// the tree depends only on its position and on the lattice, so that the sums are the
/// same bits wherever the samples within reach are the same.
pub struct BlockSource<'a> {
    s: &'a MlsSamples,
    region: SampleBlock,
    extent: f64,
    group: SampleBlock,
    group_centre: [f64; 3],
    group_extent: f64,
    own: SampleBlock,
    own_centre: [f64; 3],
    own_reach: f64,
    spill: SampleBlock,
    reach: f64,
    on_group: bool,
    scratch: KernelScratch,
    keep: Vec<u32>,
    work: FieldWork,
}

impl<'a> BlockSource<'a> {
    /// Over `s`, with no region yet.
    pub fn new(s: &'a MlsSamples) -> Self {
        BlockSource {
            s,
            region: SampleBlock::default(),
            extent: -1.0,
            group: SampleBlock::default(),
            group_centre: [0.0; 3],
            group_extent: -1.0,
            own: SampleBlock::default(),
            own_centre: [0.0; 3],
            own_reach: -1.0,
            spill: SampleBlock::default(),
            reach: 0.0,
            on_group: false,
            scratch: KernelScratch::default(),
            keep: Vec::new(),
            work: FieldWork::default(),
        }
    }

    /// Gathers the samples whose kernel reaches within `extent` of `centre` (world
    /// units): the groups to come and their reach should lie there.
    pub fn set_region(&mut self, centre: [f64; 3], extent: f64) {
        self.region.gather(self.s, centre, extent);
        self.work.tree_queries += 1;
        self.extent = extent;
        self.group_extent = -1.0;
    }

    /// Selects from the region the samples whose kernel reaches within `extent` of
    /// `centre` (world units), for the points to come and their reach.
    pub fn set_group(&mut self, centre: [f64; 3], extent: f64) {
        self.select_into(Level::Group, centre, extent);
        self.group_centre = centre;
        self.group_extent = extent;
    }

    /// The region's samples.
    pub fn block(&self) -> &SampleBlock {
        &self.region
    }

    /// The work done so far.
    pub fn work(&self) -> FieldWork {
        self.work
    }

    fn current(&self) -> &SampleBlock {
        if self.on_group {
            &self.group
        } else {
            &self.own
        }
    }
}

/// Which list a selection fills.
#[derive(Clone, Copy)]
enum Level {
    Group,
    Own,
}

impl BlockSource<'_> {
    /// Selects into `level` the candidates of points within `reach` of `c`: from the
    /// region when they lie within its extent, gathered from the tree otherwise.
    fn select_into(&mut self, level: Level, c: [f64; 3], reach: f64) {
        let from = if distance(c, self.region.centre()) + reach <= self.extent {
            &self.region
        } else {
            self.spill.gather(self.s, c, reach);
            self.work.tree_queries += 1;
            &self.spill
        };
        self.work.selections += 1;
        self.work.selection_tests += from.len() as u64;
        let to = match level {
            Level::Group => &mut self.group,
            Level::Own => &mut self.own,
        };
        to.select(from, from.relative(c), reach as f32, &mut self.keep);
    }

    /// Selects the candidates of the point `c` itself and of points within `reach`.
    fn select_own(&mut self, c: [f64; 3], reach: f64) {
        self.select_into(Level::Own, c, reach);
        self.own_centre = c;
        self.own_reach = reach;
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl KernelSource for BlockSource<'_> {
    fn samples(&self) -> &MlsSamples {
        self.s
    }

    fn gather(&mut self, c: [f64; 3], reach: f64) {
        self.reach = reach;
        self.own_reach = -1.0;
        self.on_group = distance(c, self.group_centre) + reach <= self.group_extent;
        if !self.on_group {
            self.select_own(c, reach);
        }
    }

    fn sums(&mut self, p: [f64; 3]) -> KernelSums {
        // The group's candidates serve any point within its extent; a point outside
        // it uses candidates of its own, selected again when it moves beyond their
        // reach.
        self.on_group = distance(p, self.group_centre) <= self.group_extent;
        if !self.on_group && distance(p, self.own_centre) > self.own_reach {
            self.select_own(p, self.reach);
        }
        let b = if self.on_group {
            &self.group
        } else {
            &self.own
        };
        self.work.sums += 1;
        self.work.kernel_evaluations += b.padded_len() as u64;
        b.kernel(b.relative(p), &mut self.scratch)
    }

    fn surfel_step(&mut self, p: [f64; 3], n: [f64; 3], c: f64) -> (f64, f64) {
        let b = if self.on_group {
            &self.group
        } else {
            &self.own
        };
        b.surfel_step(
            b.relative(p),
            n.map(|v| v as f32),
            &mut self.scratch,
            c as f32,
        )
    }

    fn candidates(&self) -> &[u32] {
        self.current().indices()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mls::{
        MlsOperator, Operator, OperatorKind, OperatorParams, SupportParams, SurfelParams,
    };

    /// A sphere of radius 1 sampled by a Fibonacci lattice, radius h.
    fn sphere(count: usize, h: f32) -> MlsSamples {
        let pts = crate::mls::fibonacci_sphere(count);
        let w: Vec<f32> = (0..count)
            .map(|i| 0.4 + 0.6 * ((i % 7) as f32 / 6.0))
            .collect();
        MlsSamples::new(&pts, &pts, &w, &vec![h; count])
    }

    /// The block source's evaluations are the scalar reference's to within the f32
    /// arithmetic (the same for the robust operator), for every operator and wherever its candidates come from: the group,
    /// the region, or the tree (a region set far away).
    #[test]
    fn block_evaluations_are_the_references() {
        let h = 0.06f32;
        let m = sphere(20000, h);
        let s = (4.0 * std::f64::consts::PI / 20000.0).sqrt();
        let support = SupportParams::for_spacing(s, h as f64, 0.2);
        let params = OperatorParams {
            surfel: SurfelParams {
                far: 0.05,
                max_travel: 0.05 + 3.0 * h as f64,
                ..Default::default()
            },
            ..Default::default()
        };
        let centre = [0.3f64, 0.5, 0.8];
        let l = (centre[0] * centre[0] + centre[1] * centre[1] + centre[2] * centre[2]).sqrt();
        let on = centre.map(|v| v / l);
        for kind in OperatorKind::ALL {
            let op = Operator::new(kind, &m, support, &params);
            for far_region in [false, true] {
                let mut src = BlockSource::new(&m);
                let region = if far_region { [5.0, 5.0, 5.0] } else { on };
                src.set_region(region, 0.2);
                src.set_group(on, 0.05);
                let (mut defined, mut worst) = (0, 0.0f64);
                for i in 0..60 {
                    let t = i as f64 / 60.0;
                    let off = [0.03 * (7.0 * t).sin(), 0.03 * (5.0 * t).cos(), 0.02 * t];
                    let r = 1.0 + 0.08 * (t - 0.5);
                    let q = [0, 1, 2].map(|a| on[a] * r + off[a]);
                    let want = op.evaluate(q);
                    let got = op.evaluate_with(&mut src, q);
                    match (want, got) {
                        (Some(a), Some(b)) => {
                            defined += 1;
                            worst = worst.max((a.distance - b.distance).abs());
                            assert!((a.normal[0] - b.normal[0]).abs() < 1e-4);
                        }
                        (None, None) => {}
                        _ => panic!("{kind:?} at {q:?}: {want:?} against {got:?}"),
                    }
                }
                assert!(defined > 50, "{kind:?}: {defined} defined");
                println!(
                    "{kind:?} far region {far_region}: {defined} defined, worst {:.2e} h, {:?}",
                    worst / h as f64,
                    src.work()
                );
                // Measured: about 1e-7 h for the f32 sums; the robust refits run in f64
                // over the same samples, so they agree exactly.
                if kind == OperatorKind::Rimls {
                    assert_eq!(worst, 0.0);
                } else {
                    assert!(worst < 5e-7 * h as f64, "{kind:?}: {worst}");
                }
                let w = src.work();
                assert!(w.sums > 0 && w.kernel_evaluations >= w.sums);
                if far_region {
                    assert!(w.tree_queries > 1, "the group came from the tree");
                }
            }
            // Vertex normals.
            let mut src = BlockSource::new(&m);
            src.set_region(on, 0.2);
            src.set_group(on, 0.05);
            let v = on.map(|x| x as f32);
            let (a, sa, ra) = op.vertex_normal(&mut ScalarSource::new(&m), v, true);
            let (b, sb, rb) = op.vertex_normal(&mut src, v, true);
            assert!((ra - rb).abs() < 1e-6 * h as f64);
            assert!((a[0] - b[0]).abs() < 1e-5 && (a[2] - b[2]).abs() < 1e-5);
            assert!((sa - sb).abs() < 1e-4 * sa);
        }
    }
}
