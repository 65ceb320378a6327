//! `dss simulate`: one virtual substructured test.

use std::path::PathBuf;

use crate::common::{MotionArgs, Overrides, load_config, progress_bar};

/// Run a substructured test against the virtual rig, offline and faster than real time.
///
/// Writes DIR/timeseries.csv (every channel, units in the header), DIR/summary.json (verdict,
/// max |e|, J1-J3, peaks, the monolithic reference) and figures (time-history.png/svg,
/// hysteresis.png/svg). Exit status 3 if the test diverged. The monolithic reference never
/// changes the exit status: if it fails, summary.json says so (reference.status = "failed",
/// failed_at_s, reason) and a warning names the [reference] key to change.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss simulate examples/enokida2016.toml\n  dss simulate examples/enokida2016-poor.toml --scheme lsc --out out/lsc-poor\n  dss simulate examples/enokida2016.toml --ground-motion ../shared/ground-motions/kobe.txt --column 1 --units cm/s2 --scale 0.3\n  dss simulate examples/enokida2016.toml --set rig.delay=0.010 --set controller.beta=60"
)]
pub struct Args {
    /// The test description (TOML).
    pub config: PathBuf,
    /// Override the description's scheme.
    #[arg(long, value_parser = ["hs", "lsc", "nlsc"])]
    pub scheme: Option<String>,
    #[command(flatten)]
    pub motion: MotionArgs,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Output directory.
    #[arg(long, default_value = "out/simulate", value_name = "DIR")]
    pub out: PathBuf,
    /// Do not draw figures.
    #[arg(long)]
    pub no_plots: bool,
    /// No progress bar, only the final line.
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let mut overrides = args.overrides.clone();
    if let Some(s) = &args.scheme {
        overrides.set.push(format!("controller.scheme={s}"));
    }
    let mut cfg = load_config(&args.config, &overrides)?;
    if let Some(spec) = args.motion.spec()? {
        cfg.ground_motion = spec;
    }
    let n = (cfg.duration.unwrap_or(40.0) / cfg.sample_time) as u64;
    let pb = progress_bar(args.quiet, n, cfg.controller.scheme.name());
    let sim = dss::simulate(&cfg, &mut |k, total| {
        pb.set_length(total as u64);
        pb.set_position(k as u64);
    })?;
    pb.finish_and_clear();
    let files = dss::output::write_all(&sim, &args.out, !args.no_plots)?;
    let s = &sim.summary;
    println!("{}", dss::simulation::one_line(s));
    if let Some(f) = &sim.reference_failure {
        eprintln!("warning: {}", f.reason);
    }
    if !args.quiet {
        for f in files {
            println!("  wrote {}", f.display());
        }
    }
    Ok(if s.stable {
        crate::EXIT_OK
    } else {
        crate::EXIT_UNSTABLE
    })
}
