//! `dss benchmark rths`: the RTHS benchmark problem (Silva et al. 2020), ported.

use std::path::PathBuf;

use dss::config::Scheme;
use dss_analysis::rths::{self, Input, LoopParams, Options};

/// Standard benchmark problems.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub which: Which,
}

/// The benchmarks.
#[derive(clap::Subcommand, Debug)]
pub enum Which {
    Rths(RthsArgs),
}

/// The RTHS benchmark problem (Silva, Gomez, Maghareh, Dyke & Spencer 2020): a 3-storey frame
/// whose first-storey column is tested on the benchmark's servo-hydraulic actuator with
/// control-structure interaction, the rest simulated, at 4096 Hz; four partitioning cases,
/// three records at 0.4 scale and a 0 -> 10 Hz chirp, one nominal and N perturbed plants, HS,
/// LSC and NLSC designed from the nominal models; J1-J9 as the benchmark defines them, the
/// 8,900 N capacity check, percentiles over the trials.
///
/// Reads the benchmark's numbers from DIR/rths-benchmark/ (--shared, default $DSS_SHARED_DIR).
/// Writes OUT/trials.csv (one row per run: J1-J9, J2's noise floor, the command's roughness
/// (dimensionless) and peak (m), the peak actuator force, the drawn parameters), OUT/summary.json (median, 95th percentile
/// and worst per case, input and scheme) and, unless --no-plots, the figures: rths-criteria.png
/// (J1, J2, J4 across the trials, one strip per scheme) and, for the nominal trial of the first
/// case and input of each scheme, rths-tracking-*.png (target vs measured displacement) and
/// rths-floors-*.png (the floors against the reference structure).
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss benchmark rths --out out/rths                           the full campaign (4 cases x 4 inputs x 21 trials x HS/LSC/NLSC)\n  dss benchmark rths --cases 1 --inputs elcentro --trials 0   one nominal run of each scheme\n  dss benchmark rths --cases 2 --schemes nlsc --trials 10000 --out out/mc   a Monte Carlo of 10,000 perturbed plants\n  dss benchmark rths --no-noise --beta 600 --b 150 --corner 8000   fixed loop parameters instead of dss's choice\n  dss benchmark rths --delay-margin 2e-3 --gain-margin 3   dss's choice with other targets"
)]
pub struct RthsArgs {
    /// The shared data folder (holding rths-benchmark/); default $DSS_SHARED_DIR.
    #[arg(long, value_name = "DIR")]
    pub shared: Option<PathBuf>,
    /// Partitioning cases, comma-separated (1 to 4).
    #[arg(long, value_delimiter = ',', default_values_t = vec![1u8, 2, 3, 4],
          value_parser = clap::value_parser!(u8).range(1..=4))]
    pub cases: Vec<u8>,
    /// Inputs, comma-separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "elcentro,kobe,morgan-hill,chirp"
    )]
    pub inputs: Vec<InputArg>,
    /// Perturbed trials after the nominal one (a Monte Carlo with thousands works the same).
    #[arg(long, default_value_t = 20)]
    pub trials: u64,
    /// Schemes, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "hs,lsc,nlsc")]
    pub schemes: Vec<SchemeArg>,
    /// Ideal sensors (no noise; the 18-bit converters are kept).
    #[arg(long)]
    pub no_noise: bool,
    /// Seed of the perturbations and the sensor noise.
    #[arg(long, default_value_t = 123)]
    pub seed: u64,
    /// beta of the LSC/NLSC error loop (1/s), or "auto": beta, b and the corner chosen by dss
    /// for each case and scheme (`dss tune`'s method over the nominal and the first
    /// --tune-trials perturbed plants; reports OUT/tune-case-N-SCHEME.txt).
    #[arg(long, default_value = "auto")]
    pub beta: String,
    /// b of the error loop (1/s), with a numeric --beta (default beta/4).
    #[arg(long)]
    pub b: Option<f64>,
    /// Corner of the properness low-pass (rad/s), with a numeric --beta (default 10 beta).
    #[arg(long)]
    pub corner: Option<f64>,
    /// --beta auto: the delay margin to keep on every plant (s).
    #[arg(long, default_value_t = dss_analysis::tune::DEFAULT_DELAY_MARGIN_S)]
    pub delay_margin: f64,
    /// --beta auto: the gain margin to keep on every plant (factor > 1).
    #[arg(long, default_value_t = dss_analysis::tune::DEFAULT_GAIN_MARGIN)]
    pub gain_margin: f64,
    /// --beta auto: perturbed plants the choice must hold for (the campaign's trials 1..N).
    #[arg(long, default_value_t = dss_analysis::tune::DEFAULT_TRIALS)]
    pub tune_trials: u64,
    /// --beta auto: the largest predicted RMS of the command's response to the sensors' noise,
    /// as a fraction of the D/A converter's range (±38 mm).
    #[arg(long, default_value_t = dss_analysis::tune::DEFAULT_COMMAND_NOISE_FRACTION)]
    pub command_noise_fraction: f64,
    /// --beta auto: what the choice optimises: "tracking" (the smallest worst-case predicted
    /// J2 − floor over the plants) or "bandwidth" (the largest nominal predicted bandwidth).
    #[arg(long, default_value = "tracking", value_parser = ["tracking", "bandwidth"])]
    pub tune_objective: String,
    /// --beta auto: β values on the tuner's geometric grid (default 24).
    #[arg(long)]
    pub tune_points: Option<usize>,
    /// --beta auto: the tuner's corner/β ratios, comma-separated (default 5,10,20).
    #[arg(long, value_delimiter = ',')]
    pub tune_corner_ratios: Option<Vec<f64>>,
    /// HS: order of the polynomial extrapolation (0: none).
    #[arg(long, default_value_t = 0)]
    pub hs_order: usize,
    /// HS: extrapolation horizon (s).
    #[arg(long, default_value_t = 0.0)]
    pub hs_horizon: f64,
    /// Output directory.
    #[arg(long, default_value = "out/rths", value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub overwrite: crate::common::Overwrite,
    /// No figures (rths-criteria.png, rths-tracking-*.png, rths-floors-*.png).
    #[arg(long)]
    pub no_plots: bool,
    /// No summary on stdout.
    #[arg(long, short)]
    pub quiet: bool,
}

