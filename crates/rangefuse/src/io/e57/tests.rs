//! Tests of `e57.rs`, in their own file so that the source stays short and reads top to bottom.

use super::*;

fn same(a: &[RawScan], b: &[RawScan]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.len(), y.len());
        for (p, q) in x.points.iter().zip(&y.points) {
            assert_eq!(p.map(f64::to_bits), q.map(f64::to_bits), "{p:?} {q:?}");
        }
        assert_eq!(x.attributes.len(), y.attributes.len());
        for ((n, u), (m, v)) in x.attributes.iter().zip(&y.attributes) {
            assert_eq!(n, m);
            assert!(
                u.iter().zip(v).all(|(a, b)| a.to_bits() == b.to_bits()),
                "{n}"
            );
        }
        assert_eq!(x.grid, y.grid);
        assert_eq!(x.pose, y.pose);
        assert_eq!(x.colors, y.colors);
        assert_eq!(x.warnings, y.warnings);
    }
}

/// A file exercising every field type: spherical coordinates with invalid states,
/// a zero-bit field, 13-bit and 61-bit integers, a scaled-integer intensity with
/// its own invalid flag, and enough records for many packets.
fn write_odd(path: &Path, n: usize) {
    let int = |min, max| RecordDataType::Integer { min, max };
    let proto = vec![
        Record {
            name: RecordName::SphericalAzimuth,
            data_type: RecordDataType::Single {
                min: None,
                max: None,
            },
        },
        Record {
            name: RecordName::SphericalRange,
            data_type: RecordDataType::ScaledInteger {
                min: -(1 << 60),
                max: 1 << 60,
                scale: 1e-9,
                offset: 2.0,
            },
        },
        Record {
            name: RecordName::SphericalElevation,
            data_type: RecordDataType::Double {
                min: None,
                max: None,
            },
        },
        Record {
            name: RecordName::SphericalInvalidState,
            data_type: int(0, 2),
        },
        Record {
            name: RecordName::Intensity,
            data_type: RecordDataType::ScaledInteger {
                min: 0,
                max: 4095,
                scale: 0.5,
                offset: -3.0,
            },
        },
        Record {
            name: RecordName::IsIntensityInvalid,
            data_type: int(0, 1),
        },
        Record {
            name: RecordName::RowIndex,
            data_type: int(0, 5000),
        },
        Record {
            name: RecordName::ColumnIndex,
            data_type: int(7, 7),
        },
    ];
    let mut w = E57Writer::from_file(path, "odd").unwrap();
    let mut pc = w.add_pointcloud("odd-0", proto).unwrap();
    for i in 0..n {
        pc.add_point(vec![
            RecordValue::Single(i as f32 * 1e-3),
            RecordValue::ScaledInteger((i as i64 * 7919) % (1 << 40) - (1 << 39)),
            RecordValue::Double(0.3 - i as f64 * 1e-5),
            RecordValue::Integer(if i % 17 == 0 { 2 } else { 0 }),
            RecordValue::ScaledInteger((i * 37 % 4096) as i64),
            RecordValue::Integer((i % 5 == 0) as i64),
            RecordValue::Integer((i % 5001) as i64),
            RecordValue::Integer(7),
        ])
        .unwrap();
    }
    pc.finalize().unwrap();
    w.finalize().unwrap();
}

