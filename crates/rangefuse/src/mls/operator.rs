//! Which MLS operator a reconstruction uses, and the one place where the choice turns
//! into an operator: the lattice field, the vertex normals, the tiles' halo and the
//! plan files all go through [`Operator`] and [`OperatorKind`], so that adding an
//! operator means adding a variant here (and its own file).

use super::feature_marks::{normal_spread, two_planes, FeatureParams, TwoPlanes};
use super::kernel::neighborhood_among;
use super::source::KernelSource;
use super::vertex_normals::field_normal;
use super::{Evaluation, Imls, MlsOperator, MlsSamples, Rimls, RimlsParams, SupportParams};
use super::{Surfel, SurfelParams};
use crate::params::ParamError;

/// Which operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OperatorKind {
    /// Surfel projection (Amenta and Kil 2004), the paper's.
    Surfel,
    /// One-pass implicit (Kolluri 2005).
    Imls,
    /// Robust implicit MLS (Oztireli et al. 2009, [`super::rimls`]), with
    /// [`RimlsParams`]: keeps sharp edges and corners.
    Rimls,
    /// The robust operator where the samples' normals say there is a sharp edge or
    /// corner, the surfel projection elsewhere ([`super::feature_marks`]: the lattice
    /// corners whose normal spread is above [`FeatureParams::spread`], dilated by
    /// [`FeatureParams::dilation`] cells, take the robust operator's value).
    Auto,
}

impl OperatorKind {
    /// Every kind, in the order of the command line's choices.
    pub const ALL: [OperatorKind; 4] = [
        OperatorKind::Surfel,
        OperatorKind::Imls,
        OperatorKind::Rimls,
        OperatorKind::Auto,
    ];

    /// The name on the command line and in plan files (`surfel`, `imls`, `rimls`).
    pub fn name(self) -> &'static str {
        match self {
            OperatorKind::Surfel => "surfel",
            OperatorKind::Imls => "imls",
            OperatorKind::Rimls => "rimls",
            OperatorKind::Auto => "auto",
        }
    }

    /// One line on what the operator is, for the command line's help.
    pub fn summary(self) -> &'static str {
        match self {
            OperatorKind::Surfel => "Surfel projection (Amenta and Kil 2004), as in the paper",
            OperatorKind::Imls => {
                "One-pass implicit MLS (Kolluri 2005): faster, sits outward on curved parts"
            }
            OperatorKind::Rimls => {
                "Robust implicit MLS (Oztireli, Guennebaud, Gross 2009): keeps sharp edges"
            }
            OperatorKind::Auto => {
                "rimls where the samples' normals spread (sharp edges and corners), surfel elsewhere"
            }
        }
    }

    /// The kind called `name` ([`Self::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The farthest (world units) an evaluation at `q` may look from `q` besides its
    /// kernel: the surfel projection walks up to `max_travel` (its bound) and gathers
    /// its candidates for [`super::surfel::REACH`] radii (at most `h_max`) around the
    /// iterate; the one-pass operators look from the foot point `q - d n` with `|d|` at
    /// most the kernel reach `kernel` (d is a weighted mean of `(q - x_i) . n_i`).
    /// Sizes a tile's halo.
    pub fn travel(self, max_travel: f64, kernel: f64, h_max: f64) -> f64 {
        match self {
            OperatorKind::Surfel | OperatorKind::Auto => {
                (max_travel + super::surfel::REACH * h_max).max(kernel)
            }
            OperatorKind::Imls | OperatorKind::Rimls => kernel,
        }
    }

    /// True when the tiled and out-of-core paths can use this kind: every operator,
    /// since each one's reach is bounded ([`Self::travel`]: the robust operator's refits
    /// run over the candidates of `q` and its support test at the foot point, as the
    /// one-pass operator's) and its sums run over candidates chosen by position and
    /// lattice alone, so a tile with that halo computes the in-core values.
    pub fn tiles(self) -> bool {
        true
    }
}

/// The parameters of every operator, each read by its own kind: what a reconstruction's
/// parameters and the field stage's set-up carry, so that an operator with parameters of
/// its own adds a field here and nowhere else.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OperatorParams {
    /// Surfel projection parameters (with [`OperatorKind::Surfel`]; their `far` and
    /// `max_travel` bound the lattice for every kind).
    pub surfel: SurfelParams,
    /// Robust implicit MLS parameters (with [`OperatorKind::Rimls`] and
    /// [`OperatorKind::Auto`]).
    pub rimls: RimlsParams,
    /// Where [`OperatorKind::Auto`] (and the extractor's `auto`) finds features.
    pub features: FeatureParams,
}

impl OperatorParams {
    /// Checks the parameters `kind` uses (the surfel bounds and the feature marking's
    /// are checked for every kind: they bound the lattice, and serve `extractor auto`,
    /// whatever the operator).
    pub fn validate(&self, kind: OperatorKind) -> Result<(), ParamError> {
        self.surfel.validate()?;
        // The feature marking serves `extractor auto` too, whatever the operator (its
        // defaults are valid).
        self.features.validate()?;
        match kind {
            OperatorKind::Rimls | OperatorKind::Auto => self.rimls.validate(),
            OperatorKind::Surfel | OperatorKind::Imls => Ok(()),
        }
    }
}

