//! Loading the inputs of a command: scans, warnings on stderr, normals.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use rangefuse::normals::{estimate_all, NormalParams};
use rangefuse::{LoadOptions, ScanSet};

use crate::args::Cli;
use crate::progress::Bars;
use crate::report::Timings;

/// Loads `inputs` as the `load` stage, prints the load warnings (unless quiet) and,
/// when `normals`, gives every range map normals as the `normals` stage.
pub fn load_scans(
    inputs: &[PathBuf],
    cli: &Cli,
    bars: &Bars,
    timings: &mut Timings,
    err: &mut dyn Write,
    normals: bool,
) -> Result<ScanSet> {
    let mut set = timings.time("load", || {
        rangefuse::load(inputs, &LoadOptions::default(), bars)
    })?;
    if !cli.quiet {
        for w in &set.warnings {
            writeln!(err, "warning: {w}")?;
        }
    }
    if normals {
        timings.time("normals", || {
            estimate_all(&mut set, &NormalParams::default(), bars)
        });
    }
    Ok(set)
}

/// The `--reference` mesh of `a`, read (and timed) before the long work so that a bad
/// one fails first; one with no triangles is an error.
pub(crate) fn read_reference(
    a: &crate::args::ReconstructArgs,
    timings: &mut Timings,
) -> anyhow::Result<Option<rangefuse::io::MeshData>> {
    let Some(p) = &a.reference else {
        return Ok(None);
    };
    let m = timings.time("read reference", || rangefuse::io::read_mesh(p))?;
    if m.faces.is_empty() {
        anyhow::bail!("{}: the reference has no triangles", p.display());
    }
    Ok(Some(m))
}