#[test]
fn fast_decoder_matches_the_crate_on_every_field_type() {
    let d = tempfile::tempdir().unwrap();
    let odd = d.path().join("odd.e57");
    write_odd(&odd, 30_011);
    let a = read_e57_with(&odd, Decoder::Fast).unwrap();
    let b = read_e57_with(&odd, Decoder::Crate).unwrap();
    assert_eq!(a[0].len(), 30_011 - 30_011usize.div_ceil(17));
    same(&a, &b);
    // The fast decoder did the work (no fallback): it decodes every record.
    {
        let file = &odd;
        let r = E57Reader::from_file(file).unwrap();
        let (pcs, page) = (r.pointclouds(), r.header().page_size);
        let logical = LogicalFile::new(std::fs::read(file).unwrap(), page).unwrap();
        let kinds: Vec<FieldKind> = pcs[0]
            .prototype
            .iter()
            .map(|r| field_kind(&r.data_type))
            .collect();
        let mut n = 0u64;
        e57_vector::decode(
            &logical,
            pcs[0].file_offset,
            pcs[0].records,
            &kinds,
            |_, k| n += k as u64,
        )
        .unwrap();
        assert_eq!(n, pcs[0].records);
    }
    assert!(a[0].grid.is_some());
    let scans: Vec<E57Scan> = (0..3)
        .map(|k| E57Scan {
            name: format!("s{k}"),
            points: (0..5000)
                .map(|i| [i as f64 * 0.01, k as f64, (i % 7) as f64 * 1e-3])
                .collect(),
            intensity: (0..5000).map(|i| (i % 100) as f32 / 100.0).collect(),
            row_column: (0..5000)
                .map(|i| [(i % 50) as u32, (i / 50) as u32])
                .collect(),
            rotation: [0.0, 0.0, 0.0, 1.0],
            translation: [1.0, 2.0, 3.0],
            step: (k == 1).then_some(1e-4),
            ..Default::default()
        })
        .collect();
    let p = d.path().join("plain.e57");
    write_e57(&p, &scans).unwrap();
    same(
        &read_e57_with(&p, Decoder::Fast).unwrap(),
        &read_e57_with(&p, Decoder::Crate).unwrap(),
    );
}

#[test]
fn a_damaged_page_falls_back_to_the_crate_which_names_the_error() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("odd.e57");
    write_odd(&p, 2000);
    let mut b = std::fs::read(&p).unwrap();
    b[1024 + 100] ^= 0xff;
    std::fs::write(&p, &b).unwrap();
    let e = read_e57(&p).unwrap_err().to_string();
    assert!(e.contains("odd.e57: data3D 0"), "{e}");
}

#[test]
fn a_record_count_beyond_the_file_reserves_nothing_for_it() {
    // Like the LAS count the fuzzer found: a scan announcing 10^12 records in a file
    // of a few kilobytes reserved memory for 2^26 of them (1.6 GB of points) before
    // decoding any.
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("a.e57");
    let scan = E57Scan {
        name: "a".into(),
        points: vec![[1.0, 2.0, 3.0]; 5],
        rotation: [0.0, 0.0, 0.0, 1.0],
        ..Default::default()
    };
    write_e57(&p, &[scan]).unwrap();
    let physical = std::fs::read(&p).unwrap();
    let mut logical: Vec<u8> = physical
        .chunks(1024)
        .flat_map(|c| &c[..1020])
        .copied()
        .collect();
    let at = |k: usize| u64::from_le_bytes(logical[k..k + 8].try_into().unwrap()) as usize;
    let (xml_at, xml_len) = (at(24) / 1024 * 1020 + at(24) % 1024, at(32));
    let xml = String::from_utf8(logical[xml_at..xml_at + xml_len].to_vec()).unwrap();
    let xml = xml.replace("recordCount=\"5\"", "recordCount=\"1000000000000\"");
    assert!(xml.contains("1000000000000"));
    logical.truncate(xml_at);
    logical.extend_from_slice(xml.as_bytes());
    logical[32..40].copy_from_slice(&(xml.len() as u64).to_le_bytes());
    let mut paged = Vec::new();
    for c in logical.chunks(1020) {
        let mut page = c.to_vec();
        page.resize(1020, 0);
        let crc = crc32c::crc32c(&page);
        paged.extend_from_slice(&page);
        paged.extend_from_slice(&crc.to_be_bytes());
    }
    let e = parse_e57(&paged, Path::new("count.e57"))
        .map(|s| s[0].len())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("count.e57: data3D 0 ('a'): "), "{e}");
}

