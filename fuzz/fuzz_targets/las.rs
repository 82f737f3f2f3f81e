//! The LAS / LAZ reader on arbitrary bytes (LAZ when the header's point format says
//! compressed, decoded by the `laz` crate): an error or a scan, never a panic, a hang
//! or a huge allocation.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(scan) = rangefuse::io::las::parse_las(data, std::path::Path::new("fuzz.las")) {
        rangefuse_fuzz::check_scans(std::slice::from_ref(&scan));
    }
});
