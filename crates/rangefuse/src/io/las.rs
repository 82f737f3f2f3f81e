//! ASPRS LAS and its compressed form LAZ: one scan per file. The one file that uses
//! the `las` crate (with its `laz` feature for LAZ, the LASzip format).
//!
//! Coordinates are the file's scaled integers with its scale and offset applied, in
//! f64 (georeferenced coordinates keep their precision through the scan set's
//! origin). Intensity (0..65535) is kept as the `intensity` attribute; airborne and
//! mobile scanners' intensities are not calibrated, so it is not used as a
//! confidence. A LAS file does not say where the scanner was: normals are estimated by
//! PCA and oriented by propagation. Records are decoded column by column from the
//! crate's raw point buffer.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use las::{Builder, Point, Reader, Writer};

use super::atomic::temp_beside;
use super::error::{LoadError, WriteError};
use super::raw_scan::RawScan;

/// Reads a LAS or LAZ file.
pub fn read_las(path: &Path) -> Result<RawScan, LoadError> {
    let fail = |location: &str, e: las::Error| {
        if let las::Error::Io(io) = &e {
            // The operating system's refusals are read errors; the rest is the content.
            if io.raw_os_error().is_some() {
                return LoadError::Read {
                    path: path.to_path_buf(),
                    source: std::io::Error::new(io.kind(), io.to_string()),
                };
            }
        }
        let msg = match &e {
            las::Error::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
                "file ends early (truncated)".to_string()
            }
            _ => e.to_string().replace(['\n', '\r'], " "),
        };
        LoadError::format(path, location, msg)
    };
    let run = || -> Result<RawScan, LoadError> {
        let mut reader = Reader::from_path(path).map_err(|e| fail("header", e))?;
        let n = reader.header().number_of_points();
        // In blocks of records into one reused buffer: the whole file's records at once
        // would be one more array as large as the file to allocate and fault in.
        const BLOCK: u64 = 1 << 20;
        let cap = usize::try_from(n).unwrap_or(usize::MAX).min(1 << 28);
        let mut points: Vec<[f64; 3]> = Vec::with_capacity(cap);
        let mut intensity: Vec<f32> = Vec::with_capacity(cap);
        let mut block = las::PointDataBuilder::new()
            .for_header(reader.header())
            .build();
        loop {
            let got = reader
                .fill_points(BLOCK, &mut block)
                .map_err(|e| fail("point records", e))?;
            if got == 0 {
                break;
            }
            let (x, y, z) = (block.x(), block.y(), block.z());
            points.extend(x.zip(y).zip(z).map(|((x, y), z)| [x, y, z]));
            intensity.extend(block.intensity().map(|i| i as f32));
        }
        if (points.len() as u64) < n {
            return Err(LoadError::format(
                path,
                "point records",
                format!(
                    "the header announces {n} points but the file holds {} (truncated)",
                    points.len()
                ),
            ));
        }
        let mut scan = RawScan::from_points(points);
        if intensity.iter().any(|&i| i != 0.0) {
            scan.attributes.push(("intensity".into(), intensity));
        }
        Ok(scan)
    };
    match catch_unwind(AssertUnwindSafe(run)) {
        Ok(r) => r,
        Err(_) => Err(LoadError::format(
            path,
            "file",
            "the LAS reader failed on this file (malformed data)",
        )),
    }
}

/// Writes points (and intensities, when not empty) as LAS 1.4, point format 0, or
/// LAZ when the extension is `.laz`. Coordinates are stored as integers of `step`
/// (for example 0.0001 for 0.1 mm) around the points' minimum. For tests, examples and
/// export; written to a temporary name and renamed when complete.
pub fn write_las(
    path: &Path,
    points: &[[f64; 3]],
    intensity: &[u16],
    step: f64,
) -> Result<(), WriteError> {
    let invalid = |message: String| WriteError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    if !intensity.is_empty() && intensity.len() != points.len() {
        return Err(invalid(format!(
            "{} intensities for {} points",
            intensity.len(),
            points.len()
        )));
    }
    let compressed = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("laz"));
    let mut b = Builder::from((1, 4));
    b.point_format.is_compressed = compressed;
    for k in 0..3 {
        let lo = points.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
        let t = las::Transform {
            scale: step,
            offset: if lo.is_finite() { lo.floor() } else { 0.0 },
        };
        match k {
            0 => b.transforms.x = t,
            1 => b.transforms.y = t,
            _ => b.transforms.z = t,
        }
    }
    let e = |e: las::Error| invalid(e.to_string());
    let header = b.into_header().map_err(e)?;
    let tmp = temp_beside(path, ".las.part")?;
    let file = tmp.reopen().map_err(|source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut w = Writer::new(std::io::BufWriter::new(file), header).map_err(e)?;
    for (i, p) in points.iter().enumerate() {
        w.write_point(Point {
            x: p[0],
            y: p[1],
            z: p[2],
            intensity: intensity.get(i).copied().unwrap_or(0),
            ..Default::default()
        })
        .map_err(e)?;
    }
    w.close().map_err(e)?;
    drop(w);
    tmp.persist(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn las_and_laz_round_trip_and_truncation() {
        let d = tempfile::tempdir().unwrap();
        let pts: Vec<[f64; 3]> = (0..500)
            .map(|i| {
                [
                    500_000.0 + i as f64 * 0.01,
                    4_000_000.0 + (i % 7) as f64,
                    12.5,
                ]
            })
            .collect();
        let inten: Vec<u16> = (0..500).map(|i| i as u16).collect();
        for name in ["a.las", "a.laz"] {
            let p = d.path().join(name);
            write_las(&p, &pts, &inten, 0.001).unwrap();
            let s = read_las(&p).unwrap();
            assert_eq!(s.len(), 500);
            for (a, b) in s.points.iter().zip(&pts) {
                for k in 0..3 {
                    assert!((a[k] - b[k]).abs() < 1e-3, "{a:?} {b:?}");
                }
            }
            assert_eq!(s.attributes[0].1[499], 499.0);
        }
        let p = d.path().join("a.las");
        let bytes = std::fs::read(&p).unwrap();
        let cut = d.path().join("cut.las");
        std::fs::write(&cut, &bytes[..bytes.len() - 100]).unwrap();
        let e = read_las(&cut).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}: point records:", cut.display())),
            "{e}"
        );
        std::fs::write(&cut, &bytes[..50]).unwrap();
        let e = read_las(&cut).unwrap_err().to_string();
        assert!(e.starts_with(&format!("{}: header:", cut.display())), "{e}");
    }
}
