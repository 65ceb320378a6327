//! Options shared by several subcommands, progress reporting, and printing to stdout.

use std::path::PathBuf;

use anyhow::Context;
use dss::TestConfig;
use dss_motion::{AccelUnit, GroundMotionSpec, MotionSource};
use indicatif::{ProgressBar, ProgressStyle};

/// `--set key.path=value`, repeatable.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct Overrides {
    /// Override any value of the description by its dotted key path, e.g.
    /// `--set controller.beta=80 --set rig.delay=0.004`; array elements by index,
    /// `--set numerical.storeys.0.damping=400`. The value is read as TOML (number, boolean,
    /// "string", [array], { inline table }) or else as a bare string. Errors keep the file's line
    /// numbers; a malformed --set is a usage error (exit 2).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `--force`: writing into an output folder that holds files dss did not write there.
#[derive(clap::Args, Debug, Clone, Copy, Default)]
pub struct Overwrite {
    /// Write into DIR even if it holds files that dss did not write there (they are kept), or
    /// the record of an earlier real-time test (it is replaced). Without it such a folder is
    /// refused; the files of an earlier dss run there are always replaced.
    #[arg(long)]
    pub force: bool,
}

/// `--force`, `--no-plots` and `--quiet` of the commands that write a test's folder (simulate,
/// run, reproduce, sweep): the same meaning in each.
#[derive(clap::Args, Debug, Clone, Copy, Default)]
pub struct OutputArgs {
    #[command(flatten)]
    pub overwrite: Overwrite,
    /// Do not draw figures.
    #[arg(long)]
    pub no_plots: bool,
    /// No progress bar and no closing "wrote …" lines (the results are still printed).
    #[arg(long, short)]
    pub quiet: bool,
}

impl OutputArgs {
    /// `--force`.
    pub fn force(&self) -> bool {
        self.overwrite.force
    }

    /// Draw the figures (no `--no-plots`).
    pub fn figures(&self) -> bool {
        !self.no_plots
    }
}

/// `--ground-motion FILE` and its reading options.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct MotionArgs {
    /// Replace the description's ground motion by a record: PEER NGA .AT2, or plain text with one or
    /// more columns (`%`/`#` comments; dt from the header, a time column, or --dt). A --dt or --units
    /// that contradicts the file is refused unless forced; summary.json records the dt and units
    /// used and where they came from.
    #[arg(long = "ground-motion", value_name = "FILE")]
    pub ground_motion: Option<PathBuf>,
    /// Column of the acceleration in a text record (1-based). A time column is never taken for it.
    #[arg(
        long,
        default_value_t = 1,
        value_name = "N",
        requires = "ground_motion"
    )]
    pub column: usize,
    /// Column of the time in a text record (1-based). Default: a column named t/time, or a first
    /// column that increases by a constant step.
    #[arg(long, value_name = "N", requires = "ground_motion")]
    pub time_column: Option<usize>,
    /// Units of the record's values: g, m/s2, cm/s2 (gal). Default: from the file's header.
    #[arg(long, value_name = "UNIT", requires = "ground_motion")]
    pub units: Option<String>,
    /// Factor applied to the record (e.g. 0.3 for the paper's Kobe ×0.3). This and the other
    /// record options need --ground-motion (a usage error, exit 2, without it); to scale the
    /// description's own motion use `--set ground_motion.scale=X`.
    #[arg(long, value_name = "X", requires = "ground_motion")]
    pub scale: Option<f64>,
    /// Time step of the record (s), when the file does not say (where it does, it must agree).
    #[arg(long, value_name = "S", requires = "ground_motion")]
    pub dt: Option<f64>,
    /// Use --dt even where the file's header or time column states another time step.
    #[arg(long, requires = "dt")]
    pub force_dt: bool,
    /// Use --units even where the file's header names other units.
    #[arg(long, requires = "units")]
    pub force_units: bool,
}

impl MotionArgs {
    /// The ground-motion spec these options ask for, if any.
    pub fn spec(&self) -> anyhow::Result<Option<GroundMotionSpec>> {
        let Some(path) = &self.ground_motion else {
            return Ok(None);
        };
        let units = match &self.units {
            Some(u) => Some(
                u.parse::<AccelUnit>()
                    .map_err(|e| anyhow::anyhow!("--units {u}: {e}"))?,
            ),
            None => None,
        };
        let path = std::path::absolute(path)
            .with_context(|| format!("--ground-motion {}", path.display()))?;
        Ok(Some(GroundMotionSpec {
            source: MotionSource::File {
                path,
                column: self.column,
                time_column: self.time_column,
                dt: self.dt,
                units,
                force_dt: self.force_dt,
                force_units: self.force_units,
            },
            scale: self.scale,
            pga: None,
            duration: None,
        }))
    }
}

