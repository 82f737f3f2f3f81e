//! The `rangefuse` command line, driven through `run_with`.

mod common;
use common::{repo, run};

#[test]
fn info_on_the_demo_lists_ten_scans_and_the_union() {
    let conf = repo().join("data/bunny/bun.conf");
    let (code, out, err) = run(&["info", conf.to_str().unwrap(), "--threads", "2"]);
    assert_eq!(code, 0, "{err}");
    for name in [
        "bun000", "bun045", "bun090", "bun180", "bun270", "bun315", "chin", "ear_back", "top2",
        "top3",
    ] {
        assert!(
            out.contains(&format!("{name}  (")),
            "{name} missing:\n{out}"
        );
    }
    assert_eq!(out.matches("grid        512 x 400").count(), 10);
    assert!(
        out.contains("samples     40,256"),
        "bun000 has 40,256 samples"
    );
    assert!(
        out.contains("union\n  range maps  10\n  samples     362,272\n"),
        "{out}"
    );
    assert!(out.contains("  bounds      min -0.1"), "{out}");
    assert!(out.contains("normals     none in file (estimated from grid)"));
    assert!(
        err.contains("stage") && err.contains("load"),
        "timing table on stderr: {err}"
    );
    // Spacing of the bunny scans is about half a millimetre.
    let sp: f64 = out
        .lines()
        .find(|l| l.contains("(median over range maps)"))
        .and_then(|l| l.split_whitespace().nth(1))
        .unwrap()
        .parse()
        .unwrap();
    assert!(sp > 0.0003 && sp < 0.0008, "{sp}");
}

#[test]
fn quiet_prints_no_timings_and_bare_ply_works() {
    let ply = repo().join("data/bunny/bun000.ply");
    let (code, out, err) = run(&["--quiet", "info", ply.to_str().unwrap(), "--no-spacing"]);
    assert_eq!(code, 0);
    assert!(err.is_empty(), "{err}");
    assert!(out.contains("transform   identity"));
    assert!(out.contains("spacing     -"));
}