/// An operator of any kind over some samples, from [`Operator::new`].
pub enum Operator<'a> {
    /// Surfel projection.
    Surfel(Surfel<'a>),
    /// One-pass implicit.
    Imls(Imls<'a>),
    /// Robust implicit MLS.
    Rimls(Rimls<'a>),
    /// The robust operator at features, the surfel projection elsewhere.
    Auto(Surfel<'a>, Rimls<'a>, FeatureParams),
}

impl<'a> Operator<'a> {
    /// The operator of kind `kind` over `samples`, defined where `support` says, with
    /// the parameters of its kind (the others are ignored).
    pub fn new(
        kind: OperatorKind,
        samples: &'a MlsSamples,
        support: SupportParams,
        params: &OperatorParams,
    ) -> Self {
        match kind {
            OperatorKind::Surfel => Operator::Surfel(Surfel::new(samples, support, params.surfel)),
            OperatorKind::Imls => Operator::Imls(Imls::new(samples, support)),
            OperatorKind::Rimls => Operator::Rimls(Rimls::new(samples, support, params.rimls)),
            OperatorKind::Auto => Operator::Auto(
                Surfel::new(samples, support, params.surfel),
                Rimls::new(samples, support, params.rimls),
                params.features,
            ),
        }
    }

    /// The signed distance and normal at `q` with the kernel sums from `src`. With
    /// [`Operator::Auto`] at a single point: the robust operator when the normal
    /// spread at `q` is above the threshold, the surfel projection otherwise (the field
    /// stage dilates the marks over the lattice instead, [`Self::evaluate_marking`]).
    pub fn evaluate_with(&self, src: &mut impl KernelSource, q: [f64; 3]) -> Option<Evaluation> {
        match self {
            Operator::Surfel(o) => o.evaluate_with(src, q),
            Operator::Imls(o) => o.evaluate_with(src, q),
            Operator::Rimls(o) => o.evaluate_with(src, q),
            Operator::Auto(s, r, f) => {
                let mut at_q = None;
                let e = s.evaluate_recording(src, q, &mut at_q);
                let spread = at_q.map_or(0.0, |k| normal_spread(&k));
                let seed = spread > f.spread && {
                    src.gather(q, 0.0);
                    let nb = neighborhood_among(s.samples(), q, src.candidates());
                    f.seed(spread, &two_planes(s.samples(), &nb))
                };
                if seed {
                    r.evaluate_with(src, q)
                } else {
                    e
                }
            }
        }
    }

    /// The smooth value at `q`, the normal spread there ([`normal_spread`] of the
    /// kernel sums at `q`) and, where the spread is above `features`' threshold, the
    /// normals' split into two planes ([`two_planes`]; `None` below the threshold), for the field stage's first pass: the surfel projection's value
    /// with [`Operator::Auto`] (its first kernel sums give the spread at no cost), the
    /// operator's own value otherwise (the spread then costs one more kernel sum).
    pub fn evaluate_marking(
        &self,
        src: &mut impl KernelSource,
        q: [f64; 3],
        features: &FeatureParams,
    ) -> (Option<Evaluation>, f32, Option<TwoPlanes>) {
        let (e, spread) = match self {
            Operator::Surfel(s) | Operator::Auto(s, _, _) => {
                let mut at_q = None;
                let e = s.evaluate_recording(src, q, &mut at_q);
                (e, at_q.map_or(0.0, |k| normal_spread(&k)))
            }
            _ => {
                let e = self.evaluate_with(src, q);
                src.gather(q, 0.0);
                let k = src.sums(q);
                (e, normal_spread(&k))
            }
        };
        if spread <= features.spread {
            return (e, spread as f32, None);
        }
        src.gather(q, 0.0);
        let nb = neighborhood_among(src.samples(), q, src.candidates());
        (e, spread as f32, Some(two_planes(src.samples(), &nb)))
    }

    /// The robust operator's value at `q` ([`Operator::Auto`]'s at marked corners;
    /// the operator's own for the other kinds).
    pub fn evaluate_robust(&self, src: &mut impl KernelSource, q: [f64; 3]) -> Option<Evaluation> {
        match self {
            Operator::Auto(_, r, _) => r.evaluate_with(src, q),
            o => o.evaluate_with(src, q),
        }
    }

    /// Normal and quality (sum of kernel weights) at a mesh vertex `v` on the surface,
    /// and the distance from `v` to the nearest sample (world units; what
    /// [`SupportParams::near_data`] judges), the sums from `src`: the MLS vector field
    /// `normalize(sum phi_i n_i)`, which is the operator's normal on the surface; with
    /// `sharp` (an extractor that places vertices on sharp features), the robust
    /// operator's own normalised gradient, which keeps the two sides of an edge apart.
    pub fn vertex_normal(
        &self,
        src: &mut impl KernelSource,
        v: [f32; 3],
        sharp: bool,
    ) -> ([f32; 3], f32, f64) {
        match self {
            Operator::Rimls(r) if sharp => r.normal_with(src, v.map(f64::from)),
            _ => field_normal(src, v),
        }
    }

    /// [`Self::vertex_normal`] at a vertex whose nearest lattice point is `marked`
    /// ([`super::FeatureMarks::near`]): [`Operator::Auto`] takes the robust operator's
    /// normal there (with `sharp`) and the smooth field's elsewhere; the other kinds
    /// ignore the mark.
    pub fn vertex_normal_marked(
        &self,
        src: &mut impl KernelSource,
        v: [f32; 3],
        sharp: bool,
        marked: bool,
    ) -> ([f32; 3], f32, f64) {
        match self {
            Operator::Auto(_, r, _) if sharp && marked => r.normal_with(src, v.map(f64::from)),
            _ => self.vertex_normal(src, v, sharp),
        }
    }
}

impl MlsOperator for Operator<'_> {
    fn evaluate(&self, q: [f64; 3]) -> Option<Evaluation> {
        match self {
            Operator::Surfel(o) => o.evaluate(q),
            Operator::Imls(o) => o.evaluate(q),
            Operator::Rimls(o) => o.evaluate(q),
            Operator::Auto(s, _, _) => {
                self.evaluate_with(&mut super::ScalarSource::new(s.samples()), q)
            }
        }
    }
}