/// Load a description with overrides; `beta = "auto"` is resolved here (`dss_analysis::tune`),
/// the choice noted on stderr.
pub fn load_config(path: &std::path::Path, overrides: &Overrides) -> anyhow::Result<TestConfig> {
    let mut cfg = TestConfig::load(path, &overrides.set)?;
    resolve_auto(&mut cfg)?;
    Ok(cfg)
}

/// `beta = "auto"`: choose β, b and the properness corner (`dss_analysis::tune`) and note the
/// choice on stderr; a description with a numeric β is left as it is.
pub fn resolve_auto(cfg: &mut TestConfig) -> anyhow::Result<()> {
    if let Some(r) = dss_analysis::tune::resolve(cfg)? {
        let c = &cfg.controller;
        eprintln!(
            "beta = \"auto\": beta = {:.4} 1/s, b = {:.4} 1/s{} ({} over {} plant(s); `dss tune` shows why)",
            c.beta,
            c.b.unwrap_or(f64::NAN),
            c.properness_corner
                .map(|w| format!(", properness_corner = {w:.4} rad/s"))
                .unwrap_or_default(),
            r.scheme,
            r.plants
        );
    }
    Ok(())
}

/// A progress bar on stderr (hidden when stderr is not a terminal or `quiet`).
pub fn progress_bar(quiet: bool, len: u64, what: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template(
            "{msg:>12} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}

/// A spinner with the elapsed time for work without a count (the linear analysis, whose sampled
/// delay scan takes seconds at fine sample times); drawn on a terminal only, like the bars.
pub fn spinner(what: &str) -> ProgressBar {
    let pb = ProgressBar::new_spinner();
    spin(&pb, what);
    pb
}

/// Turn `pb` into a spinner of [`spinner`]'s style saying `what`.
pub fn spin(pb: &ProgressBar, what: &str) {
    pb.set_style(
        ProgressStyle::with_template("{spinner} {msg} {elapsed_precise}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    pb.set_message(what.to_string());
    pb.enable_steady_tick(std::time::Duration::from_millis(120));
}

/// Claim a command's output folder (`dss::out_dir`): the files of an earlier dss run there are
/// removed; a folder with other files is refused unless `force`. `inputs`: files the command
/// reads, which may lie in the folder.
pub fn claim_out(
    dir: &std::path::Path,
    command: &str,
    inputs: &[&std::path::Path],
    force: bool,
) -> anyhow::Result<dss::out_dir::OutDir> {
    let (out, notes) = dss::out_dir::OutDir::claim(dir, command, inputs, force)?;
    for n in notes {
        eprintln!("warning: {n}");
    }
    Ok(out)
}

/// Record the files of this run in its output folder's manifest (whatever the command's
/// result); a failure is a warning (the next run into the folder will then ask for --force).
pub fn finish_out(out: &dss::out_dir::OutDir, irreplaceable: bool) {
    if let Err(e) = out.finish(irreplaceable) {
        eprintln!(
            "warning: the files of this run could not be recorded in {}/{}: {e}",
            out.path().display(),
            dss::out_dir::MANIFEST
        );
    }
}

/// Write to stdout. A write error (a full disk: `> /dev/full`) is returned as an error naming
/// stdout instead of panicking as `print!` does; a closed pipe ends the process quietly through
/// the default SIGPIPE disposition that `main` restores.
pub fn write_stdout(args: std::fmt::Arguments<'_>) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_fmt(args)
        .and_then(|()| out.flush())
        .map_err(|e| anyhow::anyhow!("cannot write to standard output: {e}"))
}

/// `print!` that returns a write error from the enclosing function (see [`write_stdout`]).
macro_rules! out {
    ($($t:tt)*) => {
        $crate::common::write_stdout(format_args!($($t)*))?
    };
}

/// `println!` that returns a write error from the enclosing function (see [`write_stdout`]).
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::common::write_stdout(format_args!("{}\n", format_args!($($t)*)))?
    };
}

/// Whether an error is a command-line usage error (a malformed `--set`), exit status 2.
pub fn is_usage_error(e: &anyhow::Error) -> bool {
    use dss::DssError;
    use dss::config::ConfigError;
    e.chain().any(|c| {
        let cfg = c
            .downcast_ref::<ConfigError>()
            .or_else(|| match c.downcast_ref::<DssError>() {
                Some(DssError::Config(x)) => Some(x),
                _ => None,
            })
            .or_else(|| match c.downcast_ref::<dss_rt::RtError>() {
                Some(dss_rt::RtError::Dss(DssError::Config(x))) => Some(x),
                _ => None,
            });
        cfg.is_some_and(ConfigError::is_usage)
    })
}
