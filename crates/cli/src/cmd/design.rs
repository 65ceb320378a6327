//! `dss design`: the controllers of a description, in the paper's printed form.

use std::path::PathBuf;

use crate::common::{Overrides, load_config};

/// Design LSC/NLSC from the description's estimated linear models and print every transfer
/// function in the paper's form (monic denominator, descending powers of s).
///
/// Prints G0, G1, G2, Gu (eq. 17), K_dd, K_e, K_sigma_dd (eq. 18), K_sigma (eq. 9), the reduced
/// NLSC form, and each runtime filter's second-order sections at the configured sample time.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss design examples/enokida2016.toml\n  dss design examples/enokida2016-poor.toml --json > design.json\n  dss design examples/enokida2016.toml --set controller.beta=80 --set design.transfer.a=60"
)]
pub struct Args {
    /// The test description (TOML).
    pub config: PathBuf,
    /// Print one JSON object (keys G0, G1, G2, Gu, Gd, K_dd, K_e, K_sigma_dd, K_sigma, K_r as
    /// {"num": [...], "den": [...]}, descending powers, den[0] = 1; `discrete` holds the runtime
    /// filters as scipy-layout second-order sections).
    #[arg(long)]
    pub json: bool,
    /// Significant digits in the text output (the paper prints 4); 1 to 17, smaller values print
    /// one digit, larger ones 17 (all an f64 holds).
    #[arg(long, default_value_t = 4)]
    pub digits: usize,
    #[command(flatten)]
    pub overrides: Overrides,
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let cfg = load_config(&args.config, &args.overrides)?;
    let design = dss::simulation::design(&cfg)?;
    let discrete = design.discretise(cfg.sample_time)?;
    if args.json {
        let v = dss::design::design_json(&design, &discrete);
        outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        if let Some(t) = &cfg.title {
            outln!("{t}\n");
        }
        out!(
            "{}",
            dss::design::design_text(&design, &discrete, args.digits)
        );
    }
    Ok(crate::EXIT_OK)
}
