//! `dss tune`: choose β, b and the properness corner from the sampled loop's margins.

use std::path::PathBuf;

use anyhow::Context;
use dss::TestConfig;

use crate::common::Overrides;

/// Choose the error loop's β, b (and the properness corner where the transfer system needs one)
/// for the description's plant: among the candidates of a grid, the one with the largest predicted
/// tracking bandwidth (where the sampled loop's sensitivity reaches 1/√2) whose sampled loop keeps
/// the delay margin and the gain margin of `[tune]` for the nominal plant and for every perturbed
/// plant drawn from `[uncertainty]`. Prints the choice, the binding constraint and the table of
/// candidates (or one JSON object). `beta = "auto"` in a description makes every command do this
/// before it builds the test.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "TARGETS (the description's [tune] table, or --set tune.KEY=VALUE):\n  delay_margin   s, default 1e-3: bounded for every delay in [tau, tau + delay_margin]\n  gain_margin    factor > 1, default 2 (6 dB): bounded for every gain factor in [1/g, g]\n  trials         perturbed plants from [uncertainty], default 20 (0: nominal only)\n  beta_min, beta_max, points   the beta grid, default 10 1/s .. pi/(4T), 24 points\n  b_ratios       b/beta candidates, default [0.125, 0.25, 0.5] (a given controller.b is kept)\n  corner_ratios  corner/beta candidates, default [5, 10, 20] (only where a properness stage is used)\n\nEXAMPLES:\n  dss tune examples/enokida2016.toml\n  dss tune examples/enokida2016.toml --scheme nlsc --json > tune.json\n  dss tune examples/enokida2016.toml --set tune.delay_margin=2e-3 --set tune.gain_margin=3"
)]
pub struct Args {
    /// The test description (TOML).
    pub config: PathBuf,
    /// The scheme to tune (default: the description's; LSC for HS).
    #[arg(long, value_parser = ["lsc", "nlsc"])]
    pub scheme: Option<String>,
    /// Print one JSON object (targets, candidates, chosen index, binding constraint, margins).
    #[arg(long)]
    pub json: bool,
    /// Write the description with the choice filled in to this file.
    #[arg(long)]
    pub write: Option<PathBuf>,
    #[command(flatten)]
    pub overrides: Overrides,
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let mut cfg = TestConfig::load(&args.config, &args.overrides.set)?;
    let scheme = match args.scheme.as_deref() {
        Some(s) => Some(s.parse::<dss::Scheme>().map_err(anyhow::Error::msg)?),
        None => None,
    };
    let targets = dss_analysis::tune::Targets::from_table(cfg.tune.as_ref(), cfg.sample_time)?;
    let plants = dss_analysis::tune::plants(&cfg, targets.trials)?;
    let kind = dss_analysis::tune::kind_for(&cfg, scheme);
    let report = dss_analysis::tune::tune(&plants, kind, &targets)?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        out!("{}", dss_analysis::tune::report_text(&report));
    }
    if report.chosen.is_none() {
        // No candidate meets the targets: the message says which constraint failed.
        dss_analysis::tune::apply(&mut cfg, &report)?;
    }
    if let Some(path) = &args.write {
        dss_analysis::tune::apply(&mut cfg, &report)?;
        let text = toml::to_string(&cfg)?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(crate::EXIT_OK)
}
