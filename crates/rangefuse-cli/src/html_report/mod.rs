//! `rangefuse reconstruct --report`: one self-contained HTML file (pictures embedded as
//! base64 PNG and SVG) that shows what went in, what was done and what came out: the
//! range maps, the parameters, the per-range-map weight timings (the columns of Table 1
//! of Fiorin et al. 2008), each range map coloured by its geodesic weight, sampling
//! quality and misalignment (the paper's Figures 1, 4 and 8), the mesh from four views,
//! the histogram of vertex quality, the per-stage timings and peak memory, and, with a
//! reference, the `compare` figures and a picture of the distances.

pub mod compare_section;
pub mod histogram;
pub mod html_doc;
pub mod registration_section;
pub mod report_input;
pub mod tiled_report;
pub mod write_report;

pub use histogram::histogram;
pub use html_doc::{base64, escape};
pub use report_input::ReportInput;
pub use tiled_report::{write_tiled_report, TiledReportInput};
pub use write_report::{write_report, ReportSummary};
