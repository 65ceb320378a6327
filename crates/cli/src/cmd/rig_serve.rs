//! `dss rig serve`: the description's virtual rig as a real-time process on a UDP port.

use std::path::PathBuf;
use std::sync::atomic::Ordering;

use anyhow::Context;
use dss_rt::sched::{self, ThreadSetup};

use crate::common::Overrides;

/// Serve the description's virtual rig (`[rig]`) over UDP for `dss run`: the rig steps on its own
/// clock at the sample rate, applies each command at its tick (a fraction `realtime.tick_phase` of
/// T after the sample instant), answers with the measurement of the next instant, holds the last
/// command (flagged DEADLINE_MISS) when one is missing, and after `realtime.watchdog` without
/// commands trips (INTERLOCK) and ramps itself to rest. The protocol is docs/protocol.md.
///
/// Faults for testing the controller's side come from the `[faults]` table or the flags below
/// (flags win), seeded: packet faults act on the measurement datagrams.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "EXAMPLES:\n  dss rig serve examples/realtime-loopback.toml --listen 127.0.0.1:9000\n  dss rig serve examples/realtime-loopback.toml --listen 0.0.0.0:9000 --drop 0.01 --reorder 0.01 --fault-seed 7\n  dss rig serve examples/realtime-loopback.toml --sensor-spike 2.0 --sensor-channel f_p_N --spike-value 20e3\n  dss rig serve examples/realtime-loopback.toml --stop-answering 3.0 --once\n  dss rig serve examples/realtime-raw.toml --listen 127.0.0.1:9001        # raw UDP profile ([link], docs/lab-links.md)\n  dss rig serve examples/realtime-raw.toml --free-run-ppm 300   # a target keeping its own clock, 300 ppm slow (run with --set 'link.clock=\"target\"')\n  dss rig serve --protocol openfresco --listen 127.0.0.1:8090 examples/openfresco.toml [--ideal]   # docs/openfresco.md\n  dss rig serve --protocol openfresco --transport udp --listen 127.0.0.1:8090 examples/openfresco.toml   # genericClient ... -udp\n  dss rig serve --protocol openfresco --rig udp://127.0.0.1:9000 --listen 127.0.0.1:8090 examples/openfresco.toml   # the site drives the rig at :9000 through [link]\n  dss rig serve examples/realtime-loopback.toml --console 127.0.0.1:8089   # the rig's side in a browser (docs/console.md)\n\nStops on Ctrl-C (a session in progress is told so with a Bye)."
)]
pub struct Args {
    /// The test description (TOML); its [rig], [realtime], [safety] and [faults] are used.
    pub config: PathBuf,
    /// Address and UDP port to listen on.
    #[arg(long, default_value = "127.0.0.1:9000", value_name = "ADDR")]
    pub listen: String,
    /// Serve one session, then exit with the status of how its test ended (the session
    /// report's `outcome`: the one the controller told in its Bye, or the link's loss; with
    /// --protocol openfresco the hybrid test's): 0 completed (or no test ran: a dry run, a
    /// refused session), 3 diverged, 4 aborted (Ctrl-C, the link, a rig fault) or sensor
    /// fault, 5 rig limit. Without --once: 0.
    #[arg(long)]
    pub once: bool,
    /// The protocol: "dss" (docs/protocol.md) or "raw" (the fixed-layout datagrams of the
    /// description's [link] table, as a Simulink Real-Time/dSPACE/LabVIEW target sends them:
    /// docs/lab-links.md), or "openfresco" (TCP: the experimental site of OpenSees's
    /// genericClient element, docs/openfresco.md). Default: [link] protocol, else dss.
    #[arg(long, value_parser = ["dss", "raw", "openfresco"], value_name = "NAME")]
    pub protocol: Option<String>,
    /// With --protocol openfresco: an ideal actuator (the specimen exactly at OpenSees's trial
    /// response) instead of the description's virtual rig.
    #[arg(long)]
    pub ideal: bool,
    /// With --protocol openfresco: "tcp" (genericClient's default) or "udp" (genericClient
    /// ... -udp: one datagram per message after a one-byte handshake, docs/openfresco.md).
    /// (The dss protocol and the raw profile are UDP only.)
    #[arg(long, value_parser = ["tcp", "udp"], value_name = "NAME")]
    pub transport: Option<String>,
    /// With --protocol openfresco: drive the rig at udp://HOST:PORT (another `dss rig serve`,
    /// or the lab's rig controller) through the description's [link] (dss's protocol, or the
    /// raw profile) instead of the virtual rig; one link session per OpenSees session.
    #[arg(long, value_name = "udp://HOST:PORT")]
    pub rig: Option<String>,
    /// With the raw profile: free-run as a target that keeps its own clock (for `dss run`
    /// with [link] clock = "target", docs/lab-links.md): from the start on, tick every
    /// T·(1 + P·10⁻⁶) and send a measurement at each tick whether or not a command came, with
    /// the latest command applied (P: its crystal's drift in ppm, e.g. 300 or -400).
    #[arg(long, value_name = "P", allow_hyphen_values = true)]
    pub free_run_ppm: Option<f64>,
    /// Fraction of measurement datagrams dropped.
    #[arg(long, value_name = "P")]
    pub drop: Option<f64>,
    /// Delay (s) added to measurement datagrams (all, or --delay-fraction of them).
    #[arg(long, value_name = "S")]
    pub delay: Option<f64>,
    /// Fraction of measurement datagrams delayed.
    #[arg(long, value_name = "P")]
    pub delay_fraction: Option<f64>,
    /// Fraction of measurement datagrams sent twice.
    #[arg(long, value_name = "P")]
    pub duplicate: Option<f64>,
    /// Fraction of measurement datagrams held back behind the next one.
    #[arg(long, value_name = "P")]
    pub reorder: Option<f64>,
    /// Fraction of measurement datagrams with one bit flipped.
    #[arg(long, value_name = "P")]
    pub corrupt: Option<f64>,
    /// Test time (s) from which the packet faults act.
    #[arg(long, value_name = "S")]
    pub faults_after: Option<f64>,
    /// The sensor reads NaN from this test time (s) on.
    #[arg(long, value_name = "T")]
    pub sensor_nan: Option<f64>,
    /// The sensor freezes at this test time (s).
    #[arg(long, value_name = "T")]
    pub sensor_stuck: Option<f64>,
    /// The sensor spikes by --spike-value for one sample at this test time (s).
    #[arg(long, value_name = "T")]
    pub sensor_spike: Option<f64>,
    /// Channel of the sensor faults: x_p_m or f_p_N.
    #[arg(long, default_value = "x_p_m", value_name = "NAME")]
    pub sensor_channel: String,
    /// Size of the spike (m or N).
    #[arg(long, default_value_t = 0.02, value_name = "V")]
    pub spike_value: f64,
    /// The rig stops answering (and reading) at this test time (s).
    #[arg(long, value_name = "T")]
    pub stop_answering: Option<f64>,
    /// Seed of the packet faults.
    #[arg(long, value_name = "N")]
    pub fault_seed: Option<u64>,
    /// SCHED_FIFO priority of the rig's thread (0: normal scheduling).
    #[arg(long, default_value_t = 70, value_name = "N")]
    pub priority: u8,
    /// Pin the rig's thread to this CPU.
    #[arg(long, value_name = "N")]
    pub cpu: Option<usize>,
    /// Print each session's report as one JSON line.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub console: super::console::ConsoleArgs,
    #[command(flatten)]
    pub overrides: Overrides,
}

