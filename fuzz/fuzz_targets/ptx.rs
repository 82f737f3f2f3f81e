//! The PTX reader on arbitrary bytes: an error or scans, never a panic, a hang or a
//! huge allocation; what parses is consistent (grid cells index the points).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(scans) = rangefuse::io::ptx::parse_ptx(data, std::path::Path::new("fuzz.ptx")) {
        rangefuse_fuzz::check_scans(&scans);
    }
});
