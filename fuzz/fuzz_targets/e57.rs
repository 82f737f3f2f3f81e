//! The E57 reader on whole files: arbitrary logical bytes (header, binary sections,
//! XML) put into checksummed pages, so that mutations reach the compressed vectors and
//! the XML rather than stopping at a checksum. An error or scans, never a panic, a
//! hang or a huge allocation; both decoders run (the fast one, the crate's on a scan
//! it cannot decode).
#![no_main]

use libfuzzer_sys::fuzz_target;
use rangefuse_fuzz::e57_pages;

fuzz_target!(|data: &[u8]| {
    let file = e57_pages::paged(data);
    if let Ok(scans) = rangefuse::io::e57::parse_e57(&file, std::path::Path::new("fuzz.e57")) {
        rangefuse_fuzz::check_scans(&scans);
    }
});
