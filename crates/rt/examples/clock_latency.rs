//! The machine's own timing, without dss: a cyclictest-like loop that only waits for absolute
//! deadlines at 1 kHz ([`dss_rt::clock::probe`]: sleep + final spin, what the dry run of
//! `dss run` measures for `realtime.latency_probe` s) on a SCHED_FIFO thread pinned to the last
//! CPU, and reports the lateness and the sleep latency. The floor under the loop
//! figures of `examples/loopback.rs`.
//!
//! ```text
//! cargo run --release -p dss-rt --example clock_latency -- 60          # seconds
//! cargo run --release -p dss-rt --example clock_latency -- 60 0        # no spin
//! ```

use std::sync::atomic::AtomicBool;

use dss_rt::clock::probe;
use dss_rt::sched::{self, ThreadSetup, online_cpus};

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

fn main() {
    let mut args = std::env::args().skip(1);
    let seconds: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(10.0);
    let spin: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(100e-6);
    let steal0 = steal();
    let h = std::thread::spawn(move || {
        let r = sched::apply(&ThreadSetup {
            priority: 80,
            cpu: Some(online_cpus() - 1),
            lock_memory: true,
        });
        let n = (seconds * 1000.0) as u64;
        let p = probe(1_000_000, n, spin, &AtomicBool::new(false));
        let over_100us = p.lateness.count_above(100_000);
        let (late, sleep) = (p.lateness, p.sleep);
        (r, late, sleep, over_100us)
    });
    let (r, late, sleep, over) = h.join().expect("the timing thread");
    let steal1 = steal();
    let us = |q: dss_rt::histogram::Quantiles| {
        format!(
            "p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs",
            1e6 * q.p50,
            1e6 * q.p99,
            1e6 * q.p999,
            1e6 * q.max
        )
    };
    println!(
        "{seconds} s at 1 kHz, spin {:.0} µs, SCHED_FIFO {:?}, CPU {:?}, memory locked {}",
        1e6 * spin,
        r.priority,
        r.cpu,
        r.memory_locked
    );
    for w in &r.warnings {
        println!("warning: {w}");
    }
    println!("lateness:      {}", us(late.quantiles()));
    println!("sleep latency: {}", us(sleep.quantiles()));
    println!("samples later than 100 µs: {over}");
    println!(
        "steal time (the hypervisor ran something else): {} ms of {} ms of CPU time",
        10 * (steal1.0 - steal0.0),
        10 * (steal1.1 - steal0.1)
    );
}
