//! The alignment parsers (Stanford `.conf`, MeshLab `.aln`, `.xf`) on arbitrary text:
//! the first byte picks the parser, the rest is the file.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let dir = std::path::Path::new("/nonexistent-rangefuse-fuzz");
    match which % 3 {
        0 => {
            let _ = rangefuse::io::parse_conf(text, &dir.join("a.conf"));
        }
        1 => {
            let _ = rangefuse::io::parse_aln(text, &dir.join("a.aln"));
        }
        _ => {
            let _ = rangefuse::io::parse_xf(text, &dir.join("a.xf"));
        }
    }
});
