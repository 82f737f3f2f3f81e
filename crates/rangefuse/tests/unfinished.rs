//! `io::atomic::remove_unfinished`, which signal handlers call: in its own test binary
//! (its own process), since it removes every temporary of the process.

use rangefuse::io::atomic::{remove_unfinished, AtomicFile};

#[test]
fn unfinished_outputs_are_removed_and_finished_ones_kept() {
    let dir = tempfile::tempdir().unwrap();
    let done = dir.path().join("done.ply");
    let mut f = AtomicFile::create(&done).unwrap();
    f.write_all(b"complete").unwrap();
    f.commit().unwrap();
    let mut a = AtomicFile::create(&dir.path().join("a.ply")).unwrap();
    let mut b = AtomicFile::create(&dir.path().join("b.ply")).unwrap();
    a.write_all(b"half").unwrap();
    b.write_all(b"half").unwrap();
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
    assert_eq!(remove_unfinished(), 2);
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["done.ply"]);
    // The abandoned writers drop without error; nothing is left to remove.
    drop(a);
    drop(b);
    assert_eq!(remove_unfinished(), 0);
}
