//! `dss analyze`: linear stability analysis and root loci of a description's schemes.

use std::path::PathBuf;

use clap::Subcommand;
use dss_analysis::models::Linearisation;
use dss_analysis::rlocus::{RlocusOptions, root_loci};
use dss_analysis::stability::{StabilityOptions, analyse, report_text};

use crate::common::{Overrides, Overwrite, claim_out, finish_out, load_config, spinner};

/// Linear analysis of the closed loops before a test: stability, critical delay and margins, root
/// loci.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: AnalyzeCommand,
}

#[derive(Subcommand, Debug)]
pub enum AnalyzeCommand {
    Stability(StabilityArgs),
    Rlocus(RlocusArgs),
}

/// Closed-loop stability, critical delay and margins of every scheme (HS, HS with its
/// compensation, LSC, NLSC).
///
/// The loop of the true substructures (the simulated numerical substructure linearised, the virtual
/// rig's specimen, transfer system and delay) with the controller designed from the estimates in
/// [design].
///
/// The verdict, τ_cr and margins are the sampled loop's: the loop that runs (rig with its hold,
/// interpolation and fractional delay, the integrator, the Tustin controllers), its z-domain poles,
/// the delay at which its spectral radius crosses 1, its gain margin (factor on the command into
/// the rig) and phase margin (discrete loop gain). The continuous idealisation stands beside it:
/// the delay exact in the frequency domain (gain crossovers, critical delays τ_k = (arg L + π +
/// 2πk)/ω_c, stability intervals, τ_cr, margins), the closed-loop poles with a Padé approximant of
/// the delay (checked against the exact result). A loop unstable at every delay, or stable up to
/// the search limit, is said so.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss analyze stability examples/enokida2016.toml\n  dss analyze stability examples/enokida2016-poor.toml --numerical-stiffness 0.5\n  dss analyze stability examples/enokida2016.toml --json > stability.json\n  dss analyze stability examples/enokida2016.toml --set rig.delay=0.012 --pade-order 12\n\n\
EXIT STATUS:\n  0  the loop the description runs (controller.scheme) is stable at its delay\n  \
1  bad input or error\n  3  that loop is linearly unstable (the report is printed all the same)"
)]
pub struct StabilityArgs {
    /// The test description (TOML).
    pub config: PathBuf,
    /// Print one JSON object (keys: config, sample_time_s, truth, design, configured_scheme,
    /// schemes[]: scheme, verdict_of ("sampled"), stable, tau_cr_s, unstable_at_every_delay,
    /// stable_at_every_delay, tau_limit_s, gain_margin, gain_margin_db, gain_margin_lower,
    /// gain_margin_lower_db (a conditionally stable loop), phase_margin_deg,
    /// delay_margin_s, continuous {the same for the continuous loop}, tau_cr_approx_s (HS), poles
    /// [[re, im]], exact, pade, sampled, …).
    #[arg(long)]
    pub json: bool,
    /// Order n of the [n/n] Padé approximant of the delay for the closed-loop poles.
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub pade_order: usize,
    /// Factor on the true numerical substructure's stiffness (a frozen tangent: 0.5 is the paper's
    /// trilinear storey on its second branch).
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub numerical_stiffness: f64,
    /// Factor on the true specimen's stiffness.
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub specimen_stiffness: f64,
    /// Skip the sampled (z-domain) loop: the verdict, τ_cr and margins are then the continuous
    /// idealisation's, and the report says so.
    #[arg(long)]
    pub no_sampled: bool,
    /// Print every closed-loop pole, not only the dominant ones.
    #[arg(long)]
    pub all_poles: bool,
    #[command(flatten)]
    pub overrides: Overrides,
}

/// Root loci over β, ideal and with the true substructures and the delay.
///
/// The ideal error loop 1 + β(s+b)/s² = 0 of the K_e design, and the full LSC and NLSC loops with
/// the true substructures and the delay (Padé), the configured β marked.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss analyze rlocus examples/enokida2016.toml --out out/rlocus\n  dss analyze rlocus examples/enokida2016-poor.toml --beta-max 400"
)]
pub struct RlocusArgs {
    /// The test description (TOML).
    pub config: PathBuf,
    /// Output directory for rlocus-ideal, rlocus-lsc and rlocus-nlsc (.png and .svg) and
    /// rlocus.json.
    #[arg(long, default_value = "out/rlocus", value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub overwrite: Overwrite,
    /// Largest β of the loci (1/s).
    #[arg(long, default_value_t = 300.0, value_name = "BETA")]
    pub beta_max: f64,
    /// Number of β values.
    #[arg(long, default_value_t = 150, value_name = "N")]
    pub n: usize,
    /// Padé order for the delay in the full loops.
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub pade_order: usize,
    #[command(flatten)]
    pub overrides: Overrides,
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    match args.command {
        AnalyzeCommand::Stability(a) => stability(a),
        AnalyzeCommand::Rlocus(a) => rlocus(a),
    }
}

fn stability(args: StabilityArgs) -> anyhow::Result<u8> {
    let cfg = load_config(&args.config, &args.overrides)?;
    let opts = StabilityOptions {
        pade_order: args.pade_order,
        linearisation: Linearisation {
            numerical_stiffness: args.numerical_stiffness,
            specimen_stiffness: args.specimen_stiffness,
        },
        sampled: !args.no_sampled,
        ..StabilityOptions::default()
    };
    let pb = spinner("analysing the loops (the sampled loop's delay scan)");
    let report = analyse(&cfg, &opts);
    pb.finish_and_clear();
    let report = report?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        out!("{}", report_text(&report, args.all_poles));
    }
    Ok(match report.configured() {
        Some(s) if !s.stable => dss::outcome::exit::DIVERGED,
        _ => crate::EXIT_OK,
    })
}

fn rlocus(args: RlocusArgs) -> anyhow::Result<u8> {
    let cfg = load_config(&args.config, &args.overrides)?;
    let opts = RlocusOptions {
        beta_max: args.beta_max,
        n: args.n,
        pade_order: args.pade_order,
    };
    let out = claim_out(&args.out, "analyze rlocus", &[], args.overwrite.force)?;
    let written = root_loci(&cfg, &opts).and_then(|loci| Ok((loci.write(&args.out)?, loci)));
    finish_out(&out, false);
    let (files, loci) = written?;
    out!("{}", loci.summary());
    for f in files {
        outln!("  wrote {}", f.display());
    }
    Ok(crate::EXIT_OK)
}