impl Args {
    /// The fault flags as `--set faults.…` overrides.
    fn fault_overrides(&self) -> Vec<String> {
        let mut o = Vec::new();
        for (key, v) in [
            ("drop", self.drop),
            ("delay", self.delay),
            ("delay_fraction", self.delay_fraction),
            ("duplicate", self.duplicate),
            ("reorder", self.reorder),
            ("corrupt", self.corrupt),
            ("after", self.faults_after),
            ("stop_answering", self.stop_answering),
        ] {
            if let Some(v) = v {
                o.push(format!("faults.{key}={v:?}"));
            }
        }
        if let Some(s) = self.fault_seed {
            o.push(format!("faults.seed={s}"));
        }
        let mut sensors = Vec::new();
        let ch = &self.sensor_channel;
        if let Some(t) = self.sensor_nan {
            sensors.push(format!(
                "{{ kind = \"nan\", channel = \"{ch}\", at = {t:?} }}"
            ));
        }
        if let Some(t) = self.sensor_stuck {
            sensors.push(format!(
                "{{ kind = \"stuck\", channel = \"{ch}\", at = {t:?} }}"
            ));
        }
        if let Some(t) = self.sensor_spike {
            sensors.push(format!(
                "{{ kind = \"spike\", channel = \"{ch}\", at = {t:?}, value = {:?} }}",
                self.spike_value
            ));
        }
        if !sensors.is_empty() {
            o.push(format!("faults.sensor=[{}]", sensors.join(", ")));
        }
        o
    }
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let mut overrides = args.overrides.set.clone();
    overrides.extend(args.fault_overrides());
    let (cfg, rt) = dss_rt::load(&args.config, &overrides)?;
    let addr: std::net::SocketAddr = args.listen.parse().with_context(|| {
        format!(
            "--listen {}: expected ADDRESS:PORT, e.g. 127.0.0.1:9000",
            args.listen
        )
    })?;
    let stop = dss_rt::interrupt::flag()?;
    let report = sched::apply(&ThreadSetup {
        priority: args.priority,
        cpu: args.cpu,
        lock_memory: rt.realtime.lock_memory,
    });
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    let opts = rt.server_options(cfg.sample_time);
    let title = format!("rig of {}", args.config.display());
    let mut console =
        super::console::start_rig(&args.console, stop.clone(), cfg.sample_time, &title)?;
    let tap = console.as_mut().and_then(|c| c.take_tap());
    let code = serve(&args, &cfg, &rt, opts, addr, &stop, tap, console.as_ref());
    super::console::finish_rig(console, &args.console);
    code
}

