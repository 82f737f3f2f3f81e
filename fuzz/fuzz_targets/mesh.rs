//! The OFF and OBJ mesh readers on arbitrary bytes: the first byte picks the reader.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let parsed = if which % 2 == 0 {
        rangefuse::io::off::parse_off(rest, std::path::Path::new("fuzz.off"))
    } else {
        rangefuse::io::obj::parse_obj(rest, std::path::Path::new("fuzz.obj"))
    };
    if let Ok(m) = parsed {
        let n = m.vertices.len();
        assert!(m.faces.iter().flatten().all(|&i| (i as usize) < n));
    }
});
