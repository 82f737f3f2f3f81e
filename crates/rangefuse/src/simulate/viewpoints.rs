//! Where the virtual scanner stands: viewpoints on a sphere, on a turntable, or read
//! from a file.

use std::path::Path;

use super::params::ViewSpec;
use crate::io::LoadError;
use crate::linalg::{cross, dot, unit};

/// Two unit vectors that make a right-handed frame `(u1, u2, up)` with `up` (unit).
/// For `up = +y`, `u1 = +z`: azimuth 0 looks at the front of a y-up model.
fn basis(up: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let axis = (0..3)
        .min_by(|&a, &b| up[a].abs().total_cmp(&up[b].abs()))
        .unwrap_or(0);
    let mut e = [0.0; 3];
    e[axis] = 1.0;
    let u1 = unit(cross(e, up)).unwrap_or([1.0, 0.0, 0.0]);
    let u2 = cross(up, u1);
    (u1, u2)
}

/// `n` viewpoints at distance `distance` from `center`, spread evenly over the sphere by
/// the Fibonacci lattice (Gonzalez, "Measurement of areas on a sphere using Fibonacci
/// and latitude-longitude lattices", Math. Geosci. 2010): point `i` at height
/// `1 - (2i + 1) / n` along `up` and azimuth `i` times the golden angle.
pub fn sphere_viewpoints(n: usize, center: [f64; 3], distance: f64, up: [f64; 3]) -> Vec<ViewSpec> {
    let up = unit(up).unwrap_or([0.0, 1.0, 0.0]);
    let (u1, u2) = basis(up);
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2 * i + 1) as f64 / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f64;
            let d = [0, 1, 2].map(|k| r * phi.cos() * u1[k] + r * phi.sin() * u2[k] + z * up[k]);
            ViewSpec {
                position: [0, 1, 2].map(|k| center[k] + distance * d[k]),
                target: Some(center),
                up: None,
            }
        })
        .collect()
}

/// `n - top` viewpoints evenly around `up` through `center` at `elevation` degrees and
/// `top` more at `top_elevation` degrees (azimuths halfway between), at distance
/// `distance`.
pub fn turntable_viewpoints(
    n: usize,
    top: usize,
    elevation: f64,
    top_elevation: f64,
    center: [f64; 3],
    distance: f64,
    up: [f64; 3],
) -> Vec<ViewSpec> {
    let up = unit(up).unwrap_or([0.0, 1.0, 0.0]);
    let (u1, u2) = basis(up);
    let ring = n.saturating_sub(top);
    let at = |azimuth_deg: f64, elevation_deg: f64| {
        let (a, e) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        let d = [0, 1, 2].map(|k| e.cos() * (a.cos() * u1[k] + a.sin() * u2[k]) + e.sin() * up[k]);
        ViewSpec {
            position: [0, 1, 2].map(|k| center[k] + distance * d[k]),
            target: Some(center),
            up: None,
        }
    };
    let mut out: Vec<ViewSpec> = (0..ring)
        .map(|i| at(360.0 * i as f64 / ring as f64, elevation))
        .collect();
    out.extend((0..top).map(|j| at(360.0 * (j as f64 + 0.5) / top as f64, top_elevation)));
    out
}

