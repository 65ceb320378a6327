//! `dss sweep`: robustness maps over estimate multipliers and delays.

use std::path::PathBuf;

use anyhow::Context;
use dss::config::Scheme;
use dss_analysis::sweep::{SweepOptions, sweep};

use crate::common::{OutputArgs, Overrides, claim_out, finish_out, load_config, progress_bar};

/// Robustness map: linear verdict and nonlinear virtual test over estimate multipliers and delays.
///
/// A grid over multipliers of one or two values of the description (default: the estimated c_p
/// and k_p, 0.1× to 10×, log-spaced) and over the rig's delay. For every cell and scheme: the
/// linear verdict (that of `dss analyze stability`: the sampled loop, the loop that runs; the
/// continuous idealisation beside it as continuous_stable, continuous_tau_cr_s) and the full
/// nonlinear virtual test (verdict, max |e|), in parallel.
///
/// Writes DIR/sweep.csv (every cell), DIR/sweep.json and DIR/sweep-<scheme>.png/.svg (heat map of
/// log10 max|e|, hatched where the virtual test diverged, dots where the linear verdict, the
/// sampled loop's, is unstable). The monolithic reference is not computed per cell.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss sweep examples/enokida2016.toml --out out/sweep\n  dss sweep examples/enokida2016.toml --n 20 --delays 0.004,0.006,0.010\n  dss sweep examples/enokida2016.toml --param design.transfer.a --range 0.5:2 --delays 0.002:0.014:13\n  dss sweep examples/enokida2016.toml --no-virtual --n 80"
)]
pub struct Args {
    /// The test description (TOML).
    pub config: PathBuf,
    /// One or two dotted keys (comma-separated) whose values are multiplied.
    #[arg(
        long,
        default_value = "design.physical.damping,design.physical.stiffness",
        value_name = "KEY[,KEY]"
    )]
    pub param: String,
    /// Multiplier range lo:hi of the keys (log-spaced).
    #[arg(long, default_value = "0.1:10", value_name = "LO:HI")]
    pub range: String,
    /// Multiplier range of the second key (default: --range).
    #[arg(long, value_name = "LO:HI")]
    pub range_y: Option<String>,
    /// Grid points per key.
    #[arg(long, default_value_t = 40, value_name = "N")]
    pub n: usize,
    /// Rig delays (s): a list a,b,c or a range lo:hi:n (default: the description's rig.delay).
    #[arg(long, value_name = "LIST")]
    pub delays: Option<String>,
    /// Schemes (comma-separated: hs, lsc, nlsc).
    #[arg(long, default_value = "lsc,nlsc", value_name = "LIST")]
    pub schemes: String,
    /// Factor on the true numerical substructure's stiffness for the linear verdict (a frozen
    /// tangent: 0.5 is the paper's trilinear storey on its second branch).
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub numerical_stiffness: f64,
    /// Skip the nonlinear virtual tests (linear analysis only).
    #[arg(long)]
    pub no_virtual: bool,
    /// Skip the linear analysis (virtual tests only).
    #[arg(long)]
    pub no_linear: bool,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Output directory.
    #[arg(long, default_value = "out/sweep", value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Also write DIR/sweep.html: one self-contained interactive page (zoomable figures,
    /// hover values, the report's tables) that opens offline from file:// with no other file.
    #[arg(long)]
    pub html: bool,
}

fn range(s: &str, what: &str) -> anyhow::Result<(f64, f64)> {
    let (a, b) = s
        .split_once(':')
        .with_context(|| format!("--{what} {s}: expected lo:hi"))?;
    Ok((
        a.trim().parse().with_context(|| format!("--{what} {s}"))?,
        b.trim().parse().with_context(|| format!("--{what} {s}"))?,
    ))
}

fn delays(s: &str) -> anyhow::Result<Vec<f64>> {
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() == 3 {
        let lo: f64 = parts[0]
            .trim()
            .parse()
            .with_context(|| format!("--delays {s}"))?;
        let hi: f64 = parts[1]
            .trim()
            .parse()
            .with_context(|| format!("--delays {s}"))?;
        let n: usize = parts[2]
            .trim()
            .parse()
            .with_context(|| format!("--delays {s}"))?;
        anyhow::ensure!(n >= 1, "--delays {s}: n must be at least 1");
        return Ok((0..n)
            .map(|i| {
                if n == 1 {
                    lo
                } else {
                    lo + (hi - lo) * i as f64 / (n - 1) as f64
                }
            })
            .collect());
    }
    s.split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .with_context(|| format!("--delays {s}"))
        })
        .collect()
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let cfg = load_config(&args.config, &args.overrides)?;
    let schemes = args
        .schemes
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<Scheme>()
                .map_err(|e| anyhow::anyhow!("--schemes: {e}"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let opts = SweepOptions {
        params: args
            .param
            .split(',')
            .map(|s| s.trim().to_string())
            .collect(),
        range: range(&args.range, "range")?,
        range_y: args
            .range_y
            .as_deref()
            .map(|r| range(r, "range-y"))
            .transpose()?,
        n: args.n,
        delays: args
            .delays
            .as_deref()
            .map(delays)
            .transpose()?
            .unwrap_or_default(),
        schemes,
        virtual_tests: !args.no_virtual,
        linear: !args.no_linear,
        linearisation: dss_analysis::models::Linearisation {
            numerical_stiffness: args.numerical_stiffness,
            specimen_stiffness: 1.0,
        },
        ..SweepOptions::default()
    };
    let out = claim_out(&args.out, "sweep", &[], args.output.force())?;
    let result = sweep_into(&args, &cfg, &opts);
    finish_out(&out, false);
    result
}

fn sweep_into(args: &Args, cfg: &dss::TestConfig, opts: &SweepOptions) -> anyhow::Result<u8> {
    let pb = progress_bar(args.output.quiet, 1, "sweep");
    let result = sweep(cfg, opts, &|k, n| {
        pb.set_length(n as u64);
        pb.set_position(k as u64);
    })?;
    pb.finish_and_clear();
    let mut files = result.write(&args.out, args.output.figures())?;
    if args.html {
        files.push(result.html_report()?.write(&args.out.join("sweep.html"))?);
    }
    out!("{}", result.summary());
    if !args.output.quiet {
        for f in files {
            outln!("  wrote {}", f.display());
        }
    }
    Ok(crate::EXIT_OK)
}
