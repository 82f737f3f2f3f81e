//! `rangefuse reconstruct` with the weights' parameters and the mesh clean-up: the
//! summary's lines, the report's section, the output, and the one-line refusals.

mod common;
use common::{assert_manifold, repo, run};

fn scan() -> String {
    repo()
        .join("data/bunny/bun000.ply")
        .to_str()
        .unwrap()
        .to_string()
}

#[test]
fn the_summary_prints_the_weight_parameters_used() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.ply");
    let o = out.to_str().unwrap();
    let s = scan();
    let base = [
        "reconstruct",
        &s,
        "-o",
        o,
        "--voxel",
        "0.001",
        "--align",
        "off",
    ];
    let (code, stdout, err) = run(&base);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("weights all: border auto, k 16, epsilon 2, border_threshold 0.5, coherence true, depth_jump 4, blend 8 spacings, floor 0.001, density area, density_h 2, confidence true\n"),
        "{stdout}"
    );
    // No clean-up line without clean-up.
    for step in ["trim:", "components:", "simplification:"] {
        assert!(!stdout.contains(step), "{stdout}");
    }
    let plain = rangefuse::io::ply::read_ply(&out).unwrap();
    let mut a = base.to_vec();
    a.extend([
        "--weights",
        "geodesic",
        "--border",
        "points",
        "--k",
        "12",
        "--epsilon",
        "1.5",
        "--border-threshold",
        "0.4",
        "--no-coherence",
        "--blend-world",
        "0.003",
        "--floor",
        "0.01",
        "--density",
        "paper",
        "--density-h",
        "3",
        "--no-confidence",
        "--depth-jump",
        "5",
    ]);
    let (code, stdout, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("weights geodesic: border points, k 12, epsilon 1.5, border_threshold 0.4, coherence false, depth_jump 5, blend_world 0.003, floor 0.01, density paper, density_h 3, confidence false\n"),
        "{stdout}"
    );
    // The parameters reach the weights: another surface.
    let other = rangefuse::io::ply::read_ply(&out).unwrap();
    assert_ne!(other.points, plain.points);
}

