//! Pictures without a GPU: point clouds splatted and meshes rasterised into a z-buffer,
//! lit and coloured by an attribute through a perceptual ramp with a legend, from one
//! or several views, anti-aliased by supersampling; and PNG files of them.
//!
//! Start with [`render`] on a [`Scene`] with [`RenderParams`], then [`write_png`].

pub mod camera;
pub mod error;
pub mod font;
pub mod image;
pub mod legend;
pub mod png;
pub mod ramp;
pub mod raster;
pub mod scene;

pub use camera::{Camera, Orientation, View};
pub use error::RenderError;
pub use image::Image;
pub use legend::Legend;
pub use png::{decode_png, encode_png, write_png};
pub use ramp::Ramp;
pub use scene::{cameras, render, RenderParams, Scene, Shading};