/// The session loop of the protocol asked for; `tap`/`console`: the rig's console.
#[allow(clippy::too_many_arguments)]
fn serve(
    args: &Args,
    cfg: &dss::TestConfig,
    rt: &dss_rt::RtSettings,
    opts: dss_rt::ServerOptions,
    addr: std::net::SocketAddr,
    stop: &std::sync::atomic::AtomicBool,
    tap: Option<dss_rt::console::rig::RigTap>,
    console: Option<&dss_rt::console::rig::RigConsole>,
) -> anyhow::Result<u8> {
    let ended = |r: serde_json::Value| {
        if let Some(c) = console {
            c.session_ended(r);
        }
    };
    let raw = match args.protocol.as_deref() {
        Some(p) => p == "raw",
        None => rt.link.protocol == dss_rt::raw::Protocol::Raw,
    };
    if args.free_run_ppm.is_some() && !raw {
        anyhow::bail!(
            "--free-run-ppm is for the raw profile (--protocol raw, or [link] protocol = \"raw\"): a target keeping its own clock"
        );
    }
    if args.protocol.as_deref() == Some("openfresco") {
        return serve_openfresco(args, cfg, rt, opts, stop, tap, &ended);
    }
    if args.rig.is_some() {
        anyhow::bail!("--rig is for --protocol openfresco (the site driving a real rig)");
    }
    if args.transport.as_deref() == Some("tcp") {
        anyhow::bail!(
            "--transport tcp is for --protocol openfresco: the dss protocol and the raw profile are UDP"
        );
    }
    if raw {
        let mut server =
            dss_rt::raw_server::RawServer::bind(addr, &cfg.rig, &rt.link, opts, cfg.sample_time)?;
        if let Some(ppm) = args.free_run_ppm {
            server.set_free_run(ppm)?;
        }
        if let Some(t) = tap {
            server.set_console(t);
        }
        outln!(
            "dss rig serve: listening on udp://{} (raw profile of [link]{})",
            server.local_addr()?,
            args.free_run_ppm.map_or(String::new(), |p| format!(
                ", free-running at T·(1 {} {} ppm)",
                if p < 0.0 { '-' } else { '+' },
                p.abs()
            ))
        );
        outln!("  {}", server.description());
        let json = args.json;
        let served = server.serve(stop, args.once.then_some(1), &mut |r| {
            ended(serde_json::to_value(r).unwrap_or_default());
            print_session(json, r)
        })?;
        if stop.load(Ordering::Relaxed) {
            eprintln!("dss rig serve: stopped after {served} session(s)");
        }
        return Ok(crate::EXIT_OK);
    }
    let mut server = dss_rt::RigServer::bind(addr, &cfg.rig, opts.clone())?;
    if let Some(t) = tap {
        server.set_console(t);
    }
    let local = server.local_addr()?;
    outln!("dss rig serve: listening on udp://{local}");
    outln!("  {}", server.description());
    outln!(
        "  T = {} s, tick at {:.0} % of T, watchdog {} samples{}",
        cfg.sample_time,
        100.0 * opts.tick_phase,
        opts.watchdog_samples,
        if opts.faults.is_none() {
            String::new()
        } else {
            format!(", faults: {}", serde_json::to_string(&opts.faults)?)
        }
    );
    let json = args.json;
    let mut code = crate::EXIT_OK;
    let served = server.serve(stop, args.once.then_some(1), &mut |r| {
        ended(serde_json::to_value(r).unwrap_or_default());
        code = r
            .outcome
            .as_ref()
            .map_or(crate::EXIT_OK, |o| o.exit_status());
        print_session(json, r)
    })?;
    if stop.load(Ordering::Relaxed) {
        eprintln!("dss rig serve: stopped after {served} session(s)");
    }
    Ok(if args.once { code } else { crate::EXIT_OK })
}

