//! `dss run`: a real-time substructured test against a rig over the UDP link.

use std::path::PathBuf;

use crate::common::{MotionArgs, OutputArgs, Overrides, claim_out, finish_out, progress_bar};

/// Run the test in real time against a rig reached over UDP (docs/protocol.md), e.g. the virtual
/// rig of `dss rig serve`: the dry run's checks (an offline rehearsal, the link, the channel map,
/// the round trip, the initial offsets, the limits, the scheduling), then the loop at the sample
/// rate on a dedicated real-time thread, with the safety interlocks of `[safety]`.
///
/// Any interlock, a lost link, a sensor fault, the rig's interlock, a divergence or Ctrl-C stops
/// the test the controlled way: the command ramps to `safety.safe_position` with limited velocity
/// and acceleration, the data are kept. Writes DIR/timeseries.csv (every sample: all channels of
/// `dss simulate`, then phase, loop timing and link counters) and DIR/summary.json (mode, outcome,
/// reason and time, dry-run checks, lateness quantiles, missed deadlines, link statistics, the
/// evaluation of `dss simulate`) and, unless --no-plots, its figures.
///
/// Before the rig moves, the dry run also checks that DIR can hold the whole log (free space for
/// its bound, reserved with fallocate where the filesystem can: realtime.preallocate) and
/// measures this machine's wake-up lateness for realtime.latency_probe s (it fails when the 99th
/// percentile is above realtime.max_wake_lateness, one sample time by default, and says what to
/// change). Ctrl-C during the dry run ends it at once; the rig is not started. If the log cannot
/// be written during the test (disk full, I/O error), the test stops the controlled way, the log
/// ends at its last complete row, and the verdict and summary go to stderr and, if DIR cannot
/// take summary.json, to the system's temporary directory (the path is printed).
///
/// DIR holds only this run's files: those of an earlier dss run there are removed, other files
/// refuse the folder unless --force; the record of an earlier real-time test is replaced only
/// with --force.
///
/// Exit status: the outcome's, as for `dss simulate` — 0 completed (or the dry run passed), 3
/// diverged or tracking lost, 4 aborted (an interlock, the link, lost real time, the log failing,
/// Ctrl-C, also during the dry run) or a sensor fault, 5 the rig's stroke or force limit; 1 the
/// dry run failed or an error.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss rig serve examples/realtime-loopback.toml --listen 127.0.0.1:9000 &\n  dss run examples/realtime-loopback.toml --rig udp://127.0.0.1:9000 --dry-run\n  dss run examples/realtime-loopback.toml --rig udp://127.0.0.1:9000 --out out/run\n  dss run examples/realtime-loopback.toml --rig udp://127.0.0.1:9000 --set duration=60 --set safety.stroke=0.1"
)]
pub struct Args {
    /// The test description (TOML), with optional [realtime], [safety] tables.
    pub config: PathBuf,
    /// The rig: udp://HOST:PORT. It speaks dss's protocol, or the raw profile of the
    /// description's [link] table (protocol = "raw": fixed-layout datagrams for Simulink
    /// Real-Time/dSPACE/LabVIEW targets, docs/lab-links.md).
    #[arg(long, value_name = "udp://HOST:PORT")]
    pub rig: String,
    /// Only the checks: link, channel map, round trip, initial offsets, limits, rehearsal.
    #[arg(long)]
    pub dry_run: bool,
    /// Override the description's scheme.
    #[arg(long, value_parser = ["hs", "lsc", "nlsc"])]
    pub scheme: Option<String>,
    /// SCHED_FIFO priority of the loop (overrides realtime.priority; 0: normal scheduling).
    #[arg(long, value_name = "N")]
    pub priority: Option<u8>,
    /// CPU to pin the loop to: an index, "last" or "none" (overrides realtime.cpu).
    #[arg(long, value_name = "CPU")]
    pub cpu: Option<String>,
    #[command(flatten)]
    pub motion: MotionArgs,
    #[command(flatten)]
    pub console: super::console::ConsoleArgs,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Output directory.
    #[arg(long, default_value = "out/run", value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Diagnostic: switch the console's streaming on and off in alternating blocks of S seconds
    /// of test time (block 0 on) and keep the loop's lateness, missed deadlines and own CPU time
    /// per block, written to DIR/console_blocks.json with the paired differences (on − off) on
    /// stderr (dss_rt::console::blocks; scripts/console_lateness.sh). Needs --console.
    #[arg(long, value_name = "S", hide = true, requires = "console")]
    pub console_blocks: Option<f64>,
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let mut overrides = args.overrides.set.clone();
    if let Some(s) = &args.scheme {
        overrides.push(format!("controller.scheme={s}"));
    }
    if let Some(p) = args.priority {
        overrides.push(format!("realtime.priority={p}"));
    }
    if let Some(c) = &args.cpu {
        let v = if c.parse::<usize>().is_ok() {
            c.clone()
        } else {
            format!("\"{c}\"")
        };
        overrides.push(format!("realtime.cpu={v}"));
    }
    let (mut cfg, rt) = dss_rt::load(&args.config, &overrides)?;
    crate::common::resolve_auto(&mut cfg)?;
    if let Some(spec) = args.motion.spec()? {
        cfg.ground_motion = spec;
    }
    let rig = dss_rt::parse_rig_url(&args.rig)?;
    let out = claim_out(&args.out, "run", &[], args.output.force())?;
    let result = run_into(&args, &cfg, &rt, rig);
    // A test that moved the rig cannot be made again: its record is not replaced unless forced.
    let ran = match &result {
        Ok((_, ran)) => *ran,
        Err(_) => args.out.join("timeseries.csv").exists(),
    };
    finish_out(&out, ran);
    result.map(|(code, _)| code)
}

