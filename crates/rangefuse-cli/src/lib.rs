//! The `rangefuse` command line: argument parsing, progress bars, reports. The work is
//! done by the `rangefuse` library; this crate only drives it and prints.

pub mod align;
pub mod args;
pub mod compare;
pub mod flags;
pub mod html_report;
pub mod info;
pub mod inputs;
pub mod options;
pub mod perturb;
pub mod pose_names;
pub mod progress;
pub mod reconstruct;
pub mod render;
pub mod report;
pub mod signals;
pub mod simulate;
pub mod tiles;
pub mod weights;

use std::ffi::OsString;
use std::io::Write;

use clap::Parser;

pub use args::{Cli, Command};

/// Parses `args` (program name first) and runs the command, printing to stdout and
/// stderr. Returns the process exit code: 0 on success, 1 when the command failed
/// (one line on stderr says why), 2 for a usage error.
pub fn run<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    signals::install();
    // Unlocked handles: the signal handler's thread must be able to write its line.
    let mut out = std::io::stdout();
    let mut err = std::io::stderr();
    run_with(args, &mut out, &mut err)
}

/// [`run`] with explicit output streams (used by tests).
pub fn run_with<I, T>(args: I, out: &mut dyn Write, err: &mut dyn Write) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let text = e.render().to_string();
            if code == 0 {
                let _ = write!(out, "{text}");
            } else {
                let _ = write!(err, "{text}");
            }
            return code;
        }
    };
    let threads = cli.threads.unwrap_or(0);
    // The command runs on its own thread pool; its report is gathered and printed when
    // it returns (progress bars draw live on stderr meanwhile).
    let mut obuf: Vec<u8> = Vec::new();
    let mut ebuf: Vec<u8> = Vec::new();
    let result =
        rangefuse::parallel::with_threads(threads, || dispatch(&cli, &mut obuf, &mut ebuf));
    if signals::interrupted() {
        // The handler is removing the temporaries and exits with its own line; what the
        // command says now (a failure the removal caused) would be a second one.
        loop {
            std::thread::park();
        }
    }
    let _ = out.write_all(&obuf);
    let _ = err.write_all(&ebuf);
    match result {
        Ok(()) => 0,
        Err(e) => {
            // One line: the error and its causes, joined.
            // Parameters named by the library are written as flags.
            let mut line = flags::message(e.as_ref());
            for cause in e.chain().skip(1) {
                // An error whose message already quotes its cause (the system's reason
                // in "x: cannot read: <reason>") is not followed by it again.
                let m = flags::message(cause);
                if !line.contains(&m) {
                    line.push_str(": ");
                    line.push_str(&m);
                }
            }
            let _ = writeln!(err, "error: {line}");
            1
        }
    }
}

fn dispatch(cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> anyhow::Result<()> {
    match &cli.command {
        Command::Info(a) => info::run(a, cli, out, err),
        Command::Weights(a) => weights::run(a, cli, out, err),
        Command::Reconstruct(a) => reconstruct::run(a, cli, out, err),
        Command::Perturb(a) => perturb::run(a, cli, out, err),
        Command::Align(a) => align::run(a, cli, out, err),
        Command::Plan(a) => tiles::run_plan(
            a,
            options::options(&a.params, a.align.as_deref(), Some(&a.align_options))?,
            cli,
            out,
            err,
        ),
        Command::Tile(a) => tiles::run_tile(a, cli, out, err),
        Command::Merge(a) => tiles::run_merge(a, cli, out, err),
        Command::Simulate(a) => simulate::run(a, cli, out, err),
        Command::Compare(a) => compare::run(a, cli, out, err),
        Command::Render(a) => render::run(a, cli, out, err),
    }
}
