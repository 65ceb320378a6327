//! `dss`: the command-line front end. It parses arguments, loads files, calls the library and
//! prints; all numerics live in the library crates.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[macro_use]
mod common;
mod cmd;

/// Exit status: the command did its job (and the test, if any, was stable).
pub const EXIT_OK: u8 = 0;
/// Exit status: bad input, unreadable file, or an internal error (the message says which).
pub const EXIT_ERROR: u8 = 1;
/// Exit status: wrong command-line usage (clap's convention).
pub const EXIT_USAGE: u8 = 2;
/// Exit status: the test ran but was unstable (diverged and was stopped).
pub const EXIT_UNSTABLE: u8 = 3;
/// Exit status: a real-time test was aborted by a safety interlock, a fault or Ctrl-C.
pub const EXIT_ABORTED: u8 = 4;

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
    after_help = "EXIT STATUS:\n  0  success (and the test, if one ran, was stable)\n  1  bad input, unreadable file or internal error\n  2  wrong command-line usage\n  3  the test ran but was unstable (diverged and was stopped)\n  4  a real-time test was aborted (safety interlock, fault, Ctrl-C)\n\n\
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
