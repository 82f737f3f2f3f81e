//! The XYZ / PTS reader on arbitrary bytes: an error or scans, never a panic, a hang
//! or a huge allocation; what parses is consistent.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(scans) = rangefuse::io::xyz::parse_xyz(data, std::path::Path::new("fuzz.xyz")) {
        rangefuse_fuzz::check_scans(&scans);
    }
});