/// Reads a viewpoint file: one view per line, `px py pz` (looking at the mesh's centre),
/// `px py pz tx ty tz` (looking at the target `t`) or `px py pz tx ty tz ux uy uz`
/// (with an up direction), world units; `#` starts a comment, blank lines are skipped.
///
/// # Errors
/// [`LoadError::Read`] when the file cannot be read; [`LoadError::Format`] naming the
/// line for a line with another count of numbers, a number that is not finite, or an
/// up vector of length 0; and for a file without any viewpoint.
pub fn read_viewpoints(path: &Path) -> Result<Vec<ViewSpec>, LoadError> {
    let bytes = std::fs::read(path).map_err(|source| LoadError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let text = String::from_utf8_lossy(&bytes);
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let body = raw.split('#').next().unwrap_or("");
        let words: Vec<&str> = body.split_whitespace().collect();
        if words.is_empty() {
            continue;
        }
        let err = |m: String| LoadError::format(path, format!("line {line}"), m);
        if ![3, 6, 9].contains(&words.len()) {
            return Err(err(format!(
                "expected 3 (position), 6 (and target) or 9 (and up) numbers, found {}",
                words.len()
            )));
        }
        let mut v = Vec::with_capacity(words.len());
        for w in &words {
            match w.parse::<f64>() {
                Ok(x) if x.is_finite() => v.push(x),
                _ => return Err(err(format!("'{w}' is not a finite number"))),
            }
        }
        let triple = |k: usize| [v[k], v[k + 1], v[k + 2]];
        let up = (v.len() == 9).then(|| triple(6));
        if let Some(u) = up {
            if dot(u, u) == 0.0 {
                return Err(err("up vector is zero".into()));
            }
        }
        let target = (v.len() >= 6).then(|| triple(3));
        if target == Some(triple(0)) {
            return Err(err(
                "target is the position itself (no view direction)".into()
            ));
        }
        out.push(ViewSpec {
            position: triple(0),
            target,
            up,
        });
    }
    if out.is_empty() {
        return Err(LoadError::format(
            path,
            "file",
            "no viewpoint (expected lines 'px py pz [tx ty tz [ux uy uz]]')",
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::distance;

    #[test]
    fn sphere_is_even_and_turntable_is_a_ring() {
        let c = [1.0, 2.0, 3.0];
        let v = sphere_viewpoints(200, c, 2.0, [0.0, 0.0, 3.0]);
        assert_eq!(v.len(), 200);
        assert!(v
            .iter()
            .all(|s| (distance(s.position, c) - 2.0).abs() < 1e-12));
        // Balanced: the mean direction is near zero, half above the equator.
        let m = [0, 1, 2].map(|k| v.iter().map(|s| s.position[k] - c[k]).sum::<f64>() / 200.0);
        assert!(dot(m, m).sqrt() < 0.02, "{m:?}");
        assert_eq!(v.iter().filter(|s| s.position[2] > c[2]).count(), 100);
        // Nearest-neighbour distances are all alike (no clusters, no gaps).
        let nn: Vec<f64> = v
            .iter()
            .map(|a| {
                v.iter()
                    .filter(|b| *b != a)
                    .map(|b| distance(a.position, b.position))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let (lo, hi) = nn
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &d| (l.min(d), h.max(d)));
        assert!(hi / lo < 1.6, "{lo} {hi}");

        let t = turntable_viewpoints(8, 2, 0.0, 60.0, [0.0; 3], 1.0, [0.0, 1.0, 0.0]);
        assert_eq!(t.len(), 8);
        assert!(t[..6].iter().all(|s| s.position[1].abs() < 1e-12));
        assert!(
            (t[0].position[2] - 1.0).abs() < 1e-12,
            "azimuth 0 is +z for y up"
        );
        assert!(t[6..]
            .iter()
            .all(|s| (s.position[1] - 60f64.to_radians().sin()).abs() < 1e-12));
        // Ring views 60 degrees apart.
        assert!((distance(t[0].position, t[1].position) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn viewpoint_file_forms_and_errors() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("v.txt");
        std::fs::write(
            &p,
            "# views\n1 2 3\n\n0 0 5  0 0 0 # looks down\n0 5 0 0 0 0 0 0 1\n",
        )
        .unwrap();
        let v = read_viewpoints(&p).unwrap();
        assert_eq!(v.len(), 3);
        assert_eq!(v[0].target, None);
        assert_eq!(v[1].target, Some([0.0; 3]));
        assert_eq!(v[2].up, Some([0.0, 0.0, 1.0]));
        for (text, want) in [
            ("1 2\n", "v.txt: line 1: expected 3 (position), 6 (and target) or 9 (and up) numbers, found 2"),
            ("1 2 3\n1 2 x\n", "v.txt: line 2: 'x' is not a finite number"),
            ("1 2 3 4 5 6 0 0 0\n", "v.txt: line 1: up vector is zero"),
            ("1 2 3 1 2 3\n", "v.txt: line 1: target is the position itself"),
            ("# nothing\n", "v.txt: file: no viewpoint"),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = read_viewpoints(&p).unwrap_err().to_string();
            assert!(e.contains(want), "{e}");
        }
        assert!(read_viewpoints(&d.path().join("none.txt"))
            .unwrap_err()
            .to_string()
            .contains("cannot read"));
    }
}
