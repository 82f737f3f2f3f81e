//! What the benchmarks share: where the bunny scans are.

use std::path::{Path, PathBuf};

/// `$RANGEFUSE_BUNNY_CONF` when set, else the repository's copy, else the shared data
/// folder beside the repository; `Err` says what was looked for.
pub fn bunny_conf() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("RANGEFUSE_BUNNY_CONF").map(PathBuf::from) {
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!(
                "RANGEFUSE_BUNNY_CONF {}: no such file",
                p.display()
            ))
        };
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let tried = [
        repo.join("data/bunny/bun.conf"),
        repo.join("../shared/data/stanford-bunny-range/bun.conf"),
    ];
    tried.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
        format!(
            "no bunny data set at {} or {} (set RANGEFUSE_BUNNY_CONF)",
            tried[0].display(),
            tried[1].display()
        )
    })
}