/// Reads `path` with both decoders, checks they agree, and returns the fast one's.
fn read_both(path: &Path) -> Vec<RawScan> {
    let a = read_e57_with(path, Decoder::Fast).unwrap();
    same(&a, &read_e57_with(path, Decoder::Crate).unwrap());
    a
}

#[test]
fn colours_round_trip_through_the_writer() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("rgb.e57");
    let colors: Vec<[u8; 3]> = (0..2000)
        .map(|i| [(i % 256) as u8, (i / 8 % 256) as u8, 255 - (i % 251) as u8])
        .collect();
    let scans: Vec<E57Scan> = (0..2)
        .map(|k| E57Scan {
            name: format!("s{k}"),
            points: (0..2000)
                .map(|i| [i as f64 * 0.01, k as f64, 1.0])
                .collect(),
            intensity: (0..2000).map(|i| (i % 10) as f32 / 10.0).collect(),
            colors: if k == 0 { colors.clone() } else { Vec::new() },
            rotation: [0.0, 0.0, 0.0, 1.0],
            step: (k == 0).then_some(1e-4),
            ..Default::default()
        })
        .collect();
    write_e57(&p, &scans).unwrap();
    let back = read_both(&p);
    assert_eq!(back[0].colors.as_deref(), Some(&colors[..]));
    assert!(back[0].warnings.is_empty(), "{:?}", back[0].warnings);
    assert!(back[1].colors.is_none());
    let bad = E57Scan {
        colors: vec![[1, 2, 3]],
        ..scans[0].clone()
    };
    let e = write_e57(&d.path().join("bad.e57"), &[bad]).unwrap_err();
    assert!(e.to_string().contains("attribute lengths differ"), "{e}");
}

/// A scan of `values.len()` samples whose colour fields are of type `dt`, with the
/// colour limits `limits` and an `isColorInvalid` field when `invalid` is given.
fn write_colour_scan(
    path: &Path,
    dt: RecordDataType,
    limits: Option<e57::ColorLimits>,
    values: &[[RecordValue; 3]],
    invalid: Option<&[i64]>,
) {
    let mut proto = vec![
        Record {
            name: RecordName::CartesianX,
            data_type: RecordDataType::Double {
                min: None,
                max: None,
            },
        },
        Record {
            name: RecordName::CartesianY,
            data_type: RecordDataType::Double {
                min: None,
                max: None,
            },
        },
        Record {
            name: RecordName::CartesianZ,
            data_type: RecordDataType::Double {
                min: None,
                max: None,
            },
        },
    ];
    for name in [
        RecordName::ColorRed,
        RecordName::ColorGreen,
        RecordName::ColorBlue,
    ] {
        proto.push(Record {
            name,
            data_type: dt.clone(),
        });
    }
    if invalid.is_some() {
        proto.push(Record {
            name: RecordName::IsColorInvalid,
            data_type: RecordDataType::Integer { min: 0, max: 1 },
        });
    }
    let mut w = E57Writer::from_file(path, "colour").unwrap();
    let mut pc = w.add_pointcloud("colour-0", proto).unwrap();
    if limits.is_some() {
        pc.set_color_limits(limits);
    }
    for (i, v) in values.iter().enumerate() {
        let mut r = vec![
            RecordValue::Double(i as f64),
            RecordValue::Double(0.0),
            RecordValue::Double(1.0),
        ];
        r.extend(v.iter().cloned());
        if let Some(bad) = invalid {
            r.push(RecordValue::Integer(bad[i]));
        }
        pc.add_point(r).unwrap();
    }
    pc.finalize().unwrap();
    w.finalize().unwrap();
}

