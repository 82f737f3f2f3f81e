//! An option that has no effect with the others given is an error naming both: one
//! line on stderr, exit code 1, before any input is read (the inputs here do not
//! exist).

mod common;

use common::run;

/// Runs `args` and checks the refusal: exit 1, one line, naming `option` and `other`.
fn refused(args: &[&str], option: &str, other: &str) {
    let (code, out, err) = run(args);
    assert_eq!(code, 1, "{args:?}: {err}");
    assert!(out.is_empty(), "{args:?}: {out}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    let line = err.trim_end();
    assert!(
        line.contains(option) && line.contains(other),
        "{args:?}: {line}"
    );
}

fn reconstruct(extra: &[&'static str]) -> Vec<&'static str> {
    let mut a = vec!["reconstruct", "missing.ply", "-o", "never.ply"];
    a.extend_from_slice(extra);
    a
}

#[test]
fn align_options_cannot_be_used_with_align_off() {
    for (flag, value) in [
        ("--align-rounds", "2"),
        ("--align-samples", "100"),
        ("--max-motion", "3"),
        ("--align-max-distance", "3"),
        ("--min-overlap", "0.1"),
        ("--align-min-weight", "0.2"),
        ("--fixed", "1"),
        ("--align-seed", "3"),
    ] {
        let args = reconstruct(&["--align", "off", flag, value]);
        let (_, _, err) = run(&args);
        assert_eq!(
            err.trim_end(),
            format!("error: {flag} cannot be used with --align off")
        );
        refused(&args, flag, "--align off");
        // With the default (auto) and with on they serve the registration.
        for mode in [&[][..], &["--align", "on"][..]] {
            let mut a = reconstruct(mode);
            a.extend_from_slice(&[flag, value]);
            let (code, _, err) = run(&a);
            assert_eq!(code, 1, "{err}");
            assert!(err.contains("missing.ply"), "{a:?}: {err}");
        }
    }
}

#[test]
fn misalignment_and_adaptive_options_need_adaptive() {
    for (flag, value) in [
        ("--misalign-fraction", "0.2"),
        ("--misalign-seed", "2"),
        ("--misalign-neighbors", "16"),
        ("--misalign-iterations", "2"),
        ("--kappa", "4"),
        ("--max-support", "3"),
    ] {
        let (_, _, err) = run(&reconstruct(&[flag, value]));
        assert_eq!(err.trim_end(), format!("error: {flag} needs --adaptive"));
        refused(&reconstruct(&[flag, value]), flag, "--adaptive");
    }
}

#[test]
fn robust_options_need_rimls() {
    for (flag, value) in [
        ("--sigma-r", "0.4"),
        ("--sigma-n", "0.5"),
        ("--rimls-iterations", "2"),
    ] {
        refused(&reconstruct(&[flag, value]), flag, "--operator rimls");
        refused(
            &reconstruct(&["--operator", "imls", flag, value]),
            flag,
            "--operator rimls",
        );
    }
    // The plan step of the tiled path maps its flags through the same rules.
    refused(
        &["plan", "missing.ply", "-w", "never", "--sigma-r", "0.4"],
        "--sigma-r",
        "--operator rimls",
    );
}

#[test]
fn feature_angle_needs_emc() {
    refused(
        &reconstruct(&["--feature-angle", "40"]),
        "--feature-angle",
        "--extractor emc",
    );
}

#[test]
fn voxel_cannot_be_used_with_resolution() {
    let (_, _, err) = run(&reconstruct(&["--voxel", "0.01", "--resolution", "100"]));
    assert_eq!(
        err.trim_end(),
        "error: --voxel cannot be used with --resolution"
    );
    refused(
        &reconstruct(&["--voxel", "0.01", "--resolution", "100"]),
        "--voxel",
        "--resolution",
    );
}

fn weights(extra: &[&'static str]) -> Vec<&'static str> {
    let mut a = vec!["weights", "missing.ply", "-o", "never"];
    a.extend_from_slice(extra);
    a
}

#[test]
fn weights_misalignment_options_need_the_measure() {
    for (flag, value) in [
        ("--misalign-fraction", "0.2"),
        ("--misalign-seed", "2"),
        ("--misalign-neighbors", "16"),
        ("--misalign-iterations", "2"),
    ] {
        let args = weights(&["--no-misalignment", flag, value]);
        let (_, _, err) = run(&args);
        assert_eq!(
            err.trim_end(),
            format!("error: {flag} cannot be used with --no-misalignment")
        );
        refused(&args, flag, "--no-misalignment");
    }
}

#[test]
fn density_h_needs_the_paper_density() {
    refused(
        &weights(&["--density-h", "3"]),
        "--density-h",
        "--density paper",
    );
    refused(
        &weights(&["--density", "area", "--density-h", "3"]),
        "--density-h",
        "--density paper",
    );
}

#[test]
fn border_threshold_needs_point_borders() {
    refused(
        &weights(&["--border", "topology", "--border-threshold", "0.4"]),
        "--border-threshold",
        "--border topology",
    );
}

#[test]
fn render_range_and_ramp_need_an_attribute() {
    for extra in [["--range", "0,1"], ["--ramp", "grey"]] {
        let mut args = vec!["render", "missing.ply", "-o", "never.png"];
        args.extend_from_slice(&extra);
        let (_, _, err) = run(&args);
        assert_eq!(
            err.trim_end(),
            format!("error: {} needs --attribute", extra[0])
        );
        refused(&args, extra[0], "--attribute");
    }
}

/// The options that do have an effect pass the rules (and fail later, on the missing
/// input).
#[test]
fn options_with_their_partners_pass_the_rules() {
    for extra in [
        vec!["--align", "--align-rounds", "2", "--fixed", "0"],
        vec!["--adaptive", "--kappa", "4", "--misalign-seed", "2"],
        vec!["--operator", "rimls", "--sigma-r", "0.4"],
        vec!["--extractor", "emc", "--feature-angle", "40"],
    ] {
        let (code, _, err) = run(&reconstruct(&extra));
        assert_eq!(code, 1, "{err}");
        assert!(err.contains("missing.ply"), "{extra:?}: {err}");
    }
}
