//! The report's registration section: the mode, the check's evidence and decision,
//! how far the refinement moved each range map and the pairs it dropped from the pose
//! graph; the in-core and the tiled report's.

use std::fmt::Write as _;

use anyhow::Result;
use rangefuse::pipeline::{AlignMode, PlanRegistration, Registration};
use rangefuse::register::Motion;

use super::html_doc::{escape, fmt_len, Doc};

/// The registration step: its mode, the check's evidence and decision, and how far the
/// refinement moved each range map.
pub(crate) fn registration_section(
    doc: &mut Doc,
    mode: AlignMode,
    reg: &Registration,
) -> Result<()> {
    let names: Vec<String> = match (&reg.refined, &reg.assessment) {
        (Some(r), _) => r.scans.iter().map(|s| s.name.clone()).collect(),
        (None, Some(a)) => a.scans.iter().map(|s| s.name.clone()).collect(),
        (None, None) => Vec::new(),
    };
    let name = |k: usize| names.get(k).cloned().unwrap_or_else(|| "?".into());
    doc.html.push_str("<h2>Registration</h2>\n");
    writeln!(doc.html, "<p>--align {}.", mode.name())?;
    if let Some(a) = &reg.assessment {
        writeln!(
            doc.html,
            " Each overlapping pair aligned on its own; a range map's ratio is the median \
             over its pairs of the residual before over after (docs/design.md section \
             5.1): {}.</p>",
            escape(&a.reason)
        )?;
        let rows: Vec<Vec<String>> = a
            .scans
            .iter()
            .map(|s| {
                vec![
                    s.name.clone(),
                    s.ratio.map_or("-".into(), |r| format!("{r:.2}")),
                ]
            })
            .collect();
        doc.table(&["range map", "ratio"], &rows)?;
        let rows: Vec<Vec<String>> = a
            .pairs
            .iter()
            .map(|p| {
                vec![
                    name(p.a),
                    name(p.b),
                    format!("{:.3}", p.overlap),
                    fmt_len(p.before.median),
                    fmt_len(p.after.median),
                    format!("{:.2}", p.ratio),
                ]
            })
            .collect();
        doc.table(
            &[
                "range map",
                "range map",
                "overlap",
                "residual",
                "after the pair's ICP",
                "ratio",
            ],
            &rows,
        )?;
    } else {
        doc.html.push_str("</p>\n");
    }
    if let Some(r) = &reg.refined {
        writeln!(
            doc.html,
            "<p>Refined: median pair residual {} -> {}, {} rounds.</p>",
            fmt_len(r.residual_before.median),
            fmt_len(r.residual_after.median),
            r.rounds
        )?;
        let rows: Vec<Vec<String>> = r
            .scans
            .iter()
            .map(|s| {
                vec![
                    s.name.clone(),
                    fmt_len(s.displacement),
                    format!("{:.4}", s.rotation_deg),
                    s.held.clone().unwrap_or_else(|| "refined".into()),
                ]
            })
            .collect();
        doc.table(&["range map", "moved by", "rotation (deg)", "pose"], &rows)?;
        let dropped = reg.dropped();
        if dropped.is_empty() {
            doc.html
                .push_str("<p>Every overlapping pair was used in the global solve.</p>\n");
        } else {
            writeln!(
                doc.html,
                "<p>{} of {} pairs dropped from the pose graph (their ICP did not converge, \
                 or their residual after it stayed far above the other pairs', \
                 docs/design.md section 5.1):</p>",
                dropped.len(),
                r.pairs.len()
            )?;
            let rows: Vec<Vec<String>> = dropped
                .into_iter()
                .map(|(a, b, why)| vec![name(a), name(b), why])
                .collect();
            doc.table(&["range map", "range map", "why"], &rows)?;
        }
    }
    Ok(())
}

/// The registration as a reused plan recorded it (the plan's `registration`, `motion`
/// and `dropped` lines; the check's and the refinement's tables are those of the run
/// that made the plan).
pub(crate) fn recorded_registration_section(doc: &mut Doc, r: &PlanRegistration) -> Result<()> {
    doc.html.push_str("<h2>Registration</h2>\n");
    let moved = r
        .motions
        .iter()
        .filter(|m| **m != Motion::identity())
        .count();
    writeln!(
        doc.html,
        "<p>--align {}: the poses {} (recorded in the reused plan: {moved} range maps \
         moved, {} pairs dropped from the pose graph).</p>",
        r.mode.name(),
        if r.refined { "refined" } else { "kept" },
        r.dropped.len()
    )?;
    Ok(())
}
