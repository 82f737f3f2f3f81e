//! The virtual range scanner: a mesh turned into a realistic scanning campaign whose
//! truth is known (organised range grids from perspective viewpoints, with noise,
//! dropouts, missing data, misalignment and outliers), for measuring reconstructions
//! and testing scanning plans.
//!
//! [`simulate`] (or a reusable [`Scanner`]) gives a [`Simulation`];
//! [`write_simulation`] writes it as PLY range maps with `.conf` / `.aln` alignments, the
//! ground truth and a JSON report, which [`crate::load()`] reads back like real scans.

pub mod bvh;
pub mod camera;
pub mod misalignment;
pub mod names;
pub mod output;
pub mod params;
pub mod report;
pub mod scanner;
pub mod viewpoints;

pub use bvh::{intersect_brute, RayBvh, RayHit};
pub use camera::Camera;
pub use misalignment::Misalignment;
pub use output::{write_simulation, SimulationFiles};
pub use params::{Layout, SimulateParams, ViewSpec};
pub use report::simulation_json;
pub use scanner::{simulate, ScanStats, Scanner, SimulateError, SimulatedScan, Simulation};
pub use viewpoints::{read_viewpoints, sphere_viewpoints, turntable_viewpoints};