#[test]
fn colour_limits_then_the_field_type_scale_the_channels() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("c.e57");
    let int = |v: i64| RecordValue::Integer(v);
    // 12-bit fields whose colorLimits say the camera gave 10 bits: 1023 is full.
    let limits = |lo: RecordValue, hi: RecordValue| e57::ColorLimits {
        red_min: Some(lo.clone()),
        red_max: Some(hi.clone()),
        green_min: Some(lo.clone()),
        green_max: Some(hi.clone()),
        blue_min: Some(lo),
        blue_max: Some(hi),
    };
    let twelve = RecordDataType::Integer { min: 0, max: 4095 };
    write_colour_scan(
        &p,
        twelve.clone(),
        Some(limits(int(0), int(1023))),
        &[[int(0), int(1023), int(511)], [int(4), int(1000), int(512)]],
        None,
    );
    assert_eq!(
        read_both(&p)[0].colors.as_deref(),
        Some(&[[0, 255, 127], [1, 249, 128]][..])
    );
    // Without limits of their own, the crate's writer records the type's: 0..4095.
    write_colour_scan(&p, twelve, None, &[[int(4095), int(0), int(2048)]], None);
    assert_eq!(
        read_both(&p)[0].colors.as_deref(),
        Some(&[[255, 0, 128]][..])
    );
    // Scaled integers: the limits are raw values of the field's scale and offset.
    let scaled = RecordDataType::ScaledInteger {
        min: 0,
        max: 1000,
        scale: 0.001,
        offset: 0.0,
    };
    let raw = |v: i64| RecordValue::ScaledInteger(v);
    write_colour_scan(&p, scaled, None, &[[raw(1000), raw(500), raw(200)]], None);
    assert_eq!(
        read_both(&p)[0].colors.as_deref(),
        Some(&[[255, 128, 51]][..])
    );
    // Floats without limits are 0..1; with them, their range.
    let float = RecordDataType::Single {
        min: None,
        max: None,
    };
    let f = |v: f32| RecordValue::Single(v);
    write_colour_scan(&p, float.clone(), None, &[[f(1.0), f(0.5), f(0.0)]], None);
    assert_eq!(
        read_both(&p)[0].colors.as_deref(),
        Some(&[[255, 128, 0]][..])
    );
    write_colour_scan(
        &p,
        float,
        Some(limits(f(0.0), f(255.0))),
        &[[f(255.0), f(17.0), f(300.0)]],
        None,
    );
    let s = &read_both(&p)[0];
    assert_eq!(s.colors.as_deref(), Some(&[[255, 17, 255]][..]));
    assert_eq!(
        s.warnings,
        [format!(
            "{}: data3D 0 sample 0: 1 colour value(s) NaN or outside their range, clamped (first: blue 300, range 0..255)",
            p.display()
        )]
    );
}

#[test]
fn a_scan_with_samples_of_invalid_colour_keeps_no_colour() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("c.e57");
    let byte = RecordDataType::Integer { min: 0, max: 255 };
    let v: Vec<[RecordValue; 3]> = (0..3)
        .map(|i| [0, 1, 2].map(|k| RecordValue::Integer(i * 10 + k)))
        .collect();
    write_colour_scan(&p, byte.clone(), None, &v, Some(&[0, 0, 0]));
    assert_eq!(
        read_both(&p)[0].colors.as_deref(),
        Some(&[[0, 1, 2], [10, 11, 12], [20, 21, 22]][..])
    );
    write_colour_scan(&p, byte.clone(), None, &v, Some(&[0, 1, 0]));
    let s = &read_both(&p)[0];
    assert!(s.colors.is_none());
    assert_eq!(
        s.warnings,
        [format!(
            "{}: data3D 0: 1 of 3 samples have no colour (isColorInvalid); the scan's colours are not used",
            p.display()
        )]
    );
    write_colour_scan(&p, byte, None, &v, Some(&[1, 1, 1]));
    let s = &read_both(&p)[0];
    assert!(s.colors.is_none() && s.warnings.is_empty());
}