#[test]
fn bad_input_is_one_line_and_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.ply");
    std::fs::write(&bad, "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n").unwrap();
    let (code, out, err) = run(&["info", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(out.is_empty());
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: ") && err.contains("bad.ply"),
        "{err}"
    );
    let (code, _, err) = run(&["info", dir.path().join("missing.conf").to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("missing.conf: cannot read"), "{err}");
    // The system's reason once, not repeated by the cause chain.
    assert_eq!(err.matches("os error 2").count(), 1, "{err}");
}

#[test]
fn an_output_that_cannot_be_written_fails_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("no/such/folder/m.ply");
    let demo = common::repo().join("data/bunny/bun.conf");
    for extra in [&[][..], &["--memory-limit", "300MB"][..]] {
        let mut a = vec![
            "reconstruct",
            demo.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        let (code, stdout, err) = run(&a);
        assert_eq!(code, 1, "{err}");
        // Nothing was loaded or computed: no registration line, no mesh line.
        assert!(stdout.is_empty(), "{stdout}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains("m.ply: cannot write: no folder") && !err.contains(".partial"),
            "{err}"
        );
    }
    let report = dir.path().join("missing/r.html");
    let ok = dir.path().join("m.ply");
    let (code, _, err) = run(&[
        "reconstruct",
        demo.to_str().unwrap(),
        "-o",
        ok.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("r.html: cannot write: no folder"), "{err}");
    assert!(!ok.exists());
    // Folders that cannot be made (a file stands where a folder would go), and the
    // distance map, before any input is read (the inputs here do not even exist).
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let under = |name: &str| file.join(name).to_str().unwrap().to_string();
    let (w, wd, d) = (under("w"), under("wd"), under("d.ply"));
    for (args, msg) in [
        (
            vec!["weights", "missing.conf", "-o", &w],
            "w: cannot create the output folder",
        ),
        (
            vec![
                "reconstruct",
                "missing.conf",
                "-o",
                ok.to_str().unwrap(),
                "--memory-limit",
                "300MB",
                "--work-dir",
                &wd,
            ],
            "wd: cannot create the work folder",
        ),
        (
            vec!["compare", "missing.ply", "missing.ply", "--distances", &d],
            "d.ply: cannot write",
        ),
    ] {
        let (code, _, err) = run(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains(msg) && !err.contains("missing"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn usage_errors_exit_2() {
    let (code, _, err) = run(&["info"]);
    assert_eq!(code, 2);
    assert!(err.contains("required"), "{err}");
    let (code, _, _) = run(&["frobnicate"]);
    assert_eq!(code, 2);
    let (code, _, _) = run(&["--threads", "x", "info", "a.ply"]);
    assert_eq!(code, 2);
    let (code, out, _) = run(&["--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("info"));
}

#[test]
fn weights_writes_one_ply_per_range_map_with_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("w");
    let a = repo().join("data/bunny/bun000.ply");
    let b = repo().join("data/bunny/top2.ply");
    let (code, out, err) = run(&[
        "weights",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
        "--color",
        "sampling",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("range map"), "{out}");
    assert!(out.contains("graph s") && out.contains("geodesic s") && out.contains("sampling s"));
    assert!(out.contains("bun000               40,256"), "{out}");
    assert!(out.contains("sum                  78,554"), "{out}");
    let mut names: Vec<String> = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["bun000.ply", "top2.ply"]);
    let d = rangefuse::io::ply::read_ply(&out_dir.join("bun000.ply")).unwrap();
    assert_eq!(d.points.len(), 40_256);
    // The misalignment measure is written per sample and summarised.
    let bytes = std::fs::read(out_dir.join("bun000.ply")).unwrap();
    let head = String::from_utf8_lossy(&bytes[..2048]);
    let header = &head[..head.find("end_header").unwrap()];
    assert!(
        header.contains("property float weight\nproperty float misalignment\n"),
        "{header}"
    );
    assert!(out.contains("misalignment (world units): median"), "{out}");
    // Points-only flag, negative numbers refused with one line and nothing written.
    let bad = dir.path().join("bad");
    let (code, _, err) = run(&[
        "weights",
        a.to_str().unwrap(),
        "-o",
        bad.to_str().unwrap(),
        "--blend",
        "-2",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("parameter blend = -2: must be a finite number >= 0"),
        "{err}"
    );
    assert!(!bad.exists());
    let (code, _, _) = run(&[
        "weights",
        a.to_str().unwrap(),
        "-o",
        bad.to_str().unwrap(),
        "--border",
        "edges",
    ]);
    assert_eq!(code, 2);
}

#[test]
fn reconstruct_writes_a_mesh_with_normals_and_quality() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.ply");
    let a = repo().join("data/bunny/bun000.ply");
    let (code, stdout, err) = run(&[
        "reconstruct",
        a.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--voxel",
        "0.001",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("triangles from 40,256 samples of 1 range maps"),
        "{stdout}"
    );
    for stage in [
        "load",
        "normals",
        "weights",
        "grid",
        "field",
        "extraction",
        "write",
        "total",
    ] {
        assert!(err.contains(stage), "stage {stage} missing: {err}");
    }
    assert!(err.contains("peak memory"), "{err}");
    let d = rangefuse::io::ply::read_ply(&out).unwrap();
    assert!(d.faces.len() > 5_000, "{}", d.faces.len());
    assert!(d.normals.is_some());
    assert_eq!(d.attributes[0].0, "quality");
    common::assert_manifold(&out);
    // Trimming by quality keeps fewer triangles.
    let trimmed = dir.path().join("t.ply");
    let (code, _, _) = run(&[
        "reconstruct",
        a.to_str().unwrap(),
        "-o",
        trimmed.to_str().unwrap(),
        "--voxel",
        "0.001",
        "--min-quality",
        "3",
        "-q",
    ]);
    assert_eq!(code, 0);
    assert!(rangefuse::io::ply::read_ply(&trimmed).unwrap().faces.len() < d.faces.len());
    common::assert_manifold(&trimmed);
    // A voxel far too small is refused with a suggestion, before any work, and nothing is written.
    let tiny = dir.path().join("tiny.ply");
    let (code, _, err) = run(&[
        "reconstruct",
        a.to_str().unwrap(),
        "-o",
        tiny.to_str().unwrap(),
        "--voxel",
        "1e-7",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("use a voxel of at least"), "{err}");
    assert!(!tiny.exists());
    let (code, _, err) = run(&[
        "reconstruct",
        a.to_str().unwrap(),
        "-o",
        tiny.to_str().unwrap(),
        "--smoothing",
        "-1",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("parameter smoothing = -1"), "{err}");
}

#[test]
fn perturb_writes_poses_that_load_where_the_library_puts_them() {
    use rangefuse::scan::{perturb, Perturbation};
    let dir = tempfile::tempdir().unwrap();
    let conf = repo().join("data/bunny/bun.conf");
    for name in ["p.aln", "p.conf"] {
        let out = dir.path().join(name);
        let (code, stdout, err) = run(&[
            "perturb",
            conf.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--rotation",
            "0.2",
            "--translation",
            "0.0003",
            "--seed",
            "4",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(stdout.contains("10 poses written"), "{stdout}");
        let opts = rangefuse::LoadOptions::default();
        let moved =
            rangefuse::load(std::slice::from_ref(&out), &opts, &rangefuse::NoProgress).unwrap();
        let mut want =
            rangefuse::load(std::slice::from_ref(&conf), &opts, &rangefuse::NoProgress).unwrap();
        perturb(
            &mut want,
            &Perturbation {
                rotation_deg: 0.2,
                translation: 0.0003,
                seed: 4,
            },
        );
        assert_eq!(moved.num_samples(), want.num_samples());
        let mut worst = 0.0f64;
        for (a, b) in moved.range_maps.iter().zip(&want.range_maps) {
            for (p, q) in a.points.iter().zip(&b.points) {
                let (wp, wq) = (moved.to_world(*p), want.to_world(*q));
                worst = worst.max((0..3).map(|k| (wp[k] - wq[k]).abs()).fold(0.0, f64::max));
            }
        }
        println!("{name}: largest difference {worst:e}");
        assert!(worst < 1e-6, "{name}: {worst}");
    }
    // --keep-first: the first scan stays at its registered pose, the others move.
    let kept = dir.path().join("k.conf");
    let (code, stdout, err) = run(&[
        "perturb",
        conf.to_str().unwrap(),
        "-o",
        kept.to_str().unwrap(),
        "--rotation",
        "0.2",
        "--translation",
        "0.0003",
        "--seed",
        "4",
        "--keep-first",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.starts_with("bun000           kept where it is"),
        "{stdout}"
    );
    let opts = rangefuse::LoadOptions::default();
    let k = rangefuse::load(std::slice::from_ref(&kept), &opts, &rangefuse::NoProgress).unwrap();
    let orig = rangefuse::load(std::slice::from_ref(&conf), &opts, &rangefuse::NoProgress).unwrap();
    let moved = rangefuse::load(
        std::slice::from_ref(&dir.path().join("p.conf")),
        &opts,
        &rangefuse::NoProgress,
    )
    .unwrap();
    let diff = |a: &rangefuse::Transform, b: &rangefuse::Transform| {
        a.m.iter()
            .flatten()
            .zip(b.m.iter().flatten())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    assert!(diff(&k.range_maps[0].transform, &orig.range_maps[0].transform) < 1e-9);
    for i in 1..10 {
        assert!(diff(&k.range_maps[i].transform, &moved.range_maps[i].transform) < 1e-9);
    }
    // Bad output name, bad angle: one line, exit 1, nothing written.
    let bad = dir.path().join("p.txt");
    let (code, _, err) = run(&[
        "perturb",
        conf.to_str().unwrap(),
        "-o",
        bad.to_str().unwrap(),
        "--rotation",
        "0.2",
        "--translation",
        "0.001",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("must end in .aln or .conf") && err.lines().count() == 1,
        "{err}"
    );
    let bad = dir.path().join("q.aln");
    let (code, _, err) = run(&[
        "perturb",
        conf.to_str().unwrap(),
        "-o",
        bad.to_str().unwrap(),
        "--rotation",
        "400",
        "--translation",
        "0.001",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("rotation 400 degrees"), "{err}");
    assert!(!bad.exists());
}

#[test]
fn reconstruct_adaptive_reports_the_widened_samples() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.ply");
    let a = repo().join("data/bunny/bun000.ply");
    let b = repo().join("data/bunny/bun045.ply");
    let (code, stdout, err) = run(&[
        "reconstruct",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--voxel",
        "0.001",
        "--adaptive",
        "--kappa",
        "4",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("adaptive support:"), "{stdout}");
    assert!(err.contains("misalignment"), "{err}");
    let d = rangefuse::io::ply::read_ply(&out).unwrap();
    assert!(d.faces.len() > 5_000);
    let (code, _, err) = run(&[
        "reconstruct",
        a.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--adaptive",
        "--kappa",
        "-1",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("parameter kappa = -1"), "{err}");
    // --kappa without --adaptive has no effect: an error naming both.
    let (code, _, err) = run(&[
        "reconstruct",
        a.to_str().unwrap(),
        "-o",
        "x.ply",
        "--kappa",
        "4",
    ]);
    assert_eq!(code, 1);
    assert_eq!(err.trim_end(), "error: --kappa needs --adaptive");
}

/// Issue 9, point 4: the same bytes for 1, 2 and 4 threads and across runs, for the
/// mesh and for the weights.
#[test]
fn outputs_are_byte_identical_for_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let a = repo().join("data/bunny/bun000.ply");
    let b = repo().join("data/bunny/bun045.ply");
    let mut meshes = Vec::new();
    let mut weights = Vec::new();
    for (run_no, threads) in ["1", "2", "4", "2"].iter().enumerate() {
        let out = dir.path().join(format!("m{run_no}.ply"));
        let (code, _, err) = run(&[
            "reconstruct",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--voxel",
            "0.0015",
            "--adaptive",
            "--threads",
            threads,
            "-q",
        ]);
        assert_eq!(code, 0, "{err}");
        common::assert_manifold(&out);
        meshes.push(std::fs::read(&out).unwrap());
        let wdir = dir.path().join(format!("w{run_no}"));
        let (code, _, err) = run(&[
            "weights",
            a.to_str().unwrap(),
            "-o",
            wdir.to_str().unwrap(),
            "--threads",
            threads,
            "-q",
        ]);
        assert_eq!(code, 0, "{err}");
        weights.push(std::fs::read(wdir.join("bun000.ply")).unwrap());
    }
    assert!(meshes[0].len() > 10_000);
    for k in 1..meshes.len() {
        assert!(meshes[k] == meshes[0], "mesh of run {k} differs");
        assert!(weights[k] == weights[0], "weights of run {k} differ");
    }
}

/// Issue 9, point 5: a run killed by SIGTERM or SIGINT exits non-zero with one line
/// and leaves neither the output nor a temporary.
#[cfg(unix)]
#[test]
fn a_killed_run_leaves_no_output_and_no_temporary() {
    use std::process::{Command, Stdio};
    let conf = repo().join("data/bunny/bun.conf");
    for signal in ["TERM", "INT"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("m.ply");
        let child = Command::new(env!("CARGO_BIN_EXE_rangefuse"))
            .args([
                "reconstruct",
                conf.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "-q",
            ])
            .stderr(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        // Mid-way: loading and weights are done, the field is being evaluated.
        std::thread::sleep(std::time::Duration::from_millis(1500));
        let killed = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let res = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&res.stderr);
        assert_eq!(res.status.code(), Some(130), "SIG{signal}: {err}");
        assert!(err.contains("error: interrupted"), "{err}");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert!(left.is_empty(), "SIG{signal}: left {left:?}");
    }
}

/// Writes the icosphere of `levels` and `radius` as OBJ text.
fn sphere_obj(path: &std::path::Path, levels: usize, radius: f64) {
    let m = rangefuse::shapes::icosphere(levels, radius);
    let mut s = String::from("# icosphere\n");
    for v in &m.vertices {
        s.push_str(&format!("v {} {} {}\n", v[0], v[1], v[2]));
    }
    for f in &m.faces {
        s.push_str(&format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn simulate_writes_a_campaign_that_compare_scores() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("ball.obj");
    sphere_obj(&mesh, 4, 0.05);
    let out = dir.path().join("scan");
    let (code, stdout, err) = run(&[
        "simulate",
        mesh.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--views",
        "4",
        "--width",
        "64",
        "--height",
        "48",
        "--layout",
        "turntable",
        "--top",
        "1",
        "--up",
        "z",
        "--seed",
        "3",
        "--outliers",
        "0.01",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.starts_with("view "), "{stdout}");
    assert_eq!(stdout.matches("64x48").count(), 4, "{stdout}");
    assert!(
        stdout.contains("4 views,") && stdout.contains("seed 3"),
        "{stdout}"
    );
    for stage in ["read mesh", "scan", "write", "total"] {
        assert!(err.contains(stage), "{err}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("simulation.json")).unwrap())
            .unwrap();
    assert_eq!(json["views"].as_array().unwrap().len(), 4);
    assert_eq!(json["parameters"]["layout"]["kind"], "turntable");
    assert_eq!(json["parameters"]["layout"]["top"], 1);
    assert_eq!(json["parameters"]["up"], serde_json::json!([0.0, 0.0, 1.0]));
    assert_eq!(json["parameters"]["outliers"], 0.01);
    assert!(json["mesh"]["path"].as_str().unwrap().ends_with("ball.obj"));
    // The campaign loads like real scans, and the truth compares with itself to zero.
    let (code, info, err) = run(&[
        "info",
        out.join("scans.conf").to_str().unwrap(),
        "--no-spacing",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(info.matches("grid        64 x 48").count(), 4, "{info}");
    let truth = out.join("truth.ply");
    let (code, stdout, err) = run(&[
        "compare",
        truth.to_str().unwrap(),
        mesh.to_str().unwrap(),
        "--samples",
        "2000",
        "--json",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(j["chamfer"].as_f64().unwrap() < 1e-9);
    assert_eq!(j["fscore"]["fscore"], 1.0);
    assert_eq!(j["topology"]["euler_characteristic"], 2);
    assert_eq!(j["topology"]["boundary_loops"], 0);
    assert_eq!(
        (j["accuracy"]["count"].as_u64(), j["vertices"].as_bool()),
        (Some(2000), Some(false))
    );
    // `--vertices` measures from the vertices too; the last of the two flags wins.
    for (flags, count) in [
        (&["--vertices"][..], 2562 + 2000),
        (&["--vertices", "--no-vertices"][..], 2000),
        (&["--no-vertices", "--vertices"][..], 2562 + 2000),
    ] {
        let mut a = vec![
            "compare",
            truth.to_str().unwrap(),
            mesh.to_str().unwrap(),
            "--samples",
            "2000",
            "--json",
            "-q",
        ];
        a.extend_from_slice(flags);
        let (code, stdout, err) = run(&a);
        assert_eq!(code, 0, "{err}");
        let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        assert_eq!(j["accuracy"]["count"].as_u64(), Some(count), "{flags:?}");
        assert_eq!(j["vertices"].as_bool(), Some(count != 2000), "{flags:?}");
    }
    // The table: a reconstruction-like mesh (the truth reduced to its upper half).
    let half = dir.path().join("half.off");
    let m = rangefuse::shapes::icosphere(4, 0.05);
    let faces: Vec<_> = m
        .faces
        .iter()
        .filter(|f| f.iter().all(|&i| m.vertices[i as usize][2] > -1e-9))
        .collect();
    let mut s = format!("OFF\n{} {} 0\n", m.vertices.len(), faces.len());
    for v in &m.vertices {
        s.push_str(&format!("{} {} {}\n", v[0], v[1], v[2]));
    }
    for f in &faces {
        s.push_str(&format!("3 {} {} {}\n", f[0], f[1], f[2]));
    }
    std::fs::write(&half, s).unwrap();
    let (code, stdout, err) = run(&[
        "compare",
        half.to_str().unwrap(),
        truth.to_str().unwrap(),
        "--threshold",
        "0.001",
    ]);
    assert_eq!(code, 0, "{err}");
    for row in [
        "mean",
        "median",
        "p95",
        "max",
        "chamfer",
        "hausdorff",
        "normal consistency",
        "F-score at 1.000000e-3",
        "1 boundary loops",
        "Euler characteristic 1",
    ] {
        assert!(stdout.contains(row), "{row} missing:\n{stdout}");
    }
    assert!(err.contains("compare"), "{err}");
}

#[test]
fn compare_writes_a_distance_map_of_the_mesh() {
    // Two concentric icospheres, radii 0.06 and 0.05: every vertex of the outer one is
    // 0.01 from the inner one, up to the inner one's facets (sag under 4e-5 here).
    let dir = tempfile::tempdir().unwrap();
    let (outer, inner) = (dir.path().join("outer.obj"), dir.path().join("inner.obj"));
    sphere_obj(&outer, 4, 0.06);
    sphere_obj(&inner, 4, 0.05);
    let map = dir.path().join("map.ply");
    let (code, _, err) = run(&[
        "compare",
        outer.to_str().unwrap(),
        inner.to_str().unwrap(),
        "--samples",
        "1000",
        "--distances",
        map.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let ply = rangefuse::io::ply::read_ply_with(&map, &["distance"]).unwrap();
    let m = rangefuse::shapes::icosphere(4, 0.06);
    assert_eq!(
        (ply.points.len(), ply.faces.len()),
        (m.vertices.len(), m.faces.len())
    );
    let d = &ply
        .attributes
        .iter()
        .find(|(n, _)| n == "distance")
        .unwrap()
        .1;
    assert_eq!(d.len(), m.vertices.len());
    let worst = d.iter().map(|x| (x - 0.01).abs()).fold(0.0f32, f32::max);
    assert!(worst < 4e-5, "worst deviation from 0.01: {worst}");
    // An unwritable map is one error line, exit 1, and no file.
    let bad = dir.path().join("missing/map.ply");
    let (code, _, err) = run(&[
        "compare",
        outer.to_str().unwrap(),
        inner.to_str().unwrap(),
        "--distances",
        bad.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code, 1);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("missing"), "{err}");
    assert!(!bad.exists());
}

#[test]
fn simulate_and_compare_refuse_bad_input_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.off");
    std::fs::write(&bad, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1\n3 0 1 2\n").unwrap();
    let good = dir.path().join("ball.obj");
    sphere_obj(&good, 2, 1.0);
    let out = dir.path().join("o");
    let views = dir.path().join("views.txt");
    std::fs::write(&views, "0 0 5\n0 0 five\n").unwrap();
    let (stl, none) = (dir.path().join("m.stl"), dir.path().join("none.ply"));
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "simulate",
                bad.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
            ],
            "bad.off: line 5: vertex 2: expected 3 coordinates, found 2",
        ),
        (
            vec![
                "simulate",
                good.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--noise",
                "-1",
            ],
            "parameter noise = -1: must be a finite number >= 0",
        ),
        (
            vec![
                "simulate",
                good.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--up",
                "w",
            ],
            "parameter up = w",
        ),
        (
            vec![
                "simulate",
                good.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--elevation",
                "10",
            ],
            "need --layout turntable",
        ),
        (
            vec![
                "simulate",
                good.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--viewpoints",
                views.to_str().unwrap(),
            ],
            "views.txt: line 2: 'five' is not a finite number",
        ),
        (
            vec![
                "simulate",
                stl.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
            ],
            "m.stl: unsupported mesh (expected .ply, .off or .obj)",
        ),
        (
            vec!["compare", good.to_str().unwrap(), none.to_str().unwrap()],
            "none.ply: cannot read",
        ),
        (
            vec!["compare", good.to_str().unwrap(), bad.to_str().unwrap()],
            "bad.off: line 5",
        ),
        (
            vec![
                "compare",
                good.to_str().unwrap(),
                good.to_str().unwrap(),
                "--threshold",
                "-0.5",
            ],
            "parameter threshold = -0.5",
        ),
    ];
    for (args, want) in cases {
        let (code, stdout, err) = run(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(stdout.is_empty(), "{stdout}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with("error: ") && err.contains(want),
            "{args:?}: {err}"
        );
    }
    assert!(!out.exists(), "nothing is written for bad input");
    let (code, _, _) = run(&["simulate", good.to_str().unwrap()]);
    assert_eq!(code, 2, "-o is required");
}

/// Issue 9, point 2: sizes that are zero, negative, NaN or absurd are one-line errors
/// before any work, never a crash or a huge allocation.
#[test]
fn absurd_sizes_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.ply");
    let a = repo().join("data/bunny/bun000.ply");
    for (flag, value, want) in [
        ("--resolution", "10000000", "resolution"),
        ("--resolution", "0", "resolution"),
        ("--voxel", "0", "voxel"),
        ("--voxel", "-0.001", "voxel"),
        ("--voxel", "NaN", "voxel"),
        ("--voxel", "1e-9", "use a voxel of at least"),
        ("--smoothing", "inf", "smoothing"),
        ("--smoothing", "-1", "parameter smoothing = -1: must be"),
        (
            "--smoothing",
            "foo",
            "parameter smoothing = 'foo': expected a number or 'auto'",
        ),
        ("--smoothing", "Auto", "expected a number or 'auto'"),
        ("--support", "-1", "support"),
    ] {
        let (code, _, err) = run(&[
            "reconstruct",
            a.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            flag,
            value,
        ]);
        assert_eq!(code, 1, "{flag} {value}: {err}");
        let last = err.lines().last().unwrap_or("");
        assert!(
            last.starts_with("error: ") && last.contains(want),
            "{flag} {value}: {err}"
        );
        if flag == "--smoothing" {
            assert_eq!(err.lines().count(), 1, "{flag} {value}: {err}");
        }
        assert!(!out.exists());
    }
}

/// A write beyond the file-size limit (`ulimit -f`, EFBIG) is one line naming the
/// output, exit 1, and leaves neither the output nor its temporary (SIGXFSZ would
/// otherwise kill the process mid-write).
#[cfg(unix)]
#[test]
fn a_file_size_limit_is_one_line_and_leaves_nothing() {
    let bunny = common::repo().join("data/bunny");
    let b = |f: &str| bunny.join(f).to_string_lossy().into_owned();
    // (arguments after the command name, the output the error names)
    let cases: [(Vec<String>, &str); 3] = [
        (
            vec![
                "reconstruct".into(),
                b("bun.conf"),
                "-o".into(),
                "OUT/m.ply".into(),
                "--align".into(),
                "off".into(),
            ],
            "OUT/m.ply: cannot write: File too large",
        ),
        (
            // The tiled path in a temporary work folder: its first spool file is cut.
            [
                "reconstruct",
                &b("bun000.ply"),
                &b("bun045.ply"),
                "--voxel",
                "0.001",
            ]
            .into_iter()
            .chain([
                "--memory-limit",
                "64MB",
                "--tile-bricks",
                "4",
                "-o",
                "OUT/t.ply",
            ])
            .map(String::from)
            .collect(),
            "File too large",
        ),
        (
            vec![
                "weights".into(),
                b("bun000.ply"),
                "-o".into(),
                "OUT/w".into(),
            ],
            "OUT/w/bun000.ply: cannot write: File too large",
        ),
    ];
    for (args, says) in cases {
        let dir = tempfile::tempdir().unwrap();
        let (out, tmp) = (dir.path().join("out"), dir.path().join("tmp"));
        std::fs::create_dir_all(&out).unwrap();
        std::fs::create_dir_all(&tmp).unwrap();
        let o = out.to_string_lossy().into_owned();
        let args: Vec<String> = args.iter().map(|a| a.replace("OUT", &o)).collect();
        let script = format!(
            "ulimit -f 200; exec '{}' {} -q",
            env!("CARGO_BIN_EXE_rangefuse"),
            args.iter()
                .map(|a| format!("'{a}'"))
                .collect::<Vec<_>>()
                .join(" ")
        );
        let r = std::process::Command::new("sh")
            .args(["-c", &script])
            .env("TMPDIR", &tmp)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        let says = says.replace("OUT", &o);
        assert!(
            err.contains(&says) && !err.contains(".partial"),
            "{says} not in {err}"
        );
        // Nothing in the output folder but the (empty) folder a weights run was given,
        // nothing in $TMPDIR.
        let left: Vec<_> = walk(&out);
        assert!(left.is_empty(), "{args:?}: left {left:?}");
        let work: Vec<_> = std::fs::read_dir(&tmp).unwrap().collect();
        assert!(work.is_empty(), "{args:?}: left in TMPDIR {work:?}");
    }
}

/// The files under `dir`, at any depth.
fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            files.extend(walk(&p));
        } else {
            files.push(p);
        }
    }
    files
}
