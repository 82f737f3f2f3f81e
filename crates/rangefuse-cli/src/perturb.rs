//! `rangefuse perturb`: the inputs' poses, each composed with a small seeded rigid
//! motion, written as a MeshLab `.aln` or a Stanford `.conf` naming the same scan files.

use std::io::Write;

use anyhow::{bail, Context, Result};
use rangefuse::io::{aln_text, conf_text, AtomicFile};
use rangefuse::scan::{perturb, Perturbation};

use crate::args::{Cli, PerturbArgs};
use crate::pose_names::named_poses;
use crate::progress::Bars;
use crate::report::Timings;

/// Moves every range map of `set` by `motion` ([`perturb`]), the first one excepted
/// with `keep_first` (its motion is then the identity); the motions, in order. Also
/// `rangefuse.perturb` in Python.
pub fn perturb_set(
    set: &mut rangefuse::ScanSet,
    motion: &Perturbation,
    keep_first: bool,
) -> Vec<rangefuse::Transform> {
    let first = keep_first
        .then(|| set.range_maps.first().cloned())
        .flatten();
    let mut motions = perturb(set, motion);
    if let Some(rm) = first {
        set.range_maps[0] = rm;
        motions[0] = rangefuse::Transform::identity();
    }
    motions
}

/// Runs `rangefuse perturb`.
pub fn run(a: &PerturbArgs, cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    let motion = Perturbation {
        rotation_deg: a.rotation,
        translation: a.translation,
        seed: a.seed,
    };
    motion.validate().map_err(anyhow::Error::msg)?;
    let ext = a
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let conf = match ext.as_deref() {
        Some("aln") => false,
        Some("conf") => true,
        _ => bail!(
            "{}: the output must end in .aln or .conf",
            a.output.display()
        ),
    };
    let bars = Bars::new(cli.quiet);
    let mut timings = Timings::default();
    let mut set = crate::inputs::load_scans(&a.inputs, cli, &bars, &mut timings, err, false)?;
    let motions = perturb_set(&mut set, &motion, a.keep_first);
    let scans = named_poses(&set, &a.output)?;
    let text = if conf {
        conf_text(&scans)
    } else {
        aln_text(&scans)
    };
    let mut f = AtomicFile::create(&a.output)?;
    f.write_all(text.as_bytes())?;
    f.commit()
        .with_context(|| format!("{}: cannot write", a.output.display()))?;
    for (rm, m) in set.range_maps.iter().zip(&motions) {
        let t = m.translation();
        if m.is_identity() {
            writeln!(out, "{:<16} kept where it is (--keep-first)", rm.name)?;
            continue;
        }
        writeln!(
            out,
            "{:<16} rotated {} deg, moved by {} (motion translation {:.6} {:.6} {:.6})",
            rm.name, a.rotation, a.translation, t[0], t[1], t[2]
        )?;
    }
    writeln!(
        out,
        "{} poses written to {} (seed {})",
        set.range_maps.len(),
        a.output.display(),
        a.seed
    )?;
    Ok(())
}
