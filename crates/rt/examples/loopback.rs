//! Measure the real-time loop and the link over loopback: a rig server on a thread of its own
//! (SCHED_FIFO 70, CPU 0) and the full `dss run` loop (SCHED_FIFO 80, the last CPU) on the
//! paper's test, for a given duration at 1 kHz; prints the loop's lateness quantiles, missed
//! deadlines and the link's round trip, and the machine's load beside them.
//!
//! ```text
//! cargo run --release -p dss-rt --example loopback -- 60            # 60 s of test time
//! cargo run --release -p dss-rt --example loopback -- 60 --set realtime.spin=50e-6
//! ```
//!
//! The same figures come from two processes with the command-line tool:
//! `dss rig serve examples/realtime-loopback.toml --cpu 0 --once &` and
//! `dss run examples/realtime-loopback.toml --rig udp://127.0.0.1:9000 --set duration=60`.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use dss_rt::sched::{self, ThreadSetup};

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

/// Jiffies the hypervisor gave to others while this VM wanted to run (`steal` of /proc/stat), and
/// all jiffies (user..steal), over both CPUs.
fn steal() -> (u64, u64) {
    let text = std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let v: Vec<u64> = text
        .lines()
        .next()
        .unwrap_or("")
        .split_whitespace()
        .skip(1)
        .filter_map(|x| x.parse().ok())
        .collect();
    (v.get(7).copied().unwrap_or(0), v.iter().take(8).sum())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let duration: f64 = args.next().map_or(Ok(60.0), |a| a.parse())?;
    let mut overrides = vec![
        format!("duration={duration}"),
        "realtime.rehearse=false".to_string(),
    ];
    while let Some(a) = args.next() {
        if a == "--set" {
            overrides.push(args.next().ok_or("--set needs KEY=VALUE")?);
        }
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/realtime-loopback.toml");
    let (cfg, rt) = dss_rt::load(&path, &overrides)?;
    let mut server = dss_rt::RigServer::bind(
        "127.0.0.1:0".parse()?,
        &cfg.rig,
        rt.server_options(cfg.sample_time),
    )?;
    let addr = server.local_addr()?;
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let handle = std::thread::spawn(move || {
        let r = sched::apply(&ThreadSetup {
            priority: 70,
            cpu: Some(0),
            lock_memory: false,
        });
        (r, server.serve_session(&s))
    });
    let out = std::env::temp_dir().join("dss-rt-loopback");
    let opts = dss_rt::RunOptions {
        rig: addr,
        out_dir: out.clone(),
        dry_run: false,
        figures: false,
        stop: dss_rt::interrupt::flag()?,
        alloc_probe: None,
    };
    let before = load();
    let steal0 = steal();
    let report = dss_rt::run(&cfg, &rt, &opts, &|_, _| {})?;
    let (server_thread, session) = handle.join().map_err(|_| "the server thread failed")?;
    let session = session?.ok_or("no session")?;
    let s = &report.summary;
    let t = s.timing.as_ref().ok_or("no timing")?;
    let q = |x: &dss_rt::histogram::Quantiles| {
        format!(
            "p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs",
            1e6 * x.p50,
            1e6 * x.p99,
            1e6 * x.p999,
            1e6 * x.max
        )
    };
    let steal1 = steal();
    println!(
        "load average before: {before}, after: {}; steal time {} ms of {} ms",
        load(),
        10 * (steal1.0 - steal0.0),
        10 * (steal1.1 - steal0.1)
    );
    match &s.outcome {
        Some(o) => println!("outcome: {} ({})", o.headline(), o.reason),
        None => println!(
            "dry run: {}",
            s.dry_run.failure().unwrap_or("passed".into())
        ),
    }
    println!(
        "loop thread: SCHED_FIFO {:?}, CPU {:?}; rig thread: SCHED_FIFO {:?}, CPU {:?}",
        t.thread.priority, t.thread.cpu, server_thread.priority, server_thread.cpu
    );
    println!("samples: {} ({} of the test)", t.samples, t.test_samples);
    println!("lateness:      {}", q(&t.lateness_s));
    println!("sleep latency: {}", q(&t.sleep_latency_s));
    println!("compute:       {}", q(&t.compute_s));
    println!(
        "missed deadlines (command later than {:.0} µs): {}; overruns (> 1 sample late): {}; rig held a command: {}",
        1e6 * t.deadline_budget_s,
        t.missed_deadlines,
        t.overruns,
        session.held
    );
    println!(
        "measurements missed: {} (longest run {}), late {}",
        s.link.stats.missed_samples, s.link.stats.max_consecutive_missed, s.link.stats.late
    );
    println!(
        "round trip ({} heartbeats): {}",
        s.link.rtt_s.count,
        q(&s.link.rtt_s)
    );
    println!("rig tick lateness: {}", q(&session.tick_lateness_s));
    println!("log: {}", out.join("timeseries.csv").display());
    Ok(())
}
