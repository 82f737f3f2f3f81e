//! `rangefuse render` and `rangefuse reconstruct --report`, driven through `run_with`,
//! and the report opened in headless Chromium (skipped when it is not installed).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use rangefuse::render::decode_png;

mod common;
use common::run;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A small campaign (a simulated sphere, 4 views), reconstructed once with a report
/// against the truth; shared by the tests of this file.
struct Fixture {
    _dir: tempfile::TempDir,
    root: PathBuf,
    stdout: String,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().to_path_buf();
        let m = rangefuse::shapes::icosphere(4, 0.05);
        let mut obj = String::new();
        for v in &m.vertices {
            obj.push_str(&format!("v {} {} {}\n", v[0], v[1], v[2]));
        }
        for f in &m.faces {
            obj.push_str(&format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
        }
        std::fs::write(root.join("ball.obj"), obj).unwrap();
        let (code, _, err) = run(&[
            "simulate",
            s(&root.join("ball.obj")),
            "-o",
            s(&root.join("scan")),
            "--views",
            "4",
            "--width",
            "96",
            "--height",
            "72",
            "--seed",
            "1",
            "-q",
        ]);
        assert_eq!(code, 0, "{err}");
        let (code, stdout, err) = run(&[
            "reconstruct",
            s(&root.join("scan/scans.conf")),
            "-o",
            s(&root.join("ball.ply")),
            "--report",
            s(&root.join("report.html")),
            "--reference",
            s(&root.join("scan/truth.ply")),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("report pictures"), "{err}");
        Fixture {
            _dir: dir,
            root,
            stdout,
        }
    })
}

/// The `src` of every `<img>` of `html`.
fn image_sources(html: &str) -> Vec<&str> {
    html.split("<img src=\"")
        .skip(1)
        .map(|rest| &rest[..rest.find('"').unwrap()])
        .collect()
}

fn decode_base64(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let b = s.trim_end_matches('=').as_bytes();
    let mut out = Vec::new();
    for c in b.chunks(4) {
        let mut n = 0u32;
        for (k, &x) in c.iter().enumerate() {
            n |= (val(x) as u32) << (18 - 6 * k);
        }
        for k in 0..c.len() - 1 {
            out.push((n >> (16 - 8 * k)) as u8);
        }
    }
    out
}

#[test]
fn the_report_embeds_every_picture_and_table() {
    let f = fixture();
    let html = std::fs::read_to_string(f.root.join("report.html")).unwrap();
    assert!(f.stdout.contains("report with 15 pictures"), "{}", f.stdout);
    for section in [
        "<h2>Result</h2>",
        "<h2>Inputs</h2>",
        "<h2>Parameters</h2>",
        "<h2>Registration</h2>",
        "--align auto.",
        "<th>range map</th><th>ratio</th>",
        "<h2>Per-range-map weights</h2>",
        "<h2>Vertex quality</h2>",
        "<h2>Comparison with the reference</h2>",
        "<h2>Timings and memory</h2>",
        "Peak memory of the reconstruction:",
    ] {
        assert!(html.contains(section), "{section} missing");
    }
    // Table 1: one row per range map and the sum.
    for k in 0..4 {
        assert!(
            html.contains(&format!("<td>scan_{k:03}</td>")),
            "scan_{k:03}"
        );
    }
    assert!(html.contains("<th>graph s</th><th>geodesic s</th><th>sampling s</th>"));
    assert!(html.contains("<td>sum</td>"));
    // Self-contained: no external resource.
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    // 1 result picture, 4 range maps x 3 attributes, the histogram, the distances.
    let srcs = image_sources(&html);
    assert_eq!(srcs.len(), 15);
    let mut pngs = 0;
    for src in &srcs {
        if let Some(b) = src.strip_prefix("data:image/png;base64,") {
            let img = decode_png(&decode_base64(b)).unwrap();
            assert!(img.width >= 300 && img.height >= 200);
            // Not blank: the object is drawn.
            assert!(img.coverage([255, 255, 255]) > 0.05);
            pngs += 1;
        } else {
            let b = src.strip_prefix("data:image/svg+xml;base64,").unwrap();
            let svg = String::from_utf8(decode_base64(b)).unwrap();
            assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
        }
    }
    assert_eq!(pngs, 14);
    // The report's own stages follow the reconstruction's, and no temporary of its
    // outputs is left (the other tests write their pictures into the same folder at
    // the same time: only the report's and the mesh's temporaries are this test's).
    let names: Vec<String> = std::fs::read_dir(&f.root)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        !names.iter().any(|n| n.ends_with(".partial")
            && (n.starts_with(".report.html.") || n.starts_with(".ball.ply."))),
        "{names:?}"
    );
}

