//! `dss rig ...`: the virtual rig as a program of its own.

use clap::Subcommand;

/// The virtual rig: serve it over UDP for real-time tests, or run the identification test on it.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: RigCommand,
}

#[derive(Subcommand, Debug)]
pub enum RigCommand {
    Serve(Box<super::rig_serve::Args>),
    IdentifyTest(super::rig_identify::Args),
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    match args.command {
        RigCommand::Serve(a) => super::rig_serve::run(*a),
        RigCommand::IdentifyTest(a) => super::rig_identify::run(a),
    }
}
