//! `dss run`: a real-time substructured test against a rig over the UDP link.

use std::path::PathBuf;

use crate::common::{MotionArgs, Overrides, progress_bar};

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
/// Exit status: the outcome's, as for `dss simulate` — 0 completed (or the dry run passed), 3
/// diverged or tracking lost, 4 aborted (an interlock, the link, lost real time, Ctrl-C) or a
/// sensor fault, 5 the rig's stroke or force limit; 1 the dry run failed or an error.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss rig serve examples/realtime-loopback.toml --listen 127.0.0.1:9000 &\n  dss run examples/realtime-loopback.toml --rig udp://127.0.0.1:9000 --dry-run\n  dss run examples/realtime-loopback.toml --rig udp://127.0.0.1:9000 --out out/run\n  dss run examples/realtime-loopback.toml --rig udp://127.0.0.1:9000 --set duration=60 --set safety.stroke=0.1"
)]
pub struct Args {
    /// The test description (TOML), with optional [realtime], [safety] tables.
    pub config: PathBuf,
    /// The rig: udp://HOST:PORT.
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
    pub overrides: Overrides,
    /// Output directory.
    #[arg(long, default_value = "out/run", value_name = "DIR")]
    pub out: PathBuf,
    /// Do not draw figures.
    #[arg(long)]
    pub no_plots: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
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
    if let Some(spec) = args.motion.spec()? {
        cfg.ground_motion = spec;
    }
    let rig = dss_rt::parse_rig_url(&args.rig)?;
    let opts = dss_rt::RunOptions {
        rig,
        out_dir: args.out.clone(),
        dry_run: args.dry_run,
        figures: !args.no_plots,
        stop: dss_rt::interrupt::flag()?,
        alloc_probe: None,
    };
    let pb = progress_bar(args.quiet || args.dry_run, 0, "real time");
    let report = dss_rt::run(&cfg, &rt, &opts, &|k, n| {
        pb.set_length(n as u64);
        pb.set_position(k as u64);
    })?;
    pb.finish_and_clear();
    let s = &report.summary;
    println!("rig: {} ({})", s.rig.address, s.rig.description);
    for c in &s.dry_run.checks {
        println!(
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
            println!("{}", dss::simulation::one_line(e));
        }
        println!(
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
        println!(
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
    println!("{verdict}");
    if let Some(stop) = &s.stop {
        println!(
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
    if !args.quiet {
        for f in &report.files {
            println!("  wrote {}", f.display());
        }
    }
    Ok(match &s.outcome {
        Some(o) => o.exit_status(),
        None if s.dry_run.passed => crate::EXIT_OK,
        None => crate::EXIT_ERROR,
    })
}
