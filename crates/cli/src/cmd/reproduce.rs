//! `dss reproduce`: the reference paper's four tests plus HS.

use std::path::PathBuf;

use dss_analysis::reproduce::{ReproduceOptions, reproduce};

use crate::common::{MotionArgs, OutputArgs, Overrides, claim_out, finish_out, progress_bar};

/// The paper's scaling of the Kobe record (section 2.3: "scaled to 30 % of the original").
const PAPER_SCALE: f64 = 0.3;

/// Reproduce Enokida, Stoten & Kajiwara (2016), section 2.3: LSC and NLSC with accurate and with
/// ten-times-poor estimates of the physical substructure (Figs. 5-8), plus HS as a baseline, on
/// the virtual rig with the paper's parameters.
///
/// Writes DIR/results.json (keyed lsc-accurate, nlsc-accurate, lsc-poor, nlsc-poor, hs; each a
/// summary as `dss simulate` writes, with the outcome and the linear verdict of its loop),
/// DIR/report.md (a table beside the paper's results, with explanations where they differ) and
/// each test's figures.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss reproduce --out results\n  dss reproduce --ground-motion ../shared/ground-motions/kobe.txt --out results-kobe\n\nWith --ground-motion the record is scaled by 0.3 (the paper's Kobe ×0.3) unless --scale says otherwise."
)]
pub struct Args {
    /// The record and how to read it (the paper: JMA Kobe N-S, first column of kobe.txt, cm/s²).
    /// Default: the built-in synthetic motion. A record is scaled by 0.3 (the paper's Kobe ×0.3)
    /// unless --scale says otherwise.
    #[command(flatten)]
    pub motion: MotionArgs,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Output directory.
    #[arg(long, default_value = "out/reproduce", value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Also write DIR/report.html: one self-contained interactive page (zoomable figures,
    /// hover values, the report's tables) that opens offline from file:// with no other file.
    #[arg(long)]
    pub html: bool,
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let mut ground_motion = args.motion.spec()?;
    if let Some(g) = ground_motion.as_mut() {
        g.scale.get_or_insert(PAPER_SCALE);
    }
    let opts = ReproduceOptions {
        ground_motion,
        overrides: args.overrides.set.clone(),
    };
    let out = claim_out(&args.out, "reproduce", &[], args.output.force())?;
    let result = reproduce_into(&args, &opts);
    finish_out(&out, false);
    result
}

fn reproduce_into(args: &Args, opts: &ReproduceOptions) -> anyhow::Result<u8> {
    let pb = progress_bar(args.output.quiet, 5, "reproduce");
    let rep = reproduce(opts, &|k, _| pb.set_position(k as u64))?;
    pb.finish_and_clear();
    let mut files = rep.write(&args.out, args.output.figures())?;
    if args.html {
        files.push(rep.html_report().write(&args.out.join("report.html"))?);
    }
    for (case, sim) in &rep.runs {
        outln!(
            "{:<14} {}",
            case.name,
            dss::simulation::one_line(&sim.summary)
        );
    }
    if !args.output.quiet {
        outln!("wrote {} files to {}", files.len(), args.out.display());
    }
    Ok(crate::EXIT_OK)
}