#[test]
fn the_clean_up_is_in_the_summary_the_report_and_the_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.ply");
    let report = dir.path().join("r.html");
    let s = scan();
    let (code, stdout, err) = run(&[
        "reconstruct",
        &s,
        "-o",
        out.to_str().unwrap(),
        "--voxel",
        "0.001",
        "--align",
        "off",
        "--trim",
        "5",
        "--min-component",
        "0.01",
        "--target-faces",
        "3000",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let line = |p: &str| {
        stdout
            .lines()
            .find(|l| l.starts_with(p))
            .unwrap_or_else(|| panic!("no {p} line:\n{stdout}"))
            .to_string()
    };
    let trim = line("trim: support below the 5 percentile (");
    assert!(trim.contains("triangles and"), "{trim}");
    let comp = line("components: ");
    assert!(
        comp.contains("with less than 0.01 of the largest's area"),
        "{comp}"
    );
    assert!(
        comp.ends_with("; 1 left") || comp.contains(" left"),
        "{comp}"
    );
    let simp = line("simplification: ");
    assert!(simp.contains("triangles (target 3,000) in "), "{simp}");
    assert!(err.contains("simplification"), "timing table: {err}");
    let r = assert_manifold(&out);
    let off = (r.faces as f64 - 3000.0).abs() / 3000.0;
    assert!(off <= 0.01, "{} triangles", r.faces);
    let mesh_line = line(&format!("{}: ", out.display()));
    assert!(
        mesh_line.contains(&format!("{} triangles", common_thousands(r.faces))),
        "{mesh_line}"
    );
    let html = std::fs::read_to_string(&report).unwrap();
    assert!(html.contains("<h3>Clean-up</h3>"), "no clean-up section");
    for l in [&trim, &comp, &simp] {
        let head: String = l.chars().take(20).collect();
        assert!(html.contains(&head), "{head}");
    }
    assert!(html.contains(
        "trim 5 (percentile), min component 0.01 (of the largest&#39;s area), target faces 3000"
    ));
}

fn common_thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

#[test]
fn bad_clean_up_and_weight_options_are_one_line() {
    let s = scan();
    for (extra, want) in [
        (
            vec!["--trim", "5", "--min-quality", "0.1"],
            "error: --trim cannot be used with --min-quality",
        ),
        (
            vec!["--trim", "100"],
            "error: parameter trim = 100: must be a percentile, at least 0 and below 100",
        ),
        (
            vec!["--min-component", "1.5"],
            "error: parameter min_component = 1.5: must be a fraction of the largest piece's area, between 0 and 1",
        ),
        (
            vec!["--target-faces", "0"],
            "error: parameter target_faces = 0: must be a whole number of triangles >= 1",
        ),
        (
            vec!["--blend", "4", "--blend-world", "0.002"],
            "error: --blend cannot be used with --blend-world",
        ),
        (vec!["--density-h", "3"], "error: --density-h needs --density paper"),
        (
            vec!["--border", "topology", "--border-threshold", "0.3"],
            "error: --border-threshold cannot be used with --border topology",
        ),
        (vec!["--k", "0"], "error: parameter k = 0: must be between 1 and 256"),
    ] {
        let mut a = vec!["reconstruct", &s, "-o", "unused.ply"];
        a.extend(extra.iter().copied());
        let (code, stdout, err) = run(&a);
        assert_eq!(code, 1, "{extra:?}: {err}");
        assert!(stdout.is_empty(), "{stdout}");
        assert_eq!(err.trim_end(), want, "{extra:?}");
    }
}

/// The percentile trim runs in the tiled path's merge and gives the in-core mesh (the
/// same vertices in the same order, the same triangles) and the same summary line;
/// the other clean-up steps are refused in one line each, saying why.
#[test]
fn the_tiled_path_trims_and_refuses_the_rest_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let (out, work) = (path("m.ply"), path("w"));
    let s = scan();
    let base = ["reconstruct", &s, "--voxel", "0.001", "--trim", "5", "-q"];
    let incore = path("incore.ply");
    let mut a = base.to_vec();
    a.extend(["-o", &incore, "--align", "off"]);
    let (code, incore_out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    let tiled = path("tiled.ply");
    let mut a = base.to_vec();
    a.extend(["-o", &tiled, "--memory-limit", "64MB", "--tile-bricks", "4"]);
    let (code, tiled_out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    let line = |o: &str| {
        o.lines()
            .find(|l| l.starts_with("trim: "))
            .map(str::to_string)
    };
    assert!(line(&incore_out).is_some(), "{incore_out}");
    assert_eq!(line(&tiled_out), line(&incore_out), "{tiled_out}");
    let (a, b) = (
        rangefuse::io::ply::read_ply(std::path::Path::new(&incore)).unwrap(),
        rangefuse::io::ply::read_ply(std::path::Path::new(&tiled)).unwrap(),
    );
    assert_eq!(a.points, b.points);
    assert_eq!(a.normals, b.normals);
    assert_eq!(a.attributes, b.attributes);
    let sorted = |f: &[[u32; 3]]| {
        let mut f: Vec<[u32; 3]> = f
            .iter()
            .map(|t| {
                let k = (0..3).min_by_key(|&k| t[k]).unwrap();
                [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
            })
            .collect();
        f.sort_unstable();
        f
    };
    assert_eq!(sorted(&a.faces), sorted(&b.faces));
    assert_manifold(std::path::Path::new(&tiled));
    for (flag, says) in [
        (["--min-component", "0.01"], "--min-component is not available in the tiled path: its pieces cross tiles"),
        (["--target-faces", "100"], "--target-faces is not available in the tiled path: the simplification orders its collapses over the whole mesh"),
    ] {
        let (code, _, err) = run(&[
            "reconstruct",
            &s,
            "-o",
            &out,
            "--memory-limit",
            "300MB",
            flag[0],
            flag[1],
        ]);
        assert_eq!(code, 1, "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with(&format!("error: {says}"))
                && err.trim_end().ends_with("reconstruct in core (without --memory-limit) to use it"),
            "{err}"
        );
        assert!(!std::path::Path::new(&out).exists());
        let (code, _, err) = run(&["plan", &s, "-w", &work, flag[0], flag[1]]);
        assert_eq!(code, 1, "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(says), "{err}");
    }
    // The weights' parameters are the tiled path's too.
    let (code, stdout, err) = run(&[
        "reconstruct",
        &s,
        "-o",
        &out,
        "--memory-limit",
        "300MB",
        "--voxel",
        "0.001",
        "--blend",
        "6",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("triangles"), "{stdout}");
}
