//! `dss simulate`: one virtual substructured test.

use std::path::PathBuf;

use crate::common::{
    MotionArgs, OutputArgs, Overrides, claim_out, finish_out, load_config, progress_bar,
};

/// Run a substructured test against the virtual rig, offline and faster than real time.
///
/// Writes DIR/timeseries.csv (every channel the scheme computes, units in the header names;
/// pandas.read_csv reads it with no options; docs/outputs.md lists the channels), or
/// DIR/timeseries.npy with --format npy (numpy.load; a structured array with the same column
/// names), DIR/summary.json (the outcome, the linear verdict of the loop and the remarks, max |e|,
/// J1-J3, J4-J9 against the monolithic reference (vs_reference), the tracking check's worst
/// window, peaks, the monolithic reference, the sample time) and
/// figures (time-history.png/svg, hysteresis.png/svg). DIR holds only this run's files: those of
/// an earlier dss run there are removed, other files refuse the folder unless --force
/// (DIR/.dss-run.json lists the run's files).
///
/// Outcomes and exit status: completed 0; diverged or tracking lost 3; sensor fault 4; rig limit
/// (stroke or force) 5. A completed test is qualified by the linear analysis of its loop
/// (linearly unstable, bounded by hysteresis) and by the reference (far from the reference).
/// The monolithic reference never changes the exit status: if it fails, summary.json says so
/// (reference.status = "failed", failed_at_s, reason) and a warning names the [reference] key to
/// change.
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
    #[command(flatten)]
    pub output: OutputArgs,
    /// Also write DIR/report.html: one self-contained interactive page (zoomable figures,
    /// hover values, the report's tables) that opens offline from file:// with no other file.
    #[arg(long)]
    pub html: bool,
    /// Format of the time series: csv (timeseries.csv) or npy (timeseries.npy, binary: smaller
    /// and faster for long records).
    #[arg(long, default_value = "csv", value_parser = ["csv", "npy"], value_name = "FORMAT")]
    pub format: String,
    /// Round the reals of timeseries.csv to N significant digits (1 to 17; the description's
    /// [output] csv_digits). Default: the shortest decimal that reads back to the same f64.
    /// Times and integer channels are written as always; pandas reads both forms.
    #[arg(long, value_name = "N")]
    pub csv_digits: Option<u8>,
    #[command(flatten)]
    pub console: super::console::ConsoleArgs,
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let mut overrides = args.overrides.clone();
    if let Some(s) = &args.scheme {
        overrides.set.push(format!("controller.scheme={s}"));
    }
    if let Some(n) = args.csv_digits {
        overrides.set.push(format!("output.csv_digits={n}"));
    }
    let mut cfg = load_config(&args.config, &overrides)?;
    if let Some(spec) = args.motion.spec()? {
        cfg.ground_motion = spec;
    }
    let out = claim_out(&args.out, "simulate", &[], args.output.force())?;
    let result = simulate_into(&args, &cfg);
    finish_out(&out, false);
    result
}

fn simulate_into(args: &Args, cfg: &dss::TestConfig) -> anyhow::Result<u8> {
    let n = (cfg.duration.unwrap_or(40.0) / cfg.sample_time) as u64;
    let pb = progress_bar(args.output.quiet, n, cfg.controller.scheme.name());
    let format = match args.format.as_str() {
        "npy" => dss::output::Format::Npy,
        _ => dss::output::Format::Csv,
    };
    let folder = dss_analysis::test_outputs::FolderOptions {
        figures: args.output.figures(),
        format,
        html: args.html,
    };
    // The linear verdict is analysed beside the test, on another thread, and the time series
    // written while it runs.
    let test = || {
        let sim = dss::simulate(cfg, &mut |k, total| {
            pb.set_length(total as u64);
            pb.set_position(k as u64);
        });
        // The linear verdict may still be analysed (seconds at fine sample times).
        crate::common::spin(&pb, "writing the time series; the linear verdict");
        sim
    };
    let (sim, warning, files) =
        dss_analysis::test_outputs::run_qualified_into(cfg, test, &args.out, &folder)?;
    pb.finish_and_clear();
    if let Some(w) = warning {
        eprintln!("warning: {w}");
    }
    let s = &sim.summary;
    if let Some(f) = &sim.reference_failure {
        eprintln!("warning: {}", f.reason);
    }
    outln!("{}", dss::simulation::one_line(s));
    if !args.output.quiet {
        for f in files {
            outln!("  wrote {}", f.display());
        }
    }
    if args.console.console.is_some() {
        replay(args, cfg, &sim)?;
    }
    Ok(s.outcome.exit_status())
}

/// `--console`: replays the finished virtual test on the live console at real-time pace (a
/// rehearsal of what the operator will see); STOP (with the token) or Ctrl-C ends the replay.
fn replay(args: &Args, cfg: &dss::TestConfig, sim: &dss::Simulation) -> anyhow::Result<()> {
    use dss_rt::console::SIGNALS;
    use std::sync::atomic::Ordering;
    let stop = dss_rt::interrupt::flag()?;
    let title = format!(
        "{} (replay of a virtual test)",
        cfg.title
            .clone()
            .unwrap_or_else(|| args.config.display().to_string())
    );
    let Some(console) =
        super::console::start(&args.console, stop.clone(), cfg.sample_time, &title)?
    else {
        return Ok(());
    };
    let tap = console.tap();
    let record = &sim.outcome.record;
    let cols: Vec<Option<&[f64]>> = SIGNALS.iter().map(|n| record.get(n)).collect();
    let pick: Vec<Option<usize>> = (0..SIGNALS.len()).map(Some).collect();
    let phase = SIGNALS.iter().position(|n| *n == "phase");
    let start = std::time::Instant::now();
    let mut row = vec![f64::NAN; SIGNALS.len()];
    let mut stopped = false;
    for k in 0..record.len() {
        for (v, c) in row.iter_mut().zip(&cols) {
            *v = c.and_then(|c| c.get(k).copied()).unwrap_or(f64::NAN);
        }
        if let Some(p) = phase {
            row[p] = 0.0;
        }
        tap.offer(&row, &pick);
        let due = std::time::Duration::from_secs_f64(k as f64 * cfg.sample_time);
        if let Some(wait) = due.checked_sub(start.elapsed()) {
            if wait > std::time::Duration::from_millis(5) {
                std::thread::sleep(wait);
            }
        }
        if stop.load(Ordering::SeqCst) {
            stopped = true;
            break;
        }
    }
    let mut shown = serde_json::to_value(&sim.summary.outcome).unwrap_or_default();
    if stopped {
        shown["reason"] = serde_json::json!("replay stopped by the operator");
        eprintln!("console: replay stopped");
    }
    super::console::finish(Some(console), &args.console, &shown);
    Ok(())
}
