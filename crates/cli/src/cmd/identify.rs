//! `dss identify`: the transfer system and the specimen from an identification record.

use std::path::PathBuf;

use anyhow::Context;
use dss_analysis::identification::record::{IdRecord, interpolation_from_name};
use dss_analysis::identification::{IdentifyOptions, identify};

use crate::common::{Overwrite, claim_out, finish_out};

/// Identify the transfer system and the specimen from a white-noise record.
///
/// The transfer system (a, τ, static gain; optionally a servo-valve stage) from u -> x_p and the
/// specimen (m_p, c_p, k_p) from x_p -> f_p of a record such as `dss rig identify-test` writes:
/// Welch H1 estimates with coherence, weighted least-squares fits of the sampled models (the hold
/// and the rig's interpolation modelled, so τ is the delay after the hold), jackknife standard
/// errors.
///
/// The record's columns are found by name, with units as suffixes (x_p_mm, f_p_kN, t_ms; none
/// means SI); the t_s column must be uniform at the header's sample time. Bands must end below
/// the record's Nyquist frequency. A fit that is not physical (k_p ≤ 0, m_p ≤ 0, c_p < 0, a not
/// determined by the band, non-finite values) or whose median coherence over its band is below
/// 0.5 is refused with exit status 1, and nothing is written.
///
/// Prints the parameters; writes DIR/identified.toml (a description fragment: [design] physical and
/// transfer, [rig] delay), DIR/identification.json and Bode plots of data against fit
/// (bode-transfer, bode-specimen .png/.svg). With --config BASE.toml also DIR/config.toml, the base
/// description with the identified values, which `dss design` accepts.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss identify out/id/record.csv --out out/id\n  dss identify out/id/record.csv --config examples/enokida2016.toml --out out/id && dss design out/id/config.toml\n  dss identify rig.csv --interpolation hold --band-transfer 0.5:40 --servo-valve"
)]
pub struct Args {
    /// The record (CSV with columns t_s, u_m, x_p_m, f_p_N; see `dss rig identify-test`). The
    /// sample time and interpolation are read from the JSON file beside it (record.json), from
    /// `# sample_time_s = …` / `# interpolation = …` comment lines of older files, or the t_s column.
    pub data: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "out/identify", value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub overwrite: Overwrite,
    /// A description to merge the identified values into (written as DIR/config.toml).
    #[arg(long, value_name = "BASE.toml")]
    pub config: Option<PathBuf>,
    /// Band of the transfer-system fit lo:hi (Hz).
    #[arg(long, default_value = "0.5:20", value_name = "LO:HI")]
    pub band_transfer: String,
    /// Band of the specimen fit lo:hi (Hz).
    #[arg(long, default_value = "0.5:20", value_name = "LO:HI")]
    pub band_specimen: String,
    /// Also fit a second-order servo-valve stage.
    #[arg(long)]
    pub servo_valve: bool,
    /// The rig's command interpolation (hold, linear, quadratic); default: the record's header,
    /// else hold.
    #[arg(long, value_name = "MODE")]
    pub interpolation: Option<String>,
    /// The record's sample time (s), where its header states none; where it does, it must agree.
    #[arg(long, value_name = "S")]
    pub sample_time: Option<f64>,
    /// Welch segment length (samples).
    #[arg(long, default_value_t = 8192, value_name = "N")]
    pub segment: usize,
    /// Do not draw figures.
    #[arg(long)]
    pub no_plots: bool,
}

fn band(s: &str, what: &str) -> anyhow::Result<(f64, f64)> {
    let (a, b) = s
        .split_once(':')
        .with_context(|| format!("--{what} {s}: expected lo:hi in Hz"))?;
    let lo: f64 = a.trim().parse().with_context(|| format!("--{what} {s}"))?;
    let hi: f64 = b.trim().parse().with_context(|| format!("--{what} {s}"))?;
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
        anyhow::bail!("--{what} {s}: expected lo:hi in Hz with 0 ≤ lo < hi");
    }
    Ok((lo, hi))
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let interpolation = args
        .interpolation
        .as_deref()
        .map(interpolation_from_name)
        .transpose()?;
    let opts = IdentifyOptions {
        segment: args.segment,
        band_transfer: band(&args.band_transfer, "band-transfer")?,
        band_specimen: band(&args.band_specimen, "band-specimen")?,
        servo_valve: args.servo_valve,
        interpolation,
        ..IdentifyOptions::default()
    };
    let rec = IdRecord::read_with(&args.data, args.sample_time)?;
    let id = identify(&rec, &args.data.display().to_string(), &opts)?;
    let mut inputs = vec![args.data.as_path()];
    inputs.extend(args.config.as_deref());
    let out = claim_out(&args.out, "identify", &inputs, args.overwrite.force)?;
    let result = write_results(&args, &id);
    finish_out(&out, false);
    result
}

/// The files first, then the text: a closed or full stdout loses no result.
fn write_results(
    args: &Args,
    id: &dss_analysis::identification::Identification,
) -> anyhow::Result<u8> {
    let mut files = id.write(&args.out, !args.no_plots)?;
    if let Some(base) = &args.config {
        let text = std::fs::read_to_string(base).with_context(|| base.display().to_string())?;
        let dir = base
            .parent()
            .map(std::path::Path::to_path_buf)
            .unwrap_or_default();
        let merged = id.merge_into(&text, &base.display().to_string(), &dir)?;
        let p = args.out.join("config.toml");
        std::fs::write(&p, merged).with_context(|| p.display().to_string())?;
        files.push(p);
    }
    out!("{}", id.text());
    for f in files {
        outln!("  wrote {}", f.display());
    }
    Ok(crate::EXIT_OK)
}
