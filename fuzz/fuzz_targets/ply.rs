//! The PLY parser (ascii, binary little and big endian, range grids, faces) on
//! arbitrary bytes: an error or data, never a panic, a hang or a huge allocation.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::path::Path::new("fuzz.ply");
    if let Ok(d) = rangefuse::io::ply::parse_ply(data, path) {
        // Whatever parses must be consistent.
        let n = d.points.len();
        if let Some(g) = &d.grid {
            assert!(g.cells.iter().all(|&c| c == u32::MAX || (c as usize) < n));
        }
        assert!(d.faces.iter().flatten().all(|&i| (i as usize) < n));
        assert!(d.colors.as_ref().is_none_or(|c| c.len() == n));
    }
});
