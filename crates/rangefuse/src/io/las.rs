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
//!
//! **Colour.** The point formats with RGB (2, 3, 5, 7, 8, 10) give 8-bit colours. The
//! specification's channels are 16-bit, but many writers store 8-bit values in them
//! unscaled; so when no channel value of the file exceeds 255 the values are taken as
//! 8-bit ones, else as 16-bit ones scaled to 8 bits (`round(v / 257)`). This is what
//! CloudCompare's LAS reader does (its qLASIO plugin, `LasScalarFieldLoader::
//! handleRGBValue`, shifts by 8 bits only when a value exceeds 255), deciding here on
//! the whole file rather than the first coloured point. A file whose every RGB value
//! is 0 (a format with RGB its writer did not fill) has no colour, as CloudCompare's
//! reader ignores such default fields too.

use std::path::Path;

use las::{Builder, Point, Reader, Writer};

use super::atomic::temp_beside;
use super::error::{LoadError, WriteError};
use super::raw_scan::RawScan;

/// Reads a LAS or LAZ file.
pub fn read_las(path: &Path) -> Result<RawScan, LoadError> {
    let len = std::fs::metadata(path).map_or(u64::MAX, |m| m.len());
    if let Ok(mut f) = std::fs::File::open(path) {
        check_header(&mut f, len, path)?;
    }
    read_las_from(path, len, || Reader::from_path(path))
}

/// What the crates do not check before computing with the header of `file` (`len`
/// bytes): that the point records end within 64 bits (their end overflowed, a panic
/// in the `las` crate), that the extended records (EVLRs) end within the file (the
/// crate reserved what each announced), that a LAZ file's laszip record lists an item
/// (a panic in the `laz` crate) and that its chunk table announces no more chunks than
/// the file has bytes (the `laz` crate reserved 16 bytes a chunk for up to 2^32).
fn check_header(
    file: &mut (impl std::io::Read + std::io::Seek),
    len: u64,
    path: &Path,
) -> Result<(), LoadError> {
    use std::io::SeekFrom;
    let Ok(raw) = las::raw::Header::read_from(&mut *file) else {
        return Ok(()); // the crate reports what is wrong
    };
    let legacy = u64::from(raw.number_of_point_records);
    let n = match raw.large_file {
        Some(lf) if legacy == 0 => lf.number_of_point_records,
        _ => legacy,
    };
    let record = u64::from(raw.point_data_record_length);
    if n.checked_mul(record)
        .and_then(|b| b.checked_add(u64::from(raw.offset_to_point_data)))
        .is_none()
    {
        return Err(LoadError::format(
            path,
            "header",
            format!("{n} point records of {record} bytes do not fit in a file"),
        ));
    }
    if let Some(evlr) = raw.evlr.filter(|e| e.number_of_evlrs > 0) {
        // Each: 60 bytes of header (the data's length at byte 20), then the data.
        let mut pos = evlr.start_of_first_evlr;
        for k in 0..evlr.number_of_evlrs {
            let mut head = [0u8; 60];
            let data = file
                .seek(SeekFrom::Start(pos))
                .and_then(|_| file.read_exact(&mut head))
                .ok()
                .map(|_| u64::from_le_bytes(head[20..28].try_into().unwrap_or([0; 8])));
            match data.and_then(|d| pos.checked_add(60)?.checked_add(d)) {
                Some(end) if end <= len => pos = end,
                _ => {
                    return Err(LoadError::format(
                        path,
                        format!("EVLR {k}"),
                        format!(
                            "the record at byte {pos} runs past the end of the file ({len} bytes)"
                        ),
                    ))
                }
            }
        }
    }
    if raw.point_data_record_format & 0xc0 == 0 {
        return Ok(()); // not compressed
    }
    // The laszip record among the VLRs (54 bytes of header, the data's length at byte
    // 20): its number of items at byte 32 of the data.
    let mut pos = u64::from(raw.header_size);
    let mut laszip = None;
    for _ in 0..raw.number_of_variable_length_records.min(1 << 16) {
        let mut head = [0u8; 54 + 34];
        if file.seek(SeekFrom::Start(pos)).is_err() || file.read_exact(&mut head).is_err() {
            break;
        }
        let data = u16::from_le_bytes([head[20], head[21]]);
        if head[2..16].starts_with(b"laszip encoded") && head[18..20] == 22204u16.to_le_bytes() {
            if data >= 34 && head[54 + 32..54 + 34] == [0, 0] {
                return Err(LoadError::format(
                    path,
                    "LAZ record",
                    "the laszip record lists no compressed item",
                ));
            }
            laszip = Some((pos + 54, data));
            break;
        }
        pos += 54 + u64::from(data);
    }
    // The chunk table's offset is the first 8 bytes of the point data, else (-1, not
    // written) the last 8 of the file; the table starts with a version and the count.
    let mut at = |pos: SeekFrom, n: usize| -> Option<i64> {
        file.seek(pos).ok()?;
        let mut b = [0u8; 8];
        file.read_exact(&mut b[..n]).ok()?;
        Some(i64::from_le_bytes(b))
    };
    let start = i64::from(raw.offset_to_point_data);
    let table = match at(SeekFrom::Start(start as u64), 8) {
        Some(t) if t <= start => at(SeekFrom::End(-8), 8),
        t => t,
    };
    let Some(table) = table.filter(|&t| t > start) else {
        return Ok(());
    };
    let chunks = at(SeekFrom::Start(table as u64 + 4), 4).unwrap_or(0) as u64;
    if chunks > len {
        return Err(LoadError::format(
            path,
            "LAZ chunk table",
            format!("{chunks} chunks announced at byte {table}, in a file of {len} bytes"),
        ));
    }
    // Variable-size chunks: the table's point counts must cover the header's points
    // (the `laz` crate indexes past a table that is short of them).
    if let Some((at_data, size)) = laszip {
        let mut data = vec![0u8; usize::from(size)];
        let vlr = file
            .seek(SeekFrom::Start(at_data))
            .and_then(|_| file.read_exact(&mut data))
            .ok()
            .and_then(|()| laz::LazVlr::read_from(data.as_slice()).ok());
        if vlr.is_some_and(|v| v.uses_variable_size_chunks()) {
            let counted = file
                .seek(SeekFrom::Start(table as u64))
                .map(|_| ())
                .ok()
                // The crate's decoder panics on some corrupt tables: unreadable too.
                .and_then(|()| {
                    super::contain::contained(|| laz::laszip::ChunkTable::read(&mut *file, true))
                        .ok()
                        .and_then(Result::ok)
                })
                .map(|t| {
                    t.as_ref()
                        .iter()
                        .map(|e| e.point_count)
                        .fold(0u64, u64::saturating_add)
                });
            match counted {
                Some(c) if c >= n => {}
                Some(c) => {
                    return Err(LoadError::format(
                        path,
                        "LAZ chunk table",
                        format!("its chunks hold {c} points, the header announces {n}"),
                    ))
                }
                None => {
                    return Err(LoadError::format(path, "LAZ chunk table", "unreadable"));
                }
            }
        }
    }
    Ok(())
}