/// One session's report on stdout: a line, or JSON.
fn print_session(json: bool, r: &dss_rt::SessionReport) {
    if json {
        match serde_json::to_string(r) {
            Ok(s) => {
                if let Err(e) = crate::common::write_stdout(format_args!("{s}\n")) {
                    eprintln!("error: {e}");
                }
            }
            Err(e) => eprintln!("error: session report: {e}"),
        }
    } else {
        let f = &r.faults;
        let injected = if f == &Default::default() {
            String::new()
        } else {
            format!(
                "; injected: {} dropped, {} delayed, {} duplicated, {} reordered, {} corrupted, {} sensor samples, {} silenced",
                f.dropped,
                f.delayed,
                f.duplicated,
                f.reordered,
                f.corrupted,
                f.sensor_samples,
                f.silenced
            )
        };
        let line = format!(
            "session {} from {}: {} samples, {} commands ({} late, {} held), {} datagrams rejected{}{}; {}",
            r.session,
            r.peer,
            r.ticks,
            r.commands,
            r.commands_late,
            r.held,
            r.link.rejected() + r.link.duplicates + r.before_session.rejected(),
            r.watchdog_tripped_at_s
                .map_or(String::new(), |t| format!(", watchdog tripped at {t:.3} s")),
            injected,
            r.end
        );
        if let Err(e) = crate::common::write_stdout(format_args!("{line}\n")) {
            eprintln!("error: {e}");
        }
    }
}

/// `--protocol openfresco`: OpenSees's genericClient elements over TCP or UDP.
fn serve_openfresco(
    args: &Args,
    cfg: &dss::TestConfig,
    rt: &dss_rt::RtSettings,
    opts: dss_rt::ServerOptions,
    stop: &std::sync::atomic::AtomicBool,
    tap: Option<dss_rt::console::rig::RigTap>,
    ended: &dyn Fn(serde_json::Value),
) -> anyhow::Result<u8> {
    use dss_rt::openfresco::{Actuator, OpenFrescoSite, TransportKind};
    let addr: std::net::SocketAddr = args.listen.parse().with_context(|| {
        format!(
            "--listen {}: expected ADDRESS:PORT, e.g. 127.0.0.1:8090",
            args.listen
        )
    })?;
    let actuator = if args.ideal {
        Actuator::Ideal
    } else {
        Actuator::Rig
    };
    let kind = if args.transport.as_deref() == Some("udp") {
        TransportKind::Udp
    } else {
        TransportKind::Tcp
    };
    let mut site = OpenFrescoSite::bind(addr, kind, &cfg.rig, opts, actuator)?
        .with_compensation(cfg.controller.hs)?;
    if let Some(url) = &args.rig {
        if args.ideal {
            anyhow::bail!("--ideal and --rig exclude each other: the ideal actuator drives no rig");
        }
        site = site.with_rig_link(dss_rt::parse_rig_url(url)?, rt.clone());
    }
    if let Some(t) = tap {
        site.set_console(t);
    }
    outln!(
        "dss rig serve: listening on {}://{} (OpenFresco experimental site)",
        kind.name(),
        site.local_addr()?
    );
    outln!("  {}", site.description());
    let json = args.json;
    let mut code = crate::EXIT_OK;
    let served = site.serve(stop, args.once.then_some(1), &mut |r| {
        ended(serde_json::to_value(r).unwrap_or_default());
        code = r.outcome.as_ref().map_or(crate::EXIT_OK, |o| o.exit_status());
        let line = if json {
            serde_json::to_string(r).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
        } else {
            format!(
                "session from {}: {} trials, {} forces, {} commits, {} rig samples, up to t = {:.3} s, peak |d| {:.2} mm, peak |f| {:.2} kN; {}",
                r.peer,
                r.trials,
                r.forces,
                r.commits,
                r.rig_samples,
                r.last_time_s,
                1e3 * r.peak_displacement_m,
                1e-3 * r.peak_force_N,
                r.end
            )
        };
        if let Err(e) = crate::common::write_stdout(format_args!("{line}\n")) {
            eprintln!("error: {e}");
        }
    })?;
    if stop.load(Ordering::Relaxed) {
        eprintln!("dss rig serve: stopped after {served} session(s)");
    }
    Ok(if args.once { code } else { crate::EXIT_OK })
}
