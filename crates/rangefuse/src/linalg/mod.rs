//! Linear algebra at the bottom of the crate: 3-vector arithmetic on plain arrays
//! ([`vec3`]), small dense solves ([`dense`], the only `nalgebra` user) and sparse
//! systems of small blocks ([`sparse`], the only `faer` user). Everything
//! else imports from here, so there is one definition of each operation and the
//! floating-point operation order is the same wherever it is used.

pub mod dense;
pub mod sparse;
pub mod vec3;

pub use dense::{
    rotation_about_axis, rotation_from_vector, solve_spd, solve_truncated, symmetric_eigen,
    symmetric_eigen3,
};
pub use sparse::BlockSystem;
pub use vec3::{cross, cross32, distance, dot, dot32, normalize, sub, sub_widened, unit, unit_f32};