/// Reads LAS or LAZ bytes (the whole file); `path` only names the file in messages.
pub fn parse_las(bytes: &[u8], path: &Path) -> Result<RawScan, LoadError> {
    let len = bytes.len() as u64;
    check_header(&mut std::io::Cursor::new(bytes), len, path)?;
    let bytes = bytes.to_vec();
    read_las_from(path, len, move || Reader::new(std::io::Cursor::new(bytes)))
}

/// Reads the scan of the reader `open` gives, `path` naming it in errors and `len`
/// its size in bytes.
fn read_las_from(
    path: &Path,
    len: u64,
    open: impl FnOnce() -> las::Result<Reader>,
) -> Result<RawScan, LoadError> {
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
        let mut reader = open().map_err(|e| fail("header", e))?;
        let n = reader.header().number_of_points();
        // In blocks of records into one reused buffer: the whole file's records at once
        // would be one more array as large as the file to allocate and fault in.
        // 2^20 records, or fewer of 64 MiB in all when records are long (the crate
        // allocates the block's bytes: a corrupt record length asked for 11 GB).
        let record = u64::from(reader.header().point_format().len()).max(1);
        let block_len: u64 = ((1 << 26) / record).clamp(1, 1 << 20);
        // No more than the file's bytes: a record takes at least one (LAS 20, LAZ
        // less), so a header announcing more points than that reserves nothing for
        // them (the count is checked against the records once read).
        let cap = usize::try_from(n.min(len))
            .unwrap_or(usize::MAX)
            .min(1 << 28);
        let mut points: Vec<[f64; 3]> = Vec::with_capacity(cap);
        let mut intensity: Vec<f32> = Vec::with_capacity(cap);
        let mut rgb: Vec<[u16; 3]> = if reader.header().point_format().has_color {
            Vec::with_capacity(cap)
        } else {
            Vec::new()
        };
        let mut block = las::PointDataBuilder::new()
            .for_header(reader.header())
            .build();
        loop {
            let got = reader
                .fill_points(block_len, &mut block)
                .map_err(|e| fail("point records", e))?;
            if got == 0 {
                break;
            }
            let (x, y, z) = (block.x(), block.y(), block.z());
            points.extend(x.zip(y).zip(z).map(|((x, y), z)| [x, y, z]));
            intensity.extend(block.intensity().map(|i| i as f32));
            if let Some(c) = block.rgb() {
                rgb.extend(c.map(|(r, g, b)| [r, g, b]));
            }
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
        scan.colors = colors_of(&rgb);
        Ok(scan)
    };
    match super::contain::contained(run) {
        Ok(r) => r,
        Err(_) => Err(LoadError::format(
            path,
            "file",
            "the LAS reader failed on this file (malformed data)",
        )),
    }
}

