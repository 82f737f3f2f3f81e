//! The data model: range maps, scan sets, transforms, bounds.

pub mod bounds;
pub mod perturb;
pub mod range_map;
pub mod scan_set;
pub mod transform;

pub use bounds::Aabb;
pub use perturb::{move_range_map, perturb, Perturbation};
pub use range_map::{Grid, NormalSource, RangeMap, Viewpoint};
pub use scan_set::{choose_origin, ScanSet};
pub use transform::{RigidCheck, Transform};
