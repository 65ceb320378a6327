//! `dss rig identify-test`: the paper's identification test on the virtual rig.

use std::path::PathBuf;

use anyhow::Context;
use dss_analysis::identification::run_test;
use dss_analysis::identification::signal::NoiseOptions;

use crate::common::{Overrides, load_config};

/// Run the paper's white-noise identification test on the description's virtual rig.
///
/// As in the paper (section 2.2): band-limited white noise 0.02-100 Hz for 120 s at the sample
/// time; here 1 mm RMS, started and ended with 1 s ramps. The amplitude is limited by the force: up to 100 Hz the plate's inertia force
/// is about 3 kN RMS per mm of command RMS with the paper's rig (peaks near 15 kN at 1 mm against
/// its +/-25 kN rating); the test stops with an error if the rig reports its stroke or force limit.
///
/// Writes FILE.csv, the command u (m), the measured displacement x_p (m) and force f_p (N) at
/// every sample (header t_s,u_m,x_p_m,f_p_N; pandas.read_csv reads it with no options), and
/// FILE.json beside it with the sample time, the rig's command interpolation and how the record
/// was made, for `dss identify`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss rig identify-test examples/enokida2016.toml --out out/id/record.csv\n  dss identify out/id/record.csv --out out/id --config examples/enokida2016.toml\n  dss rig identify-test examples/enokida2016.toml --rms 0.002 --duration 60 --band 0.1:50"
)]
pub struct Args {
    /// The test description (TOML); its [rig] is used.
    pub config: PathBuf,
    /// Output CSV file.
    #[arg(
        long,
        default_value = "out/identify/record.csv",
        value_name = "FILE.csv"
    )]
    pub out: PathBuf,
    /// RMS of the command (m).
    #[arg(long, default_value_t = 1e-3, value_name = "M")]
    pub rms: f64,
    /// Duration (s).
    #[arg(long, default_value_t = 120.0, value_name = "S")]
    pub duration: f64,
    /// Band of the white noise lo:hi (Hz).
    #[arg(long, default_value = "0.02:100", value_name = "LO:HI")]
    pub band: String,
    /// Seed of the noise.
    #[arg(long, default_value_t = 2016)]
    pub seed: u64,
    #[command(flatten)]
    pub overrides: Overrides,
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let cfg = load_config(&args.config, &args.overrides)?;
    let (lo, hi) = args
        .band
        .split_once(':')
        .with_context(|| format!("--band {}: expected lo:hi in Hz", args.band))?;
    let opts = NoiseOptions {
        f_lo: lo
            .trim()
            .parse()
            .with_context(|| format!("--band {}", args.band))?,
        f_hi: hi
            .trim()
            .parse()
            .with_context(|| format!("--band {}", args.band))?,
        duration: args.duration,
        rms: args.rms,
        seed: args.seed,
        ..NoiseOptions::default()
    };
    let rec = run_test(&cfg.rig, &opts)?;
    rec.write(&args.out)?;
    for line in rec.description.lines() {
        outln!("{line}");
    }
    outln!(
        "wrote {} ({} samples) and {}",
        args.out.display(),
        rec.len(),
        dss_analysis::identification::record::IdRecord::metadata_path(&args.out).display()
    );
    Ok(crate::EXIT_OK)
}
