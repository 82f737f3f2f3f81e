//! Extended Marching Cubes through the tiled commands: `reconstruct --extractor emc
//! --memory-limit` and `plan` / `tile` / `merge` give the in-core mesh (the same
//! vertices bit for bit, the same triangles in the same order: the in-core file, byte
//! for byte), and say how many feature vertices they welded.

use std::path::Path;

mod common;
use common::{mesh_of, run, scans};

/// The number before `word` on the line of `out` that starts with `start`.
fn count_before(out: &str, start: &str, word: &str) -> usize {
    let l = out.lines().find(|l| l.starts_with(start)).unwrap_or("");
    let head = l.split(word).next().unwrap_or("");
    head.split_whitespace()
        .last()
        .unwrap_or("")
        .trim_start_matches('(')
        .replace(',', "")
        .parse()
        .unwrap_or_else(|_| panic!("no count before '{word}' in {out}"))
}

#[test]
fn emc_through_the_tiles_is_the_in_core_emc_mesh() {
    through_the_tiles("emc", "rimls");
}

/// `--operator auto --extractor auto`: the feature marking's halo (the dilation and
/// one cell beyond the extractor's) makes the tiles mark their corners as the whole
/// lattice does.
#[test]
fn auto_through_the_tiles_is_the_in_core_auto_mesh() {
    through_the_tiles("auto", "auto");
}

fn through_the_tiles(extractor: &str, operator: &str) {
    let dir = tempfile::tempdir().unwrap();
    let s = scans();
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let mut base: Vec<&str> = vec![
        "reconstruct",
        "--voxel",
        "0.001",
        "--extractor",
        extractor,
        "--operator",
        operator,
        "--threads",
        "2",
    ];
    base.extend(s.iter().map(|x| x.as_str()));

    let incore = path("incore.ply");
    let mut a = base.clone();
    a.extend(["-o", &incore]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    let features = count_before(&out, "extended marching cubes:", "feature vertices");
    assert!(features > 100, "{out}");
    if operator == "auto" {
        assert!(out.contains("\nfeatures: "), "{out}");
    }
    let reference = mesh_of(Path::new(&incore));
    common::assert_manifold(Path::new(&incore));

    let tiled = path("tiled.ply");
    let mut a = base.clone();
    a.extend(["-o", &tiled, "--memory-limit", "64MB", "--tile-bricks", "4"]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    println!("{out}");
    assert_eq!(
        count_before(&out, "extended marching cubes:", "feature vertices"),
        features,
        "{out}"
    );
    assert!(
        count_before(&out, "extended marching cubes:", "on tile seams") > 0,
        "{out}"
    );
    assert!(
        mesh_of(Path::new(&tiled)) == reference,
        "tiled mesh differs"
    );
    // With the feature marking, the vertex property `feature` too.
    common::assert_same_bytes(Path::new(&tiled), Path::new(&incore));

    // plan / tile / merge.
    let work = path("work");
    let mut a = vec![
        "plan",
        "-w",
        &work,
        "--voxel",
        "0.001",
        "--extractor",
        extractor,
        "--operator",
        operator,
        "--memory-limit",
        "64MB",
        "--tile-bricks",
        "4",
        "-q",
    ];
    a.extend(s.iter().map(|x| x.as_str()));
    let (code, _, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    let plan = format!("{work}/plan.txt");
    let text = std::fs::read_to_string(&plan).unwrap();
    assert!(
        text.contains(&format!("\noption extractor {extractor}\n")),
        "{text}"
    );
    let tiles: usize = text
        .lines()
        .find_map(|l| l.strip_prefix("tiles "))
        .unwrap()
        .parse()
        .unwrap();
    for i in 0..tiles {
        let (code, _, err) = run(&["tile", &plan, &i.to_string(), "-q"]);
        assert_eq!(code, 0, "{err}");
    }
    let merged = path("merged.ply");
    let (code, out, err) = run(&["merge", &plan, "-o", &merged]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        count_before(&out, "extended marching cubes:", "feature vertices"),
        features,
        "{out}"
    );
    assert!(
        mesh_of(Path::new(&merged)) == reference,
        "merged mesh differs"
    );
    common::assert_same_bytes(Path::new(&merged), Path::new(&incore));
    common::assert_manifold(Path::new(&merged));
}

/// `--operator auto` with Marching Cubes and `--extractor auto` with the surfel
/// operator, through `reconstruct --memory-limit` (a coarse voxel keeps it short): the
/// in-core file byte for byte, the vertex property `feature` included.
#[test]
fn one_automatic_half_through_the_tiles_is_the_in_core_file() {
    let dir = tempfile::tempdir().unwrap();
    let s = scans();
    let path = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    for (operator, extractor) in [("auto", "mc"), ("surfel", "auto")] {
        let mut base: Vec<&str> = vec![
            "reconstruct",
            "--voxel",
            "0.002",
            "--operator",
            operator,
            "--extractor",
            extractor,
            "-q",
        ];
        base.extend(s.iter().map(|x| x.as_str()));
        let (incore, tiled) = (path("incore.ply"), path("tiled.ply"));
        let mut a = base.clone();
        a.extend(["-o", &incore]);
        let (code, _, err) = run(&a);
        assert_eq!(code, 0, "{err}");
        let head = std::fs::read(&incore).unwrap();
        assert!(
            head.windows(23).any(|w| w == b"property float feature\n"),
            "{operator} + {extractor}: the in-core file has the feature marks"
        );
        let mut a = base.clone();
        a.extend(["-o", &tiled, "--memory-limit", "64MB", "--tile-bricks", "4"]);
        let (code, out, err) = run(&a);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains(" tiles"), "{out}");
        common::assert_same_bytes(Path::new(&tiled), Path::new(&incore));
    }
}
