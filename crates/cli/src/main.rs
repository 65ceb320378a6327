//! `dss`: the command-line front end. It parses arguments, loads files, calls the library and
//! prints; all numerics live in the library crates.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[macro_use]
mod common;
mod cmd;

// The exit status of a test is its outcome's (`dss::outcome::exit`, `Outcome::exit_status`).
/// Exit status: the command did its job (and the test, if any, completed).
pub const EXIT_OK: u8 = dss::outcome::exit::OK;
/// Exit status: bad input, unreadable file, or an internal error (the message says which).
pub const EXIT_ERROR: u8 = dss::outcome::exit::ERROR;
/// Exit status: wrong command-line usage (clap's convention).
pub const EXIT_USAGE: u8 = dss::outcome::exit::USAGE;

#[derive(Parser)]
#[command(
    name = "dss",
    version,
    about = "Design, rehearse, run and analyse real-time dynamic substructuring tests",
    long_about = "dss designs substructuring controllers (LSC, NLSC, HS baselines) from linear models \
of the substructures, rehearses the test against a virtual rig faster than real time, runs it in \
real time against a rig over a network link, and analyses the results.\n\n\
A test is described by one TOML file (SI units); see examples/enokida2016.toml, the reference \
paper's test. Every value can be overridden from the command line with --set key.path=value.",
    after_help = "EXIT STATUS (a test's status is its outcome's, summary.json \"outcome.kind\"):\n  0  success; the test, if one ran, completed (completed)\n  1  bad input, unreadable file, internal error, or a failed dry run\n  2  wrong command-line usage\n  3  the test diverged or lost tracking and was stopped (diverged, tracking-lost)\n  4  the test was aborted or stopped on a sensor fault (aborted, sensor-fault)\n  5  the test was stopped at the rig's stroke or force limit (rig-limit)\n\n\
dss analyze stability exits 3 when the loop of the description's own scheme is unstable.\n\n\
A completed test may carry remarks (summary.json \"remarks\"): linearly-unstable, \
bounded-by-hysteresis, far-from-reference; they do not change the exit status.\n\n\
EXAMPLES:\n  dss design examples/enokida2016.toml            print K_dd, K_e, K_sigma_dd in the paper's form\n  dss simulate examples/enokida2016.toml          virtual test with the built-in ground motion\n  dss simulate examples/enokida2016-poor.toml --scheme lsc\n  dss reproduce --out results                     the paper's four tests plus HS"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Design(cmd::design::Args),
    Simulate(cmd::simulate::Args),
    Reproduce(cmd::reproduce::Args),
    Analyze(cmd::analyze::Args),
    Sweep(cmd::sweep::Args),
    Identify(cmd::identify::Args),
    Rig(cmd::rig::Args),
    Run(cmd::run::Args),
    Benchmark(cmd::benchmark::Args),
    Tune(cmd::tune::Args),
}

/// The error and its causes, each cause only where its text is not already part of the message
/// (the library's errors often embed their source's text).
fn describe(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !out.contains(&text) {
            if !out.is_empty() {
                out.push_str(": ");
            }
            out.push_str(&text);
        }
    }
    out
}

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`dss design … | head`) instead of panicking in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { EXIT_USAGE } else { EXIT_OK });
        }
    };
    let result = match cli.command {
        Command::Design(a) => cmd::design::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Reproduce(a) => cmd::reproduce::run(a),
        Command::Analyze(a) => cmd::analyze::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::Identify(a) => cmd::identify::run(a),
        Command::Rig(a) => cmd::rig::run(a),
        Command::Run(a) => cmd::run::run(a),
        Command::Benchmark(a) => cmd::benchmark::run(a),
        Command::Tune(a) => cmd::tune::run(a),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {}", describe(&e));
            ExitCode::from(if common::is_usage_error(&e) {
                EXIT_USAGE
            } else {
                EXIT_ERROR
            })
        }
    }
}