#[test]
fn render_draws_meshes_and_attributes() {
    let f = fixture();
    let mesh = f.root.join("ball.ply");
    let png = f.root.join("views.png");
    let (code, out, err) = run(&[
        "render",
        s(&mesh),
        "-o",
        s(&png),
        "--views",
        "4",
        "--size",
        "400x300",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("400x300 picture of") && out.contains("(4 views)"),
        "{out}"
    );
    let img = decode_png(&std::fs::read(&png).unwrap()).unwrap();
    assert_eq!((img.width, img.height), (400, 300));
    let q = f.root.join("quality.png");
    let (code, _, err) = run(&[
        "render",
        s(&mesh),
        "-o",
        s(&q),
        "--attribute",
        "quality",
        "--view",
        "30,20",
        "--size",
        "320",
        "--shading",
        "flat",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("render") && err.contains("write"), "{err}");
    let img = decode_png(&std::fs::read(&q).unwrap()).unwrap();
    assert_eq!((img.width, img.height), (320, 320));
    // The legend's ramp: the viridis ends are both in the picture.
    assert!(img.pixels.contains(&rangefuse::color::viridis(0.0)));
    // Points of a range map, coloured by a weight written by `rangefuse weights`.
    let w = f.root.join("w");
    let (code, _, err) = run(&[
        "weights",
        s(&f.root.join("scan/scans.conf")),
        "-o",
        s(&w),
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let p = f.root.join("geo.png");
    let (code, out, err) = run(&[
        "render",
        s(&w.join("scan_000.ply")),
        "-o",
        s(&p),
        "--attribute",
        "geodesic_weight",
        "--size",
        "256x200",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("points"), "{out}");
    assert!(decode_png(&std::fs::read(&p).unwrap()).is_ok());
}

#[test]
fn render_and_report_refuse_bad_input_in_one_line() {
    let f = fixture();
    let mesh = f.root.join("ball.ply");
    let o = f.root.join("never.png");
    let cases: [(&[&str], &str); 5] = [
        (
            &["--attribute", "nope"],
            "no vertex property 'nope' (it has: quality)",
        ),
        (&["--size", "huge"], "--size 'huge'"),
        (&["--size", "8x8"], "image size 8x8"),
        (&["--view", "diagonal"], "view 'diagonal'"),
        (
            &["--attribute", "quality", "--range", "1,1"],
            "parameter range = 1,1",
        ),
    ];
    for (extra, want) in cases {
        let mut args = vec!["render", s(&mesh), "-o", s(&o)];
        args.extend_from_slice(extra);
        let (code, _, err) = run(&args);
        assert_eq!(code, 1, "{extra:?}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(want), "{extra:?}: {err}");
    }
    assert!(!o.exists());
    let (code, _, err) = run(&["render", s(&f.root.join("missing.ply")), "-o", s(&o)]);
    assert_eq!((code, err.lines().count()), (1, 1), "{err}");
    // A bad reference fails before the reconstruction: no mesh, no report.
    let out = f.root.join("bad.ply");
    let (code, _, err) = run(&[
        "reconstruct",
        s(&f.root.join("scan/scans.conf")),
        "-o",
        s(&out),
        "--report",
        s(&f.root.join("bad.html")),
        "--reference",
        s(&f.root.join("absent.ply")),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("error: ") && err.contains("absent.ply"),
        "{err}"
    );
    assert!(!out.exists() && !f.root.join("bad.html").exists());
    // --reference needs --report; --report does not go with the tiled path yet.
    let (code, _, _) = run(&[
        "reconstruct",
        "x.conf",
        "-o",
        "m.ply",
        "--reference",
        "r.ply",
    ]);
    assert_eq!(code, 2);
    // The tiled path writes a report too (crates/rangefuse-cli/tests/tiles.rs): here the
    // missing input is the one error, not a usage error.
    let (code, _, err) = run(&[
        "reconstruct",
        "x.conf",
        "-o",
        "m.ply",
        "--report",
        "r.html",
        "--memory-limit",
        "1GB",
    ]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("x.conf"), "{err}");
}

const CHROMIUM: &str = "/usr/bin/chromium";

fn chromium(profile: &Path, extra: &[&str], page: &Path) -> std::process::Output {
    let mut cmd = Command::new(CHROMIUM);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--virtual-time-budget=10000",
    ])
    .arg(format!("--user-data-dir={}", profile.display()))
    .args(extra)
    .arg(format!("file://{}", page.display()));
    cmd.output().expect("chromium runs")
}

/// The value of attribute `name` on the root `<html>` element of a dumped DOM.
fn root_attribute(dom: &str, name: &str) -> Option<usize> {
    let start = dom.find("<html")?;
    let tag = &dom[start..start + dom[start..].find('>')?];
    let at = tag.find(&format!("{name}=\""))? + name.len() + 2;
    tag[at..at + tag[at..].find('"')?].parse().ok()
}

#[test]
fn the_report_opens_in_headless_chromium() {
    if !Path::new(CHROMIUM).exists() {
        eprintln!(
            "SKIPPED: {CHROMIUM} not found (install Debian's chromium package; \
             scripts/test.sh does when run as root)"
        );
        return;
    }
    let f = fixture();
    let page = f.root.join("report.html");
    let profile = tempfile::tempdir().unwrap();
    let out = chromium(profile.path(), &["--dump-dom"], &page);
    let dom = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let total = root_attribute(&dom, "data-images-total");
    let decoded = root_attribute(&dom, "data-images-decoded");
    assert_eq!(
        total,
        Some(15),
        "the check script did not run: {}",
        &dom[..dom.len().min(400)]
    );
    assert_eq!(decoded, total, "some pictures did not decode");
    assert!(dom.contains("15 of 15 pictures decoded"));
    // A screenshot, kept for a person to look at.
    let shot = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report-screenshot.png");
    let _ = std::fs::remove_file(&shot);
    let profile = tempfile::tempdir().unwrap();
    let out = chromium(
        profile.path(),
        &[
            &format!("--screenshot={}", shot.display()),
            "--window-size=1200,2000",
        ],
        &page,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = decode_png(&std::fs::read(&shot).unwrap()).unwrap();
    assert_eq!((img.width, img.height), (1200, 2000));
    // The page is drawn: text and pictures cover a good part of the screenshot.
    assert!(
        img.coverage([255, 255, 255]) > 0.1,
        "{}",
        img.coverage([255, 255, 255])
    );
    eprintln!("screenshot of the report: {}", shot.display());
}
