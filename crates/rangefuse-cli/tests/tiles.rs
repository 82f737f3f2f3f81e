//! The tiled path through the command line: `reconstruct --memory-limit`, `plan`,
//! `tile`, `merge`, a run killed and restarted, and the errors.

use std::path::Path;
use std::time::{Duration, Instant};

mod common;
use common::{mesh_of, repo, run, scans};

fn tiles_in(out: &str) -> usize {
    let l = out.lines().find(|l| l.starts_with("plan: ")).unwrap();
    l["plan: ".len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .replace(',', "")
        .parse()
        .unwrap()
}

const VOXEL: &str = "0.001";
/// A budget that holds each range map (about 16 MiB for a bunny scan's weights) and a
/// tile edge small enough for many tiles.
const LIMIT: &str = "64MB";
const TILE_BRICKS: &str = "4";

#[test]
fn memory_limit_plan_tile_merge_and_restart_give_the_in_core_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let s = scans();
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let mut base: Vec<&str> = vec!["reconstruct", "--voxel", VOXEL, "--threads", "2", "-q"];
    base.extend(s.iter().map(|x| x.as_str()));

    let incore = path("incore.ply");
    let mut a = base.clone();
    a.extend(["-o", &incore]);
    let (code, _, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    let reference = mesh_of(Path::new(&incore));
    common::assert_manifold(Path::new(&incore));
    assert!(reference.1.len() > 10_000);

    // --memory-limit with a temporary work folder.
    let tiled = path("tiled.ply");
    let mut a = base.clone();
    a.extend([
        "-o",
        &tiled,
        "--memory-limit",
        LIMIT,
        "--tile-bricks",
        TILE_BRICKS,
    ]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    let tiles = tiles_in(&out);
    assert!(tiles >= 8, "{out}");
    assert!(out.contains("0 reused from an earlier run"), "{out}");
    assert_eq!(mesh_of(Path::new(&tiled)), reference);
    common::assert_same_bytes(Path::new(&tiled), Path::new(&incore));

    // plan / tile / merge, as a scheduler would run them.
    let work = path("work");
    let mut a = vec![
        "plan",
        "-w",
        &work,
        "--voxel",
        VOXEL,
        "--memory-limit",
        LIMIT,
        "--tile-bricks",
        TILE_BRICKS,
        "-q",
    ];
    a.extend(s.iter().map(|x| x.as_str()));
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert_eq!(tiles_in(&out), tiles);
    let plan = format!("{work}/plan.txt");
    // Tiles in reverse order, one twice.
    for i in (0..tiles).rev() {
        let (code, out, err) = run(&["tile", &plan, &i.to_string(), "-q"]);
        assert_eq!(code, 0, "{err}");
        assert!(out.starts_with(&format!("tile {i} of {tiles}: ")), "{out}");
    }
    let (code, out, _) = run(&["tile", &work, "0", "-q"]);
    assert_eq!(code, 0);
    assert!(out.contains("reused"), "{out}");
    let merged = path("merged.ply");
    let (code, out, err) = run(&["merge", &plan, "-o", &merged, "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("seam vertices welded"), "{out}");
    assert_eq!(mesh_of(Path::new(&merged)), reference);
    common::assert_same_bytes(Path::new(&merged), Path::new(&incore));
    common::assert_manifold(Path::new(&merged));
    // The same tiles merged into the other formats the project reads back, and into
    // ASCII PLY: the same mesh. The in-core path writes OBJ as well.
    for name in ["merged.obj", "merged.OFF", "ascii.ply"] {
        let out = path(name);
        let mut a = vec!["merge", &plan, "-o", &out, "-q"];
        if name == "ascii.ply" {
            a.push("--ascii");
        }
        let (code, _, err) = run(&a);
        assert_eq!(code, 0, "{err}");
        assert_eq!(mesh_of(Path::new(&out)), reference, "{name}");
    }
    assert!(std::fs::read(path("ascii.ply"))
        .unwrap()
        .starts_with(b"ply\nformat ascii 1.0\n"));
    assert!(!Path::new(&work).join("merged.ply").exists());
    let obj = path("incore.obj");
    let mut b = base.clone();
    b.extend(["-o", &obj]);
    let (code, _, err) = run(&b);
    assert_eq!(code, 0, "{err}");
    assert_eq!(mesh_of(Path::new(&obj)), reference);
    // The same plan again: reused.
    let (code, out, _) = run(&a);
    assert_eq!(code, 0);
    assert!(out.contains("reused the existing plan"), "{out}");

    // Killed after the first tiles, then restarted with the same arguments.
    let work2 = path("work2");
    let killed = path("killed.ply");
    let mut a = base.clone();
    a.extend([
        "-o",
        &killed,
        "--memory-limit",
        LIMIT,
        "--tile-bricks",
        TILE_BRICKS,
        "--work-dir",
        &work2,
    ]);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_rangefuse"))
        .args(&a)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let meshes = Path::new(&work2).join("meshes");
    let start = Instant::now();
    let done = |d: &Path| {
        std::fs::read_dir(d)
            .map(|r| {
                r.filter(|e| {
                    e.as_ref()
                        .map(|e| e.path().extension().is_some_and(|x| x == "mesh"))
                        .unwrap_or(false)
                })
                .count()
            })
            .unwrap_or(0)
    };
    while done(&meshes) < 3 && start.elapsed() < Duration::from_secs(120) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().ok(); // SIGKILL
    child.wait().unwrap();
    let finished = done(&meshes);
    assert!(finished >= 3, "{finished} tiles finished before the kill");
    assert!(!Path::new(&killed).exists() || finished == tiles);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    println!("killed after {finished} of {tiles} tiles; restart: {out}");
    assert!(out.contains("reused the existing plan"), "{out}");
    let reused: usize = out
        .split(" reused from an earlier run")
        .next()
        .and_then(|h| h.rsplit(", ").next())
        .unwrap()
        .replace(',', "")
        .parse()
        .unwrap();
    assert!(reused >= finished.min(tiles) && reused >= 3, "{out}");
    common::assert_same_bytes(Path::new(&killed), Path::new(&incore));
}

/// The mesh files of the work folder `work`, in tile order.
fn tile_files(work: &str) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(Path::new(work).join("meshes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "mesh"))
        .collect();
    v.sort();
    v
}

/// A restart finds the tile files that a crash cut short, that a disk fault damaged
/// and that another plan left, says so, reconstructs them and gives the same mesh; the
/// merge never welds them.
#[test]
fn cut_damaged_or_foreign_tiles_are_found_reported_and_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let s = scans();
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let (work, other) = (path("work"), path("other"));
    let (first, again, merged) = (path("first.ply"), path("again.ply"), path("merged.ply"));
    let args = |voxel: &'static str, work: &str, out: &str| {
        let mut a: Vec<String> = ["reconstruct", "--voxel", voxel, "--threads", "2"]
            .map(String::from)
            .to_vec();
        a.extend(s.iter().cloned());
        a.extend(
            [
                "-o",
                out,
                "--memory-limit",
                LIMIT,
                "--tile-bricks",
                TILE_BRICKS,
                "--work-dir",
                work,
            ]
            .map(String::from),
        );
        a
    };
    let run_args = |a: &[String]| run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (code, _, err) = run_args(&args(VOXEL, &work, &first));
    assert_eq!(code, 0, "{err}");
    // Another plan (another voxel) in another folder, for a foreign tile.
    let (code, _, err) = run_args(&args("0.0012", &other, &path("other.ply")));
    assert_eq!(code, 0, "{err}");
    // The three largest tiles of the first run (a tile can be empty).
    let by_size = |mut v: Vec<std::path::PathBuf>| {
        v.sort_by_key(|p| std::cmp::Reverse(std::fs::metadata(p).unwrap().len()));
        v
    };
    let (mine, theirs) = (by_size(tile_files(&work)), tile_files(&other));
    assert!(mine.len() >= 4 && theirs.len() >= 3);
    let first_bad = mine[..3].iter().min().unwrap().clone();
    // Cut short, a bit flipped in the middle, another plan's tile.
    let b = std::fs::read(&mine[0]).unwrap();
    std::fs::write(&mine[0], &b[..b.len() - 10]).unwrap();
    let mut b = std::fs::read(&mine[1]).unwrap();
    let mid = b.len() / 2;
    b[mid] ^= 0x04;
    std::fs::write(&mine[1], &b).unwrap();
    std::fs::copy(&theirs[2], &mine[2]).unwrap();

    // The merge refuses, naming the first bad tile, and writes nothing.
    let plan = format!("{work}/plan.txt");
    let (code, _, err) = run(&["merge", &plan, "-o", &merged]);
    assert_ne!(code, 0);
    assert!(
        err.contains(&first_bad.to_string_lossy().into_owned()),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!Path::new(&merged).exists());

    // The restart reports each, reconstructs the three, and gives the same mesh.
    let (code, out, err) = run_args(&args(VOXEL, &work, &again));
    assert_eq!(code, 0, "{err}");
    for (f, why) in [
        (&mine[0], "truncated"),
        (&mine[1], "checksum mismatch (the file is damaged)"),
        (&mine[2], "made by another plan"),
    ] {
        let line = format!("warning: {}: {why}", f.display());
        assert!(err.contains(&line), "{line} not in {err}");
    }
    assert!(err.contains("reconstructed anew"), "{err}");
    assert!(out.contains("tiles: 3 reconstructed, "), "{out}");
    assert_eq!(mesh_of(Path::new(&again)), mesh_of(Path::new(&first)));
    let (code, _, err) = run(&["merge", &plan, "-o", &merged, "-q"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(&first).unwrap()
    );

    // A damaged sample file (the plan's) is found when its tile is run again: one line
    // naming it, saying to make the plan again; no tile mesh from it.
    let samples = Path::new(&work).join("samples").join("000001.bin");
    let mut b = std::fs::read(&samples).unwrap();
    let mid = b.len() / 2;
    b[mid] ^= 0x01;
    std::fs::write(&samples, &b).unwrap();
    let mesh = Path::new(&work).join("meshes").join("000001.mesh");
    std::fs::remove_file(&mesh).unwrap();
    let (code, _, err) = run(&["tile", &plan, "1", "-q"]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("000001.bin: checksum mismatch (the file is damaged); make the plan again"),
        "{err}"
    );
    assert!(!mesh.exists());
}

/// A tiled run without `--work-dir` makes its work folder in `$TMPDIR`: SIGINT,
/// SIGTERM or SIGHUP in the middle of the tiles exits 130 with one line and leaves
/// neither the folder nor the output.
#[cfg(unix)]
#[test]
fn a_signal_removes_the_temporary_work_folder() {
    use std::process::{Command, Stdio};
    let s = scans();
    for signal in ["INT", "TERM", "HUP"] {
        let dir = tempfile::tempdir().unwrap();
        let tmp = dir.path().join("tmp");
        std::fs::create_dir(&tmp).unwrap();
        let out = dir.path().join("m.ply");
        let child = Command::new(env!("CARGO_BIN_EXE_rangefuse"))
            .arg("reconstruct")
            .args(&s)
            .args([
                "--voxel",
                VOXEL,
                "--memory-limit",
                LIMIT,
                "--tile-bricks",
                TILE_BRICKS,
            ])
            .args(["--threads", "2", "-q", "-o"])
            .arg(&out)
            .env("TMPDIR", &tmp)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Until the work folder holds a finished tile (the plan is done).
        let start = Instant::now();
        let tile_done = || {
            std::fs::read_dir(&tmp).unwrap().flatten().any(|w| {
                std::fs::read_dir(w.path().join("meshes"))
                    .map(|m| {
                        m.flatten()
                            .any(|f| f.path().extension().is_some_and(|x| x == "mesh"))
                    })
                    .unwrap_or(false)
            })
        };
        while !tile_done() && start.elapsed() < Duration::from_secs(120) {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(tile_done(), "SIG{signal}: no tile finished in 120 s");
        let killed = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let res = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&res.stderr);
        assert_eq!(res.status.code(), Some(130), "SIG{signal}: {err}");
        assert!(err.contains("error: interrupted"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        let left: Vec<_> = std::fs::read_dir(&tmp).unwrap().collect();
        assert!(left.is_empty(), "SIG{signal}: left {left:?}");
        assert!(!out.exists(), "SIG{signal}: output left");
    }
}

#[test]
fn tiled_commands_reject_bad_input_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let s = scans();
    let out_ply = dir.path().join("x.ply");
    let o = out_ply.to_str().unwrap();
    // A size that is not one: usage error.
    let (code, _, err) = run(&["reconstruct", &s[0], "-o", o, "--memory-limit", "2XB"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown size unit 'xb'"), "{err}");
    // No plan in the folder.
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let (code, _, err) = run(&["tile", empty.to_str().unwrap(), "0", "-q"]);
    assert_eq!(code, 1);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("plan.txt"), "{err}");
    // A plan, then a tile out of range and a merge before the tiles ran.
    let work = dir.path().join("w");
    let w = work.to_str().unwrap();
    let (code, out, err) = run(&[
        "plan",
        "-w",
        w,
        "--voxel",
        VOXEL,
        "--memory-limit",
        LIMIT,
        "--tile-bricks",
        TILE_BRICKS,
        &s[0],
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let tiles = tiles_in(&out);
    let (code, _, err) = run(&["tile", w, &tiles.to_string(), "-q"]);
    assert_eq!(code, 1);
    assert!(
        err.contains(&format!("tile {tiles} does not exist")),
        "{err}"
    );
    let (code, _, err) = run(&["merge", w, "-o", o, "-q"]);
    assert_eq!(code, 1);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("tile 0 is not done"), "{err}");
    assert!(!out_ply.exists());
    // The plan records the options given; a hand-edited one is the options builder's
    // error on its line, in the plan file's spelling (the library's names).
    let plan_file = work.join("plan.txt");
    let text = std::fs::read_to_string(&plan_file).unwrap();
    assert!(
        text.contains(&format!("\noption voxel {VOXEL}\n")),
        "{text}"
    );
    assert!(text.contains("\noption weights all\n"), "{text}");
    let line = 1 + text
        .lines()
        .position(|l| l == "option weights all")
        .unwrap();
    std::fs::write(
        &plan_file,
        text.replace("option weights all", "option weights most"),
    )
    .unwrap();
    let (code, _, err) = run(&["tile", w, "0", "-q"]);
    assert_eq!(code, 1);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains(&format!(
            "plan.txt: line {line}: parameter weights = 'most'"
        )),
        "{err}"
    );
    assert_eq!(err.matches("'most'").count(), 1, "{err}");
    std::fs::write(&plan_file, text).unwrap();
    // A range map larger than the budget: one line naming it, its estimate, the
    // budget and what to do; nothing written.
    for cmd in [
        vec!["reconstruct", &s[0], "-o", o, "--memory-limit", "6MB", "-q"],
        vec!["plan", "-w", w, "--memory-limit", "6MB", &s[0], "-q"],
    ] {
        let (code, _, err) = run(&cmd);
        assert_eq!(code, 1, "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains("bun000.ply: range map of 40,256 samples")
                || err.contains("bun000.ply: range map of 40256 samples"),
            "{err}"
        );
        assert!(err.contains("needs about 15 MiB"), "{err}");
        assert!(err.contains("memory limit of 5 MiB"), "{err}");
        assert!(
            err.contains("raise --memory-limit to at least 16 MiB"),
            "{err}"
        );
        assert!(!out_ply.exists());
    }
    // A plan file that is not one.
    std::fs::write(work.join("plan.txt"), "hello\n").unwrap();
    let (code, _, err) = run(&["tile", w, "0", "-q"]);
    assert_eq!(code, 1);
    assert!(err.contains("not a rangefuse plan"), "{err}");
}

/// The tiled path gives the same bytes for any thread count (tiles, seams, the streamed
/// merge), as the in-core path does.
#[test]
fn tiled_output_is_the_same_bytes_for_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let s = scans();
    let mut outputs = Vec::new();
    for threads in ["1", "2", "4"] {
        let out = dir.path().join(format!("t{threads}.ply"));
        let out_s = out.to_string_lossy().into_owned();
        let mut a: Vec<&str> = vec![
            "reconstruct",
            "--voxel",
            VOXEL,
            "--threads",
            threads,
            "-q",
            "-o",
            &out_s,
            "--memory-limit",
            LIMIT,
            "--tile-bricks",
            TILE_BRICKS,
        ];
        a.extend(s.iter().map(|x| x.as_str()));
        let (code, stdout, err) = run(&a);
        assert_eq!(code, 0, "{err}");
        assert!(tiles_in(&stdout) >= 8, "{stdout}");
        outputs.push(std::fs::read(&out).unwrap());
    }
    assert!(outputs[0].len() > 100_000);
    assert!(outputs.iter().all(|o| *o == outputs[0]));
}

/// A PTX scan of a 30 x 30 patch of the plane z = -1, shifted by `dx` along x, with
/// `x y z i r g b` lines: colour `rgb` darkening along x, the intensity rising along y.
fn coloured_ptx(dir: &Path, name: &str, dx: f64, rgb: [u8; 3]) -> String {
    let n = 30;
    let mut s =
        format!("{n}\n{n}\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
    for c in 0..n {
        for r in 0..n {
            let (x, y) = (c as f64 * 0.01 - 0.15 + dx, r as f64 * 0.01 - 0.15);
            let i = 0.2 + 0.6 * r as f64 / n as f64;
            let [red, g, b] = rgb.map(|v| v as usize * (60 - c) / 60);
            s += &format!("{x:.4} {y:.4} -1 {i:.4} {red} {g} {b}\n");
        }
    }
    let p = dir.join(name);
    std::fs::write(&p, s).unwrap();
    p.to_string_lossy().into_owned()
}

/// A mesh as the PLY holds it: the vertex bytes in order (position, normal, quality,
/// colour) and the faces in order.
fn ply_of(p: &Path) -> (Vec<u8>, Vec<[u32; 3]>, bool) {
    let d = rangefuse::io::ply::read_ply(p).unwrap();
    let mut v = Vec::new();
    for i in 0..d.points.len() {
        for x in d.points[i] {
            v.extend_from_slice(&x.to_le_bytes());
        }
        for x in d.normals.as_ref().unwrap()[i] {
            v.extend_from_slice(&x.to_le_bytes());
        }
        for (_, a) in &d.attributes {
            v.extend_from_slice(&a[i].to_le_bytes());
        }
        if let Some(c) = &d.colors {
            v.extend_from_slice(&c[i]);
        }
    }
    (v, d.faces, d.colors.is_some())
}

/// The colour line of a summary.
fn colour_line(out: &str) -> Option<&str> {
    out.lines().find(|l| l.starts_with("colour: "))
}

/// Vertex colours through the tiles: for every `--color`, `reconstruct --memory-limit`
/// and `plan` / `tile` / `merge` give the in-core mesh, colours included, bit for bit
/// (the same vertices in the same order; the same triangles), and the same summary.
#[test]
fn colour_through_the_tiles_is_the_in_core_colour() {
    let dir = tempfile::tempdir().unwrap();
    // Two overlapping scans, red and blue, so that the colours blend.
    let scans = [
        coloured_ptx(dir.path(), "red.ptx", 0.0, [220, 20, 20]),
        coloured_ptx(dir.path(), "blue.ptx", 0.12, [20, 40, 230]),
    ];
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    for color in ["auto", "rgb", "intensity", "none"] {
        let incore = path(&format!("incore-{color}.ply"));
        let mut a = vec![
            "reconstruct",
            &scans[0],
            &scans[1],
            "--color",
            color,
            "-o",
            &incore,
        ];
        let mut c = a.clone();
        c.extend(["--align", "off"]);
        let (code, incore_out, err) = run(&c);
        assert_eq!(code, 0, "{err}");
        let reference = ply_of(Path::new(&incore));
        assert_eq!(reference.2, color != "none", "{color}");
        assert!(reference.1.len() > 500, "{color}");
        let tiled = path(&format!("tiled-{color}.ply"));
        *a.last_mut().unwrap() = &tiled;
        a.extend(["--memory-limit", "300MB", "--tile-bricks", "1"]);
        let (code, out, err) = run(&a);
        assert_eq!(code, 0, "{err}");
        assert!(tiles_in(&out) >= 8, "{out}");
        assert!(!err.contains("warning"), "{err}");
        assert_eq!(ply_of(Path::new(&tiled)), reference, "{color}");
        common::assert_same_bytes(Path::new(&tiled), Path::new(&incore));
        assert_eq!(colour_line(&out), colour_line(&incore_out), "{color}");
        if color != "none" {
            assert!(colour_line(&out).is_some(), "{out}");
        }
        if color == "intensity" {
            assert!(
                colour_line(&out)
                    .unwrap()
                    .contains("intensity as grey (0.2"),
                "{out}"
            );
        }
        // plan / tile / merge.
        let work = path(&format!("work-{color}"));
        let mut a = vec![
            "plan",
            "-w",
            &work,
            &scans[0],
            &scans[1],
            "--color",
            color,
            "--memory-limit",
            "300MB",
            "--tile-bricks",
            "1",
            "-q",
        ];
        let (code, out, err) = run(&a);
        assert_eq!(code, 0, "{err}");
        for i in 0..tiles_in(&out) {
            let (code, _, err) = run(&["tile", &work, &i.to_string(), "-q"]);
            assert_eq!(code, 0, "{err}");
        }
        let merged = path(&format!("merged-{color}.ply"));
        let (code, out, err) = run(&["merge", &work, "-o", &merged, "-q"]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(ply_of(Path::new(&merged)), reference, "{color}");
        common::assert_same_bytes(Path::new(&merged), Path::new(&incore));
        assert_eq!(colour_line(&out), colour_line(&incore_out), "{color}");
        // Merged into OBJ, the colours stay.
        if color == "rgb" {
            let obj = path("merged.obj");
            let (code, _, err) = run(&["merge", &work, "-o", &obj, "-q"]);
            assert_eq!(code, 0, "{err}");
            let text = std::fs::read_to_string(&obj).unwrap();
            let v = text.lines().find(|l| l.starts_with("v ")).unwrap();
            assert_eq!(v.split_whitespace().count(), 7, "{v}");
        }
        a.clear();
    }
    // A source the range maps do not have: one line, nothing written, as in core.
    let plain = repo().join("data/bunny/bun000.ply");
    let plain = plain.to_str().unwrap();
    let o = path("none.ply");
    for limit in [None, Some("300MB")] {
        let mut a = vec!["reconstruct", plain, "-o", &o, "--color", "rgb", "-q"];
        a.extend(limit.map(|l| ["--memory-limit", l]).into_iter().flatten());
        let (code, _, err) = run(&a);
        assert_eq!(code, 1, "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains("--color rgb: no range map has colour"),
            "{err}"
        );
        assert!(!Path::new(&o).exists());
    }
}

/// `--report` (with `--reference`) in the tiled path: a report made from what the tiled
/// run knows (the plan, the tiles, the merge, the mesh read back), saying which in-core
/// sections it leaves out and why; a format not read back gives no picture, said so.
#[test]
fn the_tiled_path_writes_a_report() {
    let dir = tempfile::tempdir().unwrap();
    let scans = [
        coloured_ptx(dir.path(), "red.ptx", 0.0, [220, 20, 20]),
        coloured_ptx(dir.path(), "blue.ptx", 0.12, [20, 40, 230]),
    ];
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let (incore, tiled, report) = (path("incore.ply"), path("tiled.ply"), path("r.html"));
    let (code, _, err) = run(&[
        "reconstruct",
        &scans[0],
        &scans[1],
        "-o",
        &incore,
        "--align",
        "off",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = run(&[
        "reconstruct",
        &scans[0],
        &scans[1],
        "-o",
        &tiled,
        "--memory-limit",
        "300MB",
        "--tile-bricks",
        "1",
        "--report",
        &report,
        "--reference",
        &incore,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    // The mesh from four views, the quality histogram, the distances.
    assert!(out.contains("r.html: report with 3 pictures"), "{out}");
    let html = std::fs::read_to_string(&report).unwrap();
    for section in [
        "<h2>Result</h2>",
        "1,296 vertices, 2,446 triangles from 1,800 samples of 2 range maps",
        "colour: the scanner&#39;s RGB of 1,800 samples",
        "<h2>Tiles</h2>",
        "<td>144 of 1^3 bricks",
        "<h2>Parameters</h2>",
        "<td>operator</td><td>surfel</td>",
        "<h2>Per-range-map weights</h2><p>Not in the report of a tiled run",
        "<h2>Vertex quality</h2>",
        "<h2>Comparison with the reference</h2>",
        "<h2>Timings and memory</h2>",
    ] {
        assert!(html.contains(section), "{section} missing");
    }
    // The tiled mesh is the reference: no distance beyond rounding.
    let chamfer: f64 = html
        .split("<td>Chamfer</td><td>")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    assert!(chamfer < 1e-12, "Chamfer {chamfer}");
    assert_eq!(html.matches("data:image/png;base64,").count(), 2);
    assert_eq!(html.matches("data:image/svg+xml;base64,").count(), 1);
    // STL is not read back: the report says so.
    let stl = path("tiled.stl");
    let (code, out, err) = run(&[
        "reconstruct",
        &scans[0],
        "-o",
        &stl,
        "--memory-limit",
        "300MB",
        "--report",
        &report,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("report with 0 pictures"), "{out}");
    let html = std::fs::read_to_string(&report).unwrap();
    assert!(html.contains("(STL or GLB) is not read back"), "{html}");
}

/// The bunny at Stanford's poses: `auto` checks the registration in the tiled path too
/// and keeps it (as in core, docs/design.md section 5.1), so the tiled mesh is the one
/// of `--align off`, byte for byte; the plan records the decision.
#[test]
fn auto_keeping_the_bunny_poses_gives_the_tiled_bytes_of_align_off() {
    let dir = tempfile::tempdir().unwrap();
    let conf = repo().join("data/bunny/bun.conf");
    let conf = conf.to_str().unwrap();
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let (auto, off, work) = (path("auto.ply"), path("off.ply"), path("work"));
    let base = [
        "reconstruct",
        conf,
        "--voxel",
        "0.002",
        "--memory-limit",
        LIMIT,
        "--tile-bricks",
        TILE_BRICKS,
        "-q",
    ];
    let mut a = base.to_vec();
    a.extend(["-o", &auto, "--work-dir", &work]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.lines()
            .any(|l| l.starts_with("registration: ") && l.ends_with("the registration is kept")),
        "{out}"
    );
    let plan = std::fs::read_to_string(Path::new(&work).join("plan.txt")).unwrap();
    assert!(plan.contains("\nregistration auto kept\n") && !plan.contains("\nmotion "));
    let mut a = base.to_vec();
    a.extend(["-o", &off, "--align", "off"]);
    let (code, _, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read(&auto).unwrap(), std::fs::read(&off).unwrap());
}

/// The registration within a memory limit that holds only part of the range maps'
/// surfaces (the bunny, `--align on`, 20 MB: a little more than its largest range map
/// needs): the surfaces are prepared a group of pairs at a time, never all at once, and
/// the poses, so the mesh, are the in-core ones.
#[test]
fn a_registration_within_a_small_memory_limit_gives_the_in_core_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let conf = repo().join("data/bunny/bun.conf");
    let conf = conf.to_str().unwrap();
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let (incore, tiled) = (path("incore.ply"), path("tiled.ply"));
    let base = [
        "reconstruct",
        conf,
        "--voxel",
        "0.002",
        "--align",
        "on",
        "-q",
    ];
    let mut a = base.to_vec();
    a.extend(["-o", &incore]);
    let (code, inc, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    let mut a = base.to_vec();
    a.extend(["-o", &tiled, "--memory-limit", "20MB", "--tile-bricks", "2"]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    let refined = |o: &str| {
        o.lines()
            .find(|l| l.starts_with("registration refined: "))
            .map(str::to_string)
    };
    assert_eq!(refined(&out), refined(&inc));
    assert!(refined(&out).is_some(), "{out}");
    let held = out
        .lines()
        .find(|l| l.starts_with("registration memory: "))
        .unwrap();
    let numbers: Vec<usize> = held
        .split_whitespace()
        .filter_map(|w| {
            w.trim_matches(|c: char| !c.is_ascii_digit())
                .replace(',', "")
                .parse()
                .ok()
        })
        .collect();
    println!("{held}");
    // At most / of all / surfaces read.
    assert_eq!(numbers.len(), 3, "{held}");
    assert!(numbers[0] < numbers[1], "{held}");
    assert!(numbers[2] > 40, "{held}");
    common::assert_same_bytes(Path::new(&tiled), Path::new(&incore));
}

/// Adaptive support with tiles (`--adaptive --memory-limit`): the misalignment measure
/// in the plan, the samples' radii in the tile files, the in-core mesh; the plan
/// records the measure and the summary reports it.
#[test]
fn tiled_adaptive_support_is_the_in_core_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let s = scans();
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let (core, tiled, work) = (path("core.ply"), path("tiled.ply"), path("work"));
    let base = [
        "reconstruct",
        &s[0],
        &s[1],
        "--voxel",
        VOXEL,
        "--adaptive",
        "--kappa",
        "8",
        "-q",
    ];
    let mut a = base.to_vec();
    a.extend(["-o", &core]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("adaptive support: "), "{out}");
    let mut a = base.to_vec();
    a.extend([
        "-o",
        &tiled,
        "--memory-limit",
        LIMIT,
        "--tile-bricks",
        TILE_BRICKS,
        "--work-dir",
        &work,
    ]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert!(tiles_in(&out) > 4, "{out}");
    assert!(
        out.lines()
            .any(|l| l.starts_with("adaptive support: misalignment measured in 1 boxes")),
        "{out}"
    );
    let plan = std::fs::read_to_string(Path::new(&work).join("plan.txt")).unwrap();
    assert!(
        plan.contains("\noption adaptive true\noption kappa 8\n"),
        "{plan}"
    );
    assert!(!plan.contains("\nmisalignment none\n"), "{plan}");
    let (v, f) = mesh_of(Path::new(&tiled));
    assert!(f.len() > 10_000);
    assert_eq!((v, f), mesh_of(Path::new(&core)));
    common::assert_same_bytes(Path::new(&tiled), Path::new(&core));
}

/// `--smoothing auto` through the tiles: the plan runs the registration check on its
/// spools, records the h it chose (the `smoothing` line), and the tiled mesh is the
/// in-core one; the summary reports the same choice.
#[test]
fn smoothing_auto_through_the_tiles_is_the_in_core_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let conf = repo().join("data/bunny/bun.conf");
    let conf = conf.to_str().unwrap();
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let (core, tiled, work) = (path("core.ply"), path("tiled.ply"), path("work"));
    let base = [
        "reconstruct",
        conf,
        "--voxel",
        "0.002",
        "--smoothing",
        "auto",
        "-q",
    ];
    let mut a = base.to_vec();
    a.extend(["-o", &core]);
    let (code, inc, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    let mut a = base.to_vec();
    a.extend([
        "-o",
        &tiled,
        "--memory-limit",
        LIMIT,
        "--tile-bricks",
        "2",
        "--work-dir",
        &work,
    ]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    let support = |o: &str| {
        o.lines()
            .find(|l| l.starts_with("support: "))
            .map(str::to_string)
    };
    println!("{:?}", support(&inc));
    assert!(
        support(&inc).is_some_and(|l| l.contains("from the measured noise")),
        "{inc}"
    );
    assert_eq!(support(&out), support(&inc));
    assert!(tiles_in(&out) > 4, "{out}");
    let plan = std::fs::read_to_string(Path::new(&work).join("plan.txt")).unwrap();
    assert!(plan.contains("\noption smoothing auto\n"), "{plan}");
    assert!(plan.contains("\nsmoothing auto "), "{plan}");
    let (v, f) = mesh_of(Path::new(&tiled));
    assert!(f.len() > 10_000);
    assert_eq!((v, f), mesh_of(Path::new(&core)));
    common::assert_same_bytes(Path::new(&tiled), Path::new(&core));
    // Planned again from the same folder: reused, the same choice reported.
    let (code, again, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert!(again.contains("reused the existing plan"), "{again}");
    assert_eq!(support(&again), support(&inc));
}