/// The 8-bit colours of a file's RGB values (see the module docs); `None` when it
/// has none or they are all 0.
fn colors_of(rgb: &[[u16; 3]]) -> Option<Vec<[u8; 3]>> {
    let max = rgb.iter().flatten().copied().max().unwrap_or(0);
    if max == 0 {
        return None;
    }
    Some(if max <= 255 {
        rgb.iter().map(|c| c.map(|v| v as u8)).collect()
    } else {
        // round(v * 255 / 65535) = round(v / 257) in integers (never a tie: 257 is
        // odd), as io/color.rs's 16-bit channel scales.
        rgb.iter()
            .map(|c| c.map(|v| ((u32::from(v) * 255 + 32767) / 65535) as u8))
            .collect()
    })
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
    write_las_colored(path, points, intensity, &[], step)
}

/// [`write_las`] with RGB colours (16-bit channels as the file stores them, one per
/// point, or empty for none), in point format 2 when there are colours.
pub fn write_las_colored(
    path: &Path,
    points: &[[f64; 3]],
    intensity: &[u16],
    rgb: &[[u16; 3]],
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
    if !rgb.is_empty() && rgb.len() != points.len() {
        return Err(invalid(format!(
            "{} colours for {} points",
            rgb.len(),
            points.len()
        )));
    }
    let compressed = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("laz"));
    let mut b = Builder::from((1, 4));
    if !rgb.is_empty() {
        b.point_format = las::point::Format::new(2).map_err(|e| invalid(e.to_string()))?;
    }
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
            color: rgb.get(i).map(|c| las::Color::new(c[0], c[1], c[2])),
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

    /// The fuzzer's input whose variable-size chunk table holds fewer points than the
    /// header announces (the `laz` crate indexed past the table): an error before the
    /// crate reads it.
    #[test]
    fn a_laz_chunk_table_short_of_the_points_is_an_error() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fuzz/known-crashes/las/crash-353694b4661abf3596a9d3a30254d5517ebebc36");
        let bytes = std::fs::read(&p).unwrap();
        let e = check_header(&mut std::io::Cursor::new(&bytes), bytes.len() as u64, &p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("LAZ chunk table"), "{e}");
        assert!(parse_las(&bytes, &p).is_err());
    }

    #[test]
    fn a_laz_whose_chunk_table_panics_the_decoder_is_one_error() {
        // Found by fuzzing: corrupt arithmetic-coded chunk tables make the laz crate
        // index past its decoder table, the first inside LasZipDecompressor::new (the
        // crates' reading), the second inside the check of the table's points before.
        for (name, says) in [
            (
                "crash-89eaee26ccc460284c46d8251eb98e6f04607e85",
                "the LAS reader failed on this file (malformed data)",
            ),
            (
                "crash-0c9ee1bf97de5b4e0c3d123f22e8584064a721de",
                "LAZ chunk table: unreadable",
            ),
        ] {
            let p = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../fuzz/known-crashes/las")
                .join(name);
            let bytes = std::fs::read(&p).unwrap();
            let e = parse_las(&bytes, &p).unwrap_err().to_string();
            assert!(e.ends_with(says), "{e}");
            assert_eq!(e.lines().count(), 1);
        }
    }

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
        // A header announcing 2^40 points in a file of a few kilobytes: an error, not
        // a reservation of terabytes (found by fuzzing: 6 GB were reserved).
        let mut huge = bytes.clone();
        huge[107..111].copy_from_slice(&u32::MAX.to_le_bytes());
        huge[247..255].copy_from_slice(&(1u64 << 40).to_le_bytes());
        let e = parse_las(&huge, Path::new("huge.las"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("huge.las: point records: file ends early (truncated)"),
            "{e}"
        );
        // Found by fuzzing: 2^40 records of 65535 bytes (their end overflowed in the
        // crate), and records of 11264 bytes (a block of 2^20 of them was 11 GB).
        let mut over = bytes.clone();
        over[105..107].copy_from_slice(&u16::MAX.to_le_bytes());
        over[107..111].copy_from_slice(&0u32.to_le_bytes());
        over[247..255].copy_from_slice(&(1u64 << 60).to_le_bytes());
        let e = parse_las(&over, Path::new("over.las"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "over.las: header: 1152921504606846976 point records of 65535 bytes do not fit in a file"
        );
        let mut long = bytes.clone();
        long[105..107].copy_from_slice(&11264u16.to_le_bytes());
        let e = parse_las(&long, Path::new("long.las"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("long.las: "), "{e}");
        // Found by fuzzing: a LAZ chunk table announcing 2^32 - 1 chunks (the `laz`
        // crate reserved 64 GB for them).
        let laz = std::fs::read(d.path().join("a.laz")).unwrap();
        let start = u32::from_le_bytes(laz[96..100].try_into().unwrap()) as usize;
        let table = i64::from_le_bytes(laz[start..start + 8].try_into().unwrap()) as usize;
        let mut chunks = laz.clone();
        chunks[table + 4..table + 8].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = parse_las(&chunks, Path::new("c.laz"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!(
                "c.laz: LAZ chunk table: 4294967295 chunks announced at byte {table}, in a file of {} bytes",
                laz.len()
            )
        );
        // Found by fuzzing: an EVLR announcing more bytes than the file has (reserved
        // by the crate, a capacity overflow), and a laszip record of no item (a panic
        // in the `laz` crate).
        let mut evlr = bytes.clone();
        evlr[235..243].copy_from_slice(&(bytes.len() as u64 - 10).to_le_bytes());
        evlr[243..247].copy_from_slice(&1u32.to_le_bytes());
        let e = parse_las(&evlr, Path::new("e.las"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!(
                "e.las: EVLR 0: the record at byte {} runs past the end of the file ({} bytes)",
                bytes.len() - 10,
                bytes.len()
            )
        );
        let vlr = u16::from_le_bytes([laz[94], laz[95]]) as usize;
        assert!(laz[vlr + 2..vlr + 18].starts_with(b"laszip encoded"));
        let mut items = laz.clone();
        items[vlr + 54 + 32..vlr + 54 + 34].copy_from_slice(&[0, 0]);
        let e = parse_las(&items, Path::new("i.laz"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "i.laz: LAZ record: the laszip record lists no compressed item"
        );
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

    #[test]
    fn rgb_is_read_as_8_bits_whether_the_file_stores_8_or_16() {
        let d = tempfile::tempdir().unwrap();
        let pts: Vec<[f64; 3]> = (0..4).map(|i| [i as f64, 0.0, 1.0]).collect();
        let inten = [0u16; 4];
        for name in ["c.las", "c.laz"] {
            let p = d.path().join(name);
            // 16-bit channels, as the specification has them: scaled.
            let wide = [
                [65535, 0, 25700],
                [257, 128, 129],
                [32896, 32767, 65280],
                [0; 3],
            ];
            write_las_colored(&p, &pts, &inten, &wide, 0.001).unwrap();
            let s = read_las(&p).unwrap();
            assert_eq!(
                s.colors.as_deref(),
                Some(&[[255, 0, 100], [1, 0, 1], [128, 127, 254], [0, 0, 0]][..]),
                "{name}"
            );
            // 8-bit values in the 16-bit fields (no value above 255): taken as they are.
            let narrow = [[255, 0, 100], [1, 2, 3], [128, 64, 32], [0; 3]];
            write_las_colored(&p, &pts, &inten, &narrow, 0.001).unwrap();
            let s = read_las(&p).unwrap();
            let want: Vec<[u8; 3]> = narrow.iter().map(|c| c.map(|v| v as u8)).collect();
            assert_eq!(s.colors.as_deref(), Some(&want[..]), "{name}");
            // A format with RGB left all 0: no colour. A format without: none either.
            write_las_colored(&p, &pts, &inten, &[[0; 3]; 4], 0.001).unwrap();
            assert!(read_las(&p).unwrap().colors.is_none());
            write_las(&p, &pts, &inten, 0.001).unwrap();
            assert!(read_las(&p).unwrap().colors.is_none());
        }
        let e = write_las_colored(&d.path().join("x.las"), &pts, &[], &[[1, 2, 3]], 0.001)
            .unwrap_err()
            .to_string();
        assert!(e.ends_with("1 colours for 4 points"), "{e}");
    }
}