/// The run; returns the exit status and whether the rig was started.
fn run_into(
    args: &Args,
    cfg: &dss::TestConfig,
    rt: &dss_rt::RtSettings,
    rig: std::net::SocketAddr,
) -> anyhow::Result<(u8, bool)> {
    let stop = dss_rt::interrupt::flag()?;
    let title = cfg
        .title
        .clone()
        .unwrap_or_else(|| args.config.display().to_string());
    let console = super::console::start(&args.console, stop.clone(), cfg.sample_time, &title)?;
    if let Some(c) = &console {
        c.set_limits(dss_rt::console::limits_of(&rt.safety));
        c.keep_off_cpu(rt.thread_setup().cpu);
        if let Some(b) = args.console_blocks {
            if !c.alternate(b, cfg.sample_time) {
                anyhow::bail!(
                    "--console-blocks {b}: expected a block of at least ten samples ({} s)",
                    10.0 * cfg.sample_time
                );
            }
        }
    }
    let opts = dss_rt::RunOptions {
        rig,
        out_dir: args.out.clone(),
        dry_run: args.dry_run,
        figures: args.output.figures(),
        stop,
        alloc_probe: None,
    };
    let pb = progress_bar(args.output.quiet || args.dry_run, 0, "real time");
    let progress = |k: usize, n: usize| {
        pb.set_length(n as u64);
        pb.set_position(k as u64);
    };
    // The console, if any, watches the rows on the logging thread (never the loop's).
    let report = match &console {
        Some(c) => {
            let mut observer = dss_rt::console::TapObserver::new(c.tap());
            dss_rt::run_observed(cfg, rt, &opts, &progress, &mut observer)
        }
        None => dss_rt::run(cfg, rt, &opts, &progress),
    };
    let shown = match &report {
        Ok(r) => serde_json::to_value(&r.summary.outcome).unwrap_or_default(),
        Err(e) => serde_json::json!({"kind": "error", "reason": e.to_string()}),
    };
    let budget = report
        .as_ref()
        .ok()
        .and_then(|r| r.summary.timing.as_ref())
        .map(|t| t.deadline_budget_s);
    if let Some(blocks) = console
        .as_ref()
        .zip(budget)
        .and_then(|(c, b)| c.blocks_report(b))
    {
        for l in blocks.lines() {
            eprintln!("{l}");
        }
        let path = args.out.join("console_blocks.json");
        let text = serde_json::to_string_pretty(&blocks)?;
        std::fs::write(&path, text + "\n")
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    super::console::finish(console, &args.console, &shown);
    let report = report?;
    pb.finish_and_clear();
    let s = &report.summary;
    outln!("rig: {} ({})", s.rig.address, s.rig.description);
    for c in &s.dry_run.checks {
        outln!(
            "  {} {}: {}",
            if c.ok { "ok  " } else { "FAIL" },
            c.name,
            c.detail
        );
    }
    for w in &s.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(t) = &s.timing {
        if let Some(e) = &s.evaluation {
            outln!("{}", dss::simulation::one_line(e));
        }
        outln!(
            "loop: {} samples, lateness p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; {} missed deadlines (> {:.0} µs), {} overruns; SCHED_FIFO {}, CPU {}",
            t.samples,
            1e6 * t.lateness_s.p50,
            1e6 * t.lateness_s.p99,
            1e6 * t.lateness_s.p999,
            1e6 * t.lateness_s.max,
            t.missed_deadlines,
            1e6 * t.deadline_budget_s,
            t.overruns,
            t.thread.priority.map_or("-".to_string(), |p| p.to_string()),
            t.thread.cpu.map_or("-".to_string(), |c| c.to_string()),
        );
        let l = &s.link.stats;
        outln!(
            "link: round trip p50 {:.1} µs, p99 {:.1} µs; {} measurements missed (longest run {}), {} late, {} duplicates, {} out of order, {} rejected",
            1e6 * s.link.rtt_s.p50,
            1e6 * s.link.rtt_s.p99,
            l.missed_samples,
            l.max_consecutive_missed,
            l.late,
            l.duplicates,
            l.out_of_order,
            l.rejected()
        );
    }
    let verdict = match (&s.outcome, s.dry_run.failure()) {
        (Some(o), _) if o.is_completed() => "COMPLETED".to_string(),
        (Some(o), _) => format!("{}: {}", o.headline(), o.reason),
        (None, None) => "DRY RUN PASSED".to_string(),
        (None, Some(why)) => format!("DRY RUN FAILED: {why}"),
    };
    // When the log or the summary could not be written, the verdict and the summary must not
    // vanish with them: both go to stderr (before stdout, which may be failing too), the summary
    // also to a fallback file.
    let log_error = s.log.as_ref().and_then(|l| l.error.as_deref());
    if let Some(e) = log_error {
        eprintln!("error: {e}");
    }
    if let Some(fb) = &report.summary_fallback {
        eprintln!(
            "error: summary.json could not be written into {}: {}",
            args.out.display(),
            fb.error
        );
        match &fb.path {
            Some(p) => eprintln!("the summary was written to {} instead", p.display()),
            None => eprintln!("the summary could not be written anywhere; here it is:"),
        }
        match serde_json::to_string_pretty(s) {
            Ok(j) => eprintln!("{j}"),
            Err(e) => eprintln!("(the summary could not be formatted: {e})"),
        }
    }
    if log_error.is_some() || report.summary_fallback.is_some() {
        eprintln!("{verdict}");
    }
    outln!("{verdict}");
    if let Some(stop) = &s.stop {
        outln!(
            "  controlled stop: {:.2} mm -> {:.2} mm in {:.3} s (peak {:.3} m/s){}",
            1e3 * stop.from_m,
            1e3 * stop.to_m,
            stop.ramp_s,
            stop.peak_velocity_m_s,
            if stop.rig_acknowledged {
                ""
            } else {
                "; the rig did not acknowledge the end"
            }
        );
    }
    if !args.output.quiet {
        for f in &report.files {
            outln!("  wrote {}", f.display());
        }
    }
    let code = match &s.outcome {
        Some(o) => o.exit_status(),
        None if s.dry_run.passed => crate::EXIT_OK,
        None => crate::EXIT_ERROR,
    };
    Ok((code, s.timing.is_some()))
}
