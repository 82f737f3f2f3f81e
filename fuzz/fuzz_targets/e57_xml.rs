//! The E57 reader on arbitrary XML sections: the text is the XML of a file whose
//! header and binary sections are those of a template written by `write_e57` (see
//! `rangefuse_fuzz::e57_template`), so the XML's scans, prototypes, record counts,
//! offsets, poses and limits are all fuzzed against real compressed vectors.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use rangefuse_fuzz::{e57_pages, e57_template};

static PREFIX: OnceLock<Vec<u8>> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let prefix = PREFIX.get_or_init(|| e57_template::parts().0);
    let file = e57_pages::paged(&e57_pages::with_xml(prefix, data));
    if let Ok(scans) = rangefuse::io::e57::parse_e57(&file, std::path::Path::new("fuzz.e57")) {
        rangefuse_fuzz::check_scans(&scans);
    }
});
