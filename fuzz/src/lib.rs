//! What the fuzz targets and the seed writer (`examples/seeds.rs`) share: the E57 page
//! layer (so that fuzzed bytes reach the sections behind the checksums) and the
//! container the E57 XML target wraps its text in.

/// The E57 page layer: pages of 1024 bytes, 1020 of data and a CRC-32C (big-endian).
pub mod e57_pages {
    /// Bytes per page, checksum included (the only size the `e57` crate reads).
    pub const PAGE: usize = 1024;
    /// Data bytes per page.
    pub const DATA: usize = PAGE - 4;

    const fn table() -> [u32; 256] {
        let mut t = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    (c >> 1) ^ 0x82F6_3B78
                } else {
                    c >> 1
                };
                k += 1;
            }
            t[i] = c;
            i += 1;
        }
        t
    }
    static TABLE: [u32; 256] = table();

    /// CRC-32C (Castagnoli) of `data`.
    pub fn crc32c(data: &[u8]) -> u32 {
        !data.iter().fold(!0u32, |c, &b| {
            TABLE[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8)
        })
    }

    /// The physical bytes of `logical` ones: 1020-byte pages (the last one padded with
    /// zeros), each followed by its checksum.
    pub fn paged(logical: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(logical.len().div_ceil(DATA) * PAGE);
        for chunk in logical.chunks(DATA) {
            let start = out.len();
            out.extend_from_slice(chunk);
            out.resize(start + DATA, 0);
            let crc = crc32c(&out[start..]);
            out.extend_from_slice(&crc.to_be_bytes());
        }
        out
    }

    /// The logical bytes of `physical` ones: the checksums dropped (not checked), a
    /// partial last page kept as it is.
    pub fn unpaged(physical: &[u8]) -> Vec<u8> {
        physical
            .chunks(PAGE)
            .flat_map(|p| &p[..p.len().min(DATA)])
            .copied()
            .collect()
    }

    /// The physical offset of logical offset `at`.
    pub fn physical(at: usize) -> usize {
        at / DATA * PAGE + at % DATA
    }

    /// The logical offset of physical offset `at` (inside a page's data).
    pub fn logical(at: usize) -> usize {
        at / PAGE * DATA + (at % PAGE).min(DATA)
    }

    /// `(logical offset, length)` of the XML section named by the header of the
    /// logical bytes `file`, when the header is there.
    pub fn xml_section(file: &[u8]) -> Option<(usize, usize)> {
        let u = |k: usize| {
            file.get(k..k + 8)
                .map(|b| u64::from_le_bytes(b.try_into().unwrap()) as usize)
        };
        Some((logical(u(24)?), u(32)?))
    }

    /// The logical bytes of an E57 file whose XML section is `xml`, after `prefix`
    /// (the logical bytes of a file before its XML: header and binary sections); the
    /// header's lengths and XML offset are set to match.
    pub fn with_xml(prefix: &[u8], xml: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(prefix.len() + xml.len());
        out.extend_from_slice(prefix);
        out.resize(out.len().max(48), 0);
        let at = out.len();
        out.extend_from_slice(xml);
        let phys_len = out.len().div_ceil(DATA) * PAGE;
        out[16..24].copy_from_slice(&(phys_len as u64).to_le_bytes());
        out[24..32].copy_from_slice(&(physical(at) as u64).to_le_bytes());
        out[32..40].copy_from_slice(&(xml.len() as u64).to_le_bytes());
        out
    }
}

/// The E57 file whose binary sections the XML target puts its text after: the
/// scans of [`e57_template_scans`], written by `rangefuse::io::write_e57` (the writer
/// the tests use).
pub mod e57_template {
    use rangefuse::io::E57Scan;

    /// Three scans: doubles; scaled integers with intensity, rows and columns and index
    /// bounds; doubles with intensity and a pose.
    pub fn scans() -> Vec<E57Scan> {
        let pts = |n: usize, s: f64| -> Vec<[f64; 3]> {
            (0..n)
                .map(|i| [i as f64 * s, (i % 3) as f64 * s, 1.0 + (i % 5) as f64 * 0.1])
                .collect()
        };
        vec![
            E57Scan {
                name: "doubles".into(),
                points: pts(6, 0.5),
                rotation: [0.0, 0.0, 0.0, 1.0],
                ..Default::default()
            },
            E57Scan {
                name: "grid".into(),
                points: pts(6, 0.25),
                intensity: (0..6).map(|i| i as f32 / 6.0).collect(),
                row_column: (0..6).map(|i| [i / 3, i % 3]).collect(),
                rotation: [0.0, 0.0, 0.0, 1.0],
                grid_size: Some([2, 4]),
                step: Some(0.001),
                ..Default::default()
            },
            E57Scan {
                name: "posed".into(),
                points: pts(4, 2.0),
                intensity: vec![0.0, 0.5, 1.0, 0.25],
                rotation: [0.0, 0.0, 0.5f64.sqrt(), 0.5f64.sqrt()],
                translation: [10.0, -2.0, 0.5],
                ..Default::default()
            },
        ]
    }

    /// Writes `scans` to an E57 file in a temporary folder and returns its bytes.
    pub fn write(scans: &[E57Scan]) -> Vec<u8> {
        let dir = std::env::temp_dir().join(format!("rangefuse-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temporary folder");
        let path = dir.join("template.e57");
        rangefuse::io::write_e57(&path, scans).expect("write_e57");
        let bytes = std::fs::read(&path).expect("read back");
        let _ = std::fs::remove_dir_all(&dir);
        bytes
    }

    /// The logical bytes of the template before its XML, and its XML.
    pub fn parts() -> (Vec<u8>, Vec<u8>) {
        let logical = super::e57_pages::unpaged(&write(&scans()));
        let (at, len) = super::e57_pages::xml_section(&logical).expect("header");
        (logical[..at].to_vec(), logical[at..at + len].to_vec())
    }
}

/// Asserts what every scan a reader returns must satisfy: attributes and normals one
/// per point, grid cells indexing the points (each at most once), faces indexing them.
pub fn check_scans(scans: &[rangefuse::io::RawScan]) {
    for s in scans {
        let n = s.points.len();
        for (name, a) in &s.attributes {
            assert_eq!(a.len(), n, "attribute {name}");
        }
        if let Some(normals) = &s.normals {
            assert_eq!(normals.len(), n);
        }
        if let Some(colors) = &s.colors {
            assert_eq!(colors.len(), n, "colours");
        }
        if let Some(g) = &s.grid {
            assert_eq!(g.cells.len(), g.width * g.height);
            let mut seen = vec![false; n];
            for &c in &g.cells {
                if c != u32::MAX {
                    assert!((c as usize) < n, "cell {c} of {n} points");
                    assert!(!seen[c as usize], "point {c} in two cells");
                    seen[c as usize] = true;
                }
            }
        }
        assert!(s.faces.iter().flatten().all(|&i| (i as usize) < n));
    }
}