/// An input on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum InputArg {
    Elcentro,
    Kobe,
    MorganHill,
    Chirp,
}

/// A scheme on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum SchemeArg {
    Hs,
    Lsc,
    Nlsc,
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    match args.which {
        Which::Rths(a) => run_rths(a),
    }
}

/// A usage error of the options: the message on stderr, exit status 2.
fn usage(msg: &str) -> u8 {
    eprintln!("error: {msg}");
    crate::EXIT_USAGE
}

fn run_rths(a: RthsArgs) -> anyhow::Result<u8> {
    let Some(shared) = a
        .shared
        .clone()
        .or_else(|| std::env::var_os("DSS_SHARED_DIR").map(PathBuf::from))
    else {
        anyhow::bail!(
            "the benchmark's numbers are needed: give --shared DIR (the folder holding \
             rths-benchmark/) or set DSS_SHARED_DIR"
        );
    };
    let inputs: Vec<Input> = a
        .inputs
        .iter()
        .map(|i| match i {
            InputArg::Elcentro => Input::Elcentro,
            InputArg::Kobe => Input::Kobe,
            InputArg::MorganHill => Input::MorganHill,
            InputArg::Chirp => Input::Chirp,
        })
        .collect();
    let schemes: Vec<Scheme> = a
        .schemes
        .iter()
        .map(|s| match s {
            SchemeArg::Hs => Scheme::Hs,
            SchemeArg::Lsc => Scheme::Lsc,
            SchemeArg::Nlsc => Scheme::Nlsc,
        })
        .collect();
    let params = match a.beta.as_str() {
        "auto" => {
            if a.b.is_some() || a.corner.is_some() {
                return Ok(usage(
                    "--b and --corner go with a numeric --beta (with --beta auto dss chooses them)",
                ));
            }
            None
        }
        v => {
            let Some(beta) = v.parse::<f64>().ok().filter(|b| b.is_finite() && *b > 0.0) else {
                return Ok(usage(&format!(
                    "--beta: expected a positive number (1/s) or \"auto\", got \"{v}\""
                )));
            };
            Some(LoopParams {
                beta_per_s: beta,
                b_per_s: a.b.unwrap_or(beta / 4.0),
                corner_rad_s: a.corner.unwrap_or(10.0 * beta),
            })
        }
    };
    let mut targets = dss_analysis::tune::Targets::defaults(1.0 / rths::SAMPLE_RATE);
    targets.delay_margin_s = a.delay_margin;
    targets.gain_margin = a.gain_margin;
    targets.trials = a.tune_trials;
    targets.command_noise_fraction = a.command_noise_fraction;
    if let Some(n) = a.tune_points {
        targets.points = n;
    }
    if let Some(r) = &a.tune_corner_ratios {
        targets.corner_ratios = r.clone();
    }
    if a.tune_objective == "bandwidth" {
        targets.objective = dss_analysis::tune::Objective::Bandwidth;
    }
    targets.validate()?;
    let opts = Options {
        shared,
        cases: a.cases.clone(),
        inputs,
        trials: a.trials,
        schemes,
        noise: !a.no_noise,
        seed: a.seed,
        params,
        targets,
        hs: dss::controller::HsCompensation {
            order: a.hs_order,
            horizon: a.hs_horizon,
            inverse_actuator: None,
        },
        work_dir: a.out.clone(),
    };
    let started = std::time::Instant::now();
    let never = std::sync::atomic::AtomicBool::new(false);
    let Some(rths::Written {
        trials,
        files,
        notes,
    }) = rths::into_folder(&opts, a.overwrite.force, !a.no_plots, &never)?
    else {
        anyhow::bail!("the campaign was stopped");
    };
    for n in notes {
        eprintln!("warning: {n}");
    }
    if !a.quiet {
        for g in rths::groups(&trials) {
            outln!(
                "case {} {:<12} {:<5} {} runs ({} void)  J2 median {:.3} % worst {:.3} %  J4 median {:.3} % worst {:.3} %  J1 median {:.2} ms",
                g.case,
                g.input.name(),
                g.scheme,
                g.trials,
                g.void,
                g.median[1],
                g.worst[1],
                g.median[3],
                g.worst[3],
                g.median[0]
            );
        }
        outln!(
            "{} runs in {:.1} s; wrote {} files to {}",
            trials.len(),
            started.elapsed().as_secs_f64(),
            files.len(),
            a.out.display()
        );
    }
    Ok(crate::EXIT_OK)
}
