//! `rangefuse align` and `rangefuse reconstruct --align` on a small virtual campaign.

use std::path::Path;

mod common;
use common::{mesh_of, run};

/// A bumpy sphere as OBJ (no symmetry for the ICP to slide along).
fn bumpy_obj(path: &Path) {
    let m = rangefuse::shapes::bumpy_sphere(60, 120);
    let mut s = String::new();
    for v in &m.vertices {
        s.push_str(&format!("v {} {} {}\n", v[0], v[1], v[2]));
    }
    for f in &m.faces {
        s.push_str(&format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
    }
    std::fs::write(path, s).unwrap();
}

/// Simulates 6 views of 240 x 180 (about 7,000 samples each), each but the first
/// misaligned by 0.4 degrees and 0.01.
fn campaign(dir: &Path) -> std::path::PathBuf {
    let mesh = dir.join("bumpy.obj");
    bumpy_obj(&mesh);
    let out = dir.join("scan");
    let (code, _, err) = run(&[
        "simulate",
        mesh.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--views",
        "6",
        "--width",
        "240",
        "--height",
        "180",
        "--rotation",
        "0.4",
        "--translation",
        "0.01",
        "--noise",
        "0.0005",
        "--seed",
        "4",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    out
}

#[test]
fn align_writes_both_pose_files_and_lowers_the_residual() {
    let dir = tempfile::tempdir().unwrap();
    let scan = campaign(dir.path());
    let aln = scan.join("refined.aln");
    let (code, stdout, err) = run(&[
        "align",
        scan.join("scans.conf").to_str().unwrap(),
        "-o",
        aln.to_str().unwrap(),
        "--json",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let before = j["residual_before"]["median"].as_f64().unwrap();
    let after = j["residual_after"]["median"].as_f64().unwrap();
    assert!(after < 0.5 * before, "{before} -> {after}");
    assert!(!j["pairs"].as_array().unwrap().is_empty());
    assert_eq!(j["scans"].as_array().unwrap().len(), 6);
    assert_eq!(j["scans"][0]["held"], "the fixed range map");
    // Both files name the scans and load back to the same poses.
    let conf = scan.join("refined.conf");
    let opts = rangefuse::LoadOptions::default();
    let a = rangefuse::load(std::slice::from_ref(&aln), &opts, &rangefuse::NoProgress).unwrap();
    let c = rangefuse::load(std::slice::from_ref(&conf), &opts, &rangefuse::NoProgress).unwrap();
    for (x, y) in a.range_maps.iter().zip(&c.range_maps) {
        for (p, q) in x
            .transform
            .m
            .iter()
            .flatten()
            .zip(y.transform.m.iter().flatten())
        {
            assert!((p - q).abs() < 1e-9, "{p} vs {q}");
        }
    }
    // Realigning the refined poses finds them at rest.
    let again = scan.join("again.aln");
    let (code, stdout, err) = run(&[
        "align",
        aln.to_str().unwrap(),
        "-o",
        again.to_str().unwrap(),
        "--json",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let j2: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let b2 = j2["residual_before"]["median"].as_f64().unwrap();
    assert!((b2 - after).abs() < 0.05 * after, "{b2} vs {after}");
    // The table form names every pair and the files.
    let (code, stdout, err) = run(&[
        "align",
        scan.join("scans.conf").to_str().unwrap(),
        "-o",
        aln.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("median pair residual"), "{stdout}");
    assert!(stdout.contains("refined poses written to"), "{stdout}");
    assert!(stdout.contains("held: the fixed range map"), "{stdout}");
    assert!(err.contains("align"), "{err}");
}

#[test]
fn reconstruct_with_align_refines_then_merges() {
    let dir = tempfile::tempdir().unwrap();
    let scan = campaign(dir.path());
    let mesh = dir.path().join("m.ply");
    let poses = dir.path().join("poses.conf");
    let (code, stdout, err) = run(&[
        "reconstruct",
        scan.join("scans.conf").to_str().unwrap(),
        "-o",
        mesh.to_str().unwrap(),
        "--align",
        "--aligned-poses",
        poses.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("refined poses written to"), "{stdout}");
    assert!(err.contains("median pair residual"), "{err}");
    assert!(mesh.exists() && poses.exists() && dir.path().join("poses.aln").exists());
    // Closer to the truth than without the refinement.
    let plain = dir.path().join("plain.ply");
    let (code, _, err) = run(&[
        "reconstruct",
        scan.join("scans.conf").to_str().unwrap(),
        "-o",
        plain.to_str().unwrap(),
        "--align",
        "off",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let truth = scan.join("truth.ply");
    let chamfer = |m: &Path| {
        let (code, stdout, err) = run(&[
            "compare",
            m.to_str().unwrap(),
            truth.to_str().unwrap(),
            "--samples",
            "20000",
            "--json",
            "-q",
        ]);
        assert_eq!(code, 0, "{err}");
        let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        j["chamfer"].as_f64().unwrap()
    };
    // The default checks the registration, finds the pairs far apart beyond their
    // noise and refines: the mesh of --align.
    let auto = dir.path().join("auto.ply");
    let (code, stdout, err) = run(&[
        "reconstruct",
        scan.join("scans.conf").to_str().unwrap(),
        "-o",
        auto.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("registration: aligning each overlapping pair")
            && stdout.contains("refining the registration"),
        "{stdout}"
    );
    assert_eq!(std::fs::read(&auto).unwrap(), std::fs::read(&mesh).unwrap());
    // At the true poses it keeps them.
    let (code, stdout, err) = run(&[
        "reconstruct",
        scan.join("true_poses.conf").to_str().unwrap(),
        "-o",
        auto.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("the registration is kept"), "{stdout}");
    let (with, without) = (chamfer(&mesh), chamfer(&plain));
    println!(
        "virtual bumpy sphere, 6 views: Chamfer {without:.3e} with --align off, {with:.3e} with --align"
    );
    assert!(with < 0.7 * without, "{with} vs {without}");
}

#[test]
fn align_refuses_bad_input_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let scan = campaign(dir.path());
    let conf = scan.join("scans.conf");
    let (txt, aln) = (dir.path().join("x.txt"), dir.path().join("x.aln"));
    let (txt, aln) = (txt.to_str().unwrap(), aln.to_str().unwrap());
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["-o", txt], "the output must end in .aln or .conf"),
        (
            vec!["-o", aln, "--fixed", "99"],
            "fixed range map 99 does not exist",
        ),
        (
            vec!["-o", aln, "--align-rounds", "0"],
            "parameter rounds = 0",
        ),
        (
            vec!["-o", aln, "--max-motion", "-1"],
            "parameter max_motion = -1",
        ),
    ];
    for (extra, msg) in cases {
        let mut a = vec!["align", conf.to_str().unwrap()];
        a.extend(extra);
        let (code, stdout, err) = run(&a);
        assert_ne!(code, 0, "{a:?}");
        assert!(err.contains(msg), "{a:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(stdout.is_empty());
    }
    assert!(!Path::new(aln).exists() && !dir.path().join("x.conf").exists());
    // The tiled path registers, but writes no pose file.
    let out = dir.path().join("m.ply");
    let (code, _, err) = run(&[
        "reconstruct",
        conf.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--align",
        "--aligned-poses",
        aln,
        "--memory-limit",
        "1GB",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("--aligned-poses is not written by the tiled path (--memory-limit)"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists());
}

/// The line of `out` that starts with `prefix`.
fn line<'a>(out: &'a str, prefix: &str) -> &'a str {
    out.lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no line '{prefix}' in {out}"))
}

/// The tiled path registers as the in-core path does (issue 22): on the misaligned
/// campaign `auto` refines, and `--memory-limit` gives the in-core poses (the same
/// residuals printed) and the in-core mesh, bit for bit; so does `plan --align on`
/// with `tile` and `merge`. The plan records the decision and the refined motions,
/// and a rerun reuses it.
#[test]
fn the_tiled_path_registers_as_the_in_core_path() {
    let dir = tempfile::tempdir().unwrap();
    let scan = campaign(dir.path());
    let conf = scan.join("scans.conf");
    let conf = conf.to_str().unwrap();
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let grid = ["--resolution", "60", "--threads", "2", "-q"];
    let tiled = ["--memory-limit", "64MB", "--tile-bricks", "2"];

    let incore = path("incore.ply");
    let mut a = vec!["reconstruct", conf, "-o", &incore];
    a.extend(grid);
    let (code, inc, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert!(
        line(&inc, "registration: ").ends_with("refining the registration"),
        "{inc}"
    );
    let reference = mesh_of(Path::new(&incore));
    assert!(reference.1.len() > 5_000, "{}", reference.1.len());

    let t = path("tiled.ply");
    let work = path("work");
    let mut a = vec!["reconstruct", conf, "-o", &t, "--work-dir", &work];
    a.extend(grid);
    a.extend(tiled);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    println!("{out}");
    for prefix in ["registration: ", "registration refined: "] {
        assert_eq!(line(&out, prefix), line(&inc, prefix));
    }
    assert!(
        out.contains("registration memory: the surfaces of at most"),
        "{out}"
    );
    assert!(!out.contains("dropped from the pose graph"), "{out}");
    let plan = std::fs::read_to_string(Path::new(&work).join("plan.txt")).unwrap();
    assert!(plan.starts_with("rangefuse-plan 6\n"), "{plan}");
    assert!(plan.contains("\nregistration auto refined\n"), "{plan}");
    // Every range map but the fixed one moved.
    assert_eq!(plan.matches("\nmotion ").count(), 5, "{plan}");
    assert_eq!(mesh_of(Path::new(&t)), reference);
    common::assert_same_bytes(Path::new(&t), Path::new(&incore));

    // A rerun: the plan and its record reused.
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("reused the existing plan"), "{out}");
    assert!(
        out.contains(
            "registration refined (align auto, from the plan: 5 range maps moved, 0 pairs dropped)"
        ),
        "{out}"
    );
    assert_eq!(mesh_of(Path::new(&t)), reference);

    // plan / tile / merge, with align on: the same poses as auto deciding to refine.
    let work2 = path("work2");
    let mut a = vec!["plan", "-w", &work2, conf, "--align", "on"];
    a.extend(&grid[..2]);
    a.extend(tiled);
    a.push("-q");
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        line(&out, "registration refined: "),
        line(&inc, "registration refined: ")
    );
    let tiles: usize = std::fs::read_to_string(Path::new(&work2).join("plan.txt"))
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("tile "))
        .count();
    assert!(tiles >= 4, "{tiles} tiles");
    for i in 0..tiles {
        let (code, _, err) = run(&["tile", &work2, &i.to_string(), "-q"]);
        assert_eq!(code, 0, "{err}");
    }
    let merged = path("merged.ply");
    let (code, _, err) = run(&["merge", &work2, "-o", &merged, "-q"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(mesh_of(Path::new(&merged)), reference);
    common::assert_same_bytes(Path::new(&merged), Path::new(&incore));

    // Without the registration the tiled mesh is another one.
    let off = path("off.ply");
    let mut a = vec!["reconstruct", conf, "-o", &off, "--align", "off"];
    a.extend(grid);
    a.extend(tiled);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains("registration"), "{out}");
    assert_ne!(mesh_of(Path::new(&off)).0, reference.0);
}

/// Two scans of a wavy patch in one E57 and in one PTX file, each with its own pose
/// (rotated about z and y, moved): the containers whose poses `align` and `perturb`
/// must write so that they reload to the same placement.
fn two_scan_containers(dir: &Path) -> [std::path::PathBuf; 2] {
    use rangefuse::io::ptx::ptx_text;
    use rangefuse::io::{write_e57, E57Scan};
    use rangefuse::Transform;
    let (cols, rows) = (24usize, 20usize);
    let patch = |shift: f64| -> Vec<[f64; 3]> {
        (0..cols * rows)
            .map(|i| {
                let (c, r) = ((i / rows) as f64, (i % rows) as f64);
                let (x, y) = (0.01 * c + shift, 0.01 * r);
                [x, y, 1.0 + 0.02 * (7.0 * x).sin() * (5.0 * y).cos()]
            })
            .collect()
    };
    let poses = [
        ([0.0, 0.0, 0.2588190451, 0.9659258263], [0.1, -0.2, 0.05]),
        ([0.0, 0.3826834324, 0.0, 0.9238795325], [-0.3, 0.4, 1.5]),
    ];
    let scans: Vec<E57Scan> = poses
        .iter()
        .enumerate()
        .map(|(k, (q, t))| E57Scan {
            name: format!("station{k}"),
            points: patch(0.1 * k as f64),
            row_column: (0..cols * rows)
                .map(|i| [(i % rows) as u32, (i / rows) as u32])
                .collect(),
            rotation: *q,
            translation: *t,
            ..Default::default()
        })
        .collect();
    let e57 = dir.join("two.e57");
    write_e57(&e57, &scans).unwrap();
    let mut text = String::new();
    for (k, (q, t)) in poses.iter().enumerate() {
        let pose = Transform::from_rotation_translation(Transform::quaternion_matrix(*q), *t);
        let cells: Vec<Option<[f64; 4]>> = patch(0.1 * k as f64)
            .into_iter()
            .map(|p| Some([p[0], p[1], p[2], 0.5]))
            .collect();
        text.push_str(&ptx_text(cols, rows, &pose, &cells));
    }
    let ptx = dir.join("two.ptx");
    std::fs::write(&ptx, text).unwrap();
    [e57, ptx]
}

/// The world-frame samples of every range map loaded from `input`, with their names.
fn placed(input: &Path) -> Vec<(String, Vec<[f64; 3]>)> {
    let set = rangefuse::load(
        &[input.to_path_buf()],
        &rangefuse::io::LoadOptions::default(),
        &rangefuse::progress::NoProgress,
    )
    .unwrap();
    set.range_maps
        .iter()
        .map(|rm| {
            let w = rm
                .points
                .iter()
                .map(|p| [0, 1, 2].map(|i| f64::from(p[i]) + set.origin[i]))
                .collect();
            (rm.name.clone(), w)
        })
        .collect()
}

/// Issue: poses of multi-scan files. `perturb` (no motion) and `align` write one entry
/// per scan of an E57 or PTX container (`file#k`), with the pose that reloads to the
/// same placement (the scan's own pose in the file is not applied twice).
#[test]
fn poses_of_multi_scan_files_reload_to_the_same_placement() {
    let dir = tempfile::tempdir().unwrap();
    for file in two_scan_containers(dir.path()) {
        let before = placed(&file);
        assert_eq!(before.len(), 2);
        for ext in ["aln", "conf"] {
            let out = dir.path().join(format!("still.{ext}"));
            let (code, _, err) = run(&[
                "perturb",
                file.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--rotation",
                "0",
                "--translation",
                "0",
                "-q",
            ]);
            assert_eq!(code, 0, "{err}");
            let text = std::fs::read_to_string(&out).unwrap();
            let name = file.file_name().unwrap().to_string_lossy().into_owned();
            assert!(
                text.contains(&format!("{name}#0")) && text.contains(&format!("{name}#1")),
                "{text}"
            );
            let after = placed(&out);
            assert_eq!(after.len(), 2, "{ext}");
            for ((n0, w0), (n1, w1)) in before.iter().zip(&after) {
                assert_eq!(n0, n1);
                assert_eq!(w0.len(), w1.len());
                let worst = w0
                    .iter()
                    .zip(w1)
                    .map(|(a, b)| (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max))
                    .fold(0.0, f64::max);
                assert!(
                    worst < 1e-6,
                    "{}: {ext}: {n0} moved by {worst}",
                    file.display()
                );
            }
        }
        // align writes the same kind of entries, and they reload to its result.
        let out = dir.path().join("aligned.aln");
        let (code, _, err) = run(&[
            "align",
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ]);
        assert_eq!(code, 0, "{err}");
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains("#0\n") && text.contains("#1\n"), "{text}");
        assert_eq!(placed(&out).len(), 2);
    }
    // An entry naming a scan the file does not hold is one error naming the entry.
    let bad = dir.path().join("bad.aln");
    std::fs::write(
        &bad,
        "1\ntwo.e57#5\n#\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n0\n",
    )
    .unwrap();
    let (code, _, err) = run(&["info", bad.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(
        err.contains("two.e57#5: the file holds 2 scan(s) (0 to 1)"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
