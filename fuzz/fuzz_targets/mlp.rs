//! The MeshLab project (`.mlp`) reader on arbitrary text: an error or an alignment
//! naming at least one mesh, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = std::path::Path::new("/nonexistent-rangefuse-fuzz/a.mlp");
    if let Ok(a) = rangefuse::io::mlp::parse_mlp(text, path) {
        assert!(!a.scans.is_empty());
        assert!(a
            .scans
            .iter()
            .all(|s| s.transform.m.iter().flatten().all(|v| v.is_finite())));
    }
});
