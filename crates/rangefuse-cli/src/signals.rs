//! SIGINT / SIGTERM (and SIGHUP): remove the temporaries of unfinished outputs, say so
//! in one line, exit non-zero. The one place that touches the `ctrlc` and `signal-hook`
//! crates.
//!
//! SIGXFSZ (a write beyond the file-size limit, `ulimit -f`) would kill the process
//! where it stands and leave the temporary of the output being written; with a handler
//! installed the write fails with EFBIG instead, and the output's error path removes the
//! temporary and says which file could not be written.

/// Exit code after a signal (128 + SIGINT, the shell convention).
pub const INTERRUPTED: i32 = 130;

/// Set by the handler before it removes anything: the command's own failure that the
/// removal may cause (a tile written into a folder that is gone) is then not printed,
/// so that the handler's line is the only one.
static SEEN: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// True once a signal's handler has started (it is about to exit the process).
pub fn interrupted() -> bool {
    SEEN.load(std::sync::atomic::Ordering::SeqCst)
}

/// Installs the handler for the process (once; later calls do nothing).
pub fn install() {
    #[cfg(unix)]
    {
        // The flag is never read: the handler only keeps the signal from killing.
        let seen = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let _ = signal_hook::flag::register(signal_hook::consts::SIGXFSZ, seen);
    }
    let _ = ctrlc::set_handler(|| {
        SEEN.store(true, std::sync::atomic::Ordering::SeqCst);
        let n = rangefuse::io::atomic::remove_unfinished();
        eprintln!(
            "\nerror: interrupted; {n} unfinished output{} removed",
            if n == 1 { "" } else { "s" }
        );
        std::process::exit(INTERRUPTED);
    });
}
