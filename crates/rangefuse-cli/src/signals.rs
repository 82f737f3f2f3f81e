//! SIGINT / SIGTERM (and SIGHUP): remove the temporaries of unfinished outputs, say so
//! in one line, exit non-zero. The one place that touches the `ctrlc` crate.

/// Exit code after a signal (128 + SIGINT, the shell convention).
pub const INTERRUPTED: i32 = 130;

/// Installs the handler for the process (once; later calls do nothing).
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        let n = rangefuse::io::atomic::remove_unfinished();
        eprintln!(
            "\nerror: interrupted; {n} unfinished output{} removed",
            if n == 1 { "" } else { "s" }
        );
        std::process::exit(INTERRUPTED);
    });
}
