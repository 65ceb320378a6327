//! A free-running raw target (docs/lab-links.md, timing, arrangement 2): a Simulink Real-Time /
//! dSPACE model that ticks on its own clock at T·(1 + ε) — ε some hundreds of ppm off dss's —
//! reads the latest command at each tick, steps its rig and sends its measurement with the
//! latest counter + 1. With `link.clock = "target"` dss puts its sample instants half a period
//! before the target's tick and follows its drift ([`dss_rt::peer_clock`]): the test completes,
//! `summary.json` reports the drift in ppm, and past `link.max_drift_ppm` the test stops with a
//! typed outcome (aborted, link: `clock_drift`).
//!
//! The peer is written here from the documented layout (Byte Unpack {uint32, double}, Byte
//! Pack {uint32, double, double}, little-endian), not with dss's encoder; its ticks are its own
//! `Instant` deadlines (sleeping: the loaded machine's wake-ups are its jitter, plus the jitter
//! it is given; a tick it wakes a period late for is skipped). dss times the answers by the
//! kernel's receive stamps and fits the drift to its clean windows only, so the stalls of this
//! shared VM (either side's) neither fool the drift's size nor its sign. The tests run one at a
//! time (a mutex) so that their loops do not compete.

mod common;

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use common::*;
use dss_rig::{Rig, VirtualRig};
use dss_rt::RunReport;

/// What the peer did.
#[derive(Debug, Default)]
struct Ticks {
    ticks: u64,
    steps: u64,
    overruns: u64,
}

/// A target free-running at `ts`·(1 + `ppm`·10⁻⁶), each tick displaced by up to ± `jitter` s
/// (a fixed pseudo-random sequence), ticks it woke too late for skipped: Byte Unpack of the latest command datagram, the rig stepped
/// with it (held when none came), Byte Pack of {latest counter + 1, x_p, f_p}. Counters from
/// 2³¹ (the dry run's) and 2³² − 1 (the start) are answered with the rest position.
fn free_running_peer(
    sock: UdpSocket,
    mut rig: VirtualRig,
    ts: f64,
    ppm: f64,
    jitter: f64,
    stop: Arc<AtomicBool>,
) -> Ticks {
    sock.set_nonblocking(true).unwrap();
    let rest = rig.start().unwrap();
    let period = ts * (1.0 + ppm * 1e-6);
    let origin = Instant::now();
    let mut seed = 2016u64;
    let mut latest: Option<(u32, f64, SocketAddr)> = None;
    let mut out = Ticks::default();
    let mut buf = [0u8; 64];
    let mut j = 0u64;
    while !stop.load(Ordering::Relaxed) {
        j += 1;
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let r = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let tick = origin + Duration::from_secs_f64(j as f64 * period + 2.0 * r * jitter);
        if let Some(d) = tick.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
        // Woken a period late or more (this loaded VM stalls threads): the ticks missed are
        // skipped, as a real-time target's overrun drops them — not run back to back, no
        // answer sent. The specimen does not wait: the rig is stepped over them holding the
        // command (a virtual rig left behind would answer from the past, and dss's controller
        // would see its delay grow with every stall).
        let behind = (origin.elapsed().as_secs_f64() / period) as u64;
        if behind > j {
            out.overruns += behind - j;
            if let Some((c, u, _)) = latest {
                if c != u32::MAX && c < 1 << 31 {
                    for _ in j..behind {
                        rig.step(u).unwrap();
                    }
                }
            }
            j = behind;
        }
        out.ticks += 1;
        let mut fresh = false;
        while let Ok((n, from)) = sock.recv_from(&mut buf) {
            if n != 12 {
                continue;
            }
            let c = u32::from_le_bytes(buf[0..4].try_into().unwrap());
            let u = f64::from_le_bytes(buf[4..12].try_into().unwrap());
            latest = Some((c, u, from));
            fresh = true;
        }
        let Some((c, u, to)) = latest else { continue };
        let m = if c == u32::MAX || c >= 1 << 31 {
            if !fresh {
                continue;
            }
            rest
        } else {
            out.steps += 1;
            rig.step(u).unwrap()
        };
        let mut d = [0u8; 20];
        d[0..4].copy_from_slice(&c.wrapping_add(1).to_le_bytes());
        d[4..12].copy_from_slice(&m.x_p.to_le_bytes());
        d[12..20].copy_from_slice(&m.f_p.to_le_bytes());
        let _ = sock.send_to(&d, to);
    }
    out
}

/// A run against a free-running peer at `ppm` with `jitter` (s).
fn against_free_runner(overrides: &[&str], ppm: f64, jitter: f64) -> (RunReport, Ticks) {
    let mut o = vec!["link.protocol=\"raw\"", "link.clock=\"target\""];
    o.extend_from_slice(overrides);
    let (cfg, rt) = config(&o);
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = sock.local_addr().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let rig = VirtualRig::new(&cfg.rig).unwrap();
    let (s, ts) = (stop.clone(), cfg.sample_time);
    let priority = rt.realtime.priority;
    let peer = std::thread::spawn(move || {
        // A real-time target: real-time priority where dss's loop has it too, on CPU 0 (as
        // the rig server of the other tests), so that the machine's builds stall it less.
        dss_rt::sched::apply(&dss_rt::sched::ThreadSetup {
            priority: if priority > 0 { priority - 10 } else { 0 },
            cpu: (priority > 0).then_some(0),
            lock_memory: false,
        });
        free_running_peer(sock, rig, ts, ppm, jitter, s)
    });
    let dir = tempfile::tempdir().unwrap();
    let report = dss_rt::run(&cfg, &rt, &options(addr, dir.path()), &|_, _| {}).unwrap();
    stop.store(true, Ordering::Relaxed);
    let ticks = peer.join().unwrap();
    let s = &report.summary;
    assert!(s.dry_run.passed, "{:?}", s.dry_run);
    let timing = s.timing.as_ref().expect("the test ran");
    let csv = Csv::read(&timeseries(dir.path()));
    assert_eq!(csv.rows.len() as u64, timing.samples, "one row per sample");
    assert_controlled_stop(&csv, &rt, cfg.sample_time);
    (report, ticks)
}

/// The drift measured and the samples that came in time, for both signs of the drift.
fn assert_followed(r: &RunReport, t: &Ticks, ppm: f64) {
    let s = &r.summary;
    let o = s.outcome.as_ref().unwrap();
    let st = &s.link.stats;
    let c = s
        .link
        .peer_clock
        .expect("the raw link reports the peer's clock");
    eprintln!(
        "free-running peer at {ppm:+} ppm: measured {:+.1} ppm over {:.1} s, dss's instants moved {:+.0} µs, tick {:.0} µs after dss's instant; {} of {} samples missed, {} late, {} duplicates; {} ticks ({} skipped: the peer stalled), {} steps",
        c.drift_ppm,
        c.measured_s,
        c.shift_us,
        c.phase_us,
        st.missed_samples,
        s.timing.as_ref().unwrap().samples,
        st.late,
        st.duplicates,
        t.ticks,
        t.overruns,
        t.steps
    );
    eprintln!("  {c:?}");
    assert!(o.is_completed(), "{o:?}");
    assert!(c.followed);
    assert!(c.measured_s > 2.0, "{c:?}");
    assert!(
        (c.drift_ppm - ppm).abs() < 50.0,
        "measured {} ppm, the peer runs {ppm} ppm off",
        c.drift_ppm
    );
    // Followed: the whole drift was taken up (less one window's), not slipped across the period.
    let run_s = s.timing.as_ref().unwrap().samples as f64 * 1e-3; // T = 1 ms
    let expected_shift_us = ppm * run_s;
    assert!(
        (c.shift_us - expected_shift_us).abs() < 0.5 * expected_shift_us.abs() + 60.0,
        "moved {} µs, the peer drifted {expected_shift_us} µs",
        c.shift_us
    );
    // Unfollowed, the tick would cross dss's receive deadline (at 300 ppm within 2 s) and
    // every sample from there be missed: a lost link. Followed, a sample is missed where the
    // loaded machine stalled either side: the peer's stalls are its ticks skipped (each
    // answer it did not send is a sample missed), and dss's own stalls must stay rare.
    let samples = s.timing.as_ref().unwrap().samples;
    assert!(
        st.missed_samples.saturating_sub(t.overruns) * 20 < samples,
        "{} of {samples} samples missed, {} of them ticks the peer skipped",
        st.missed_samples,
        t.overruns
    );
    assert_eq!(c.timestamps, "kernel", "{c:?}");
}

/// A target 300 ppm slow, a second target 400 ppm fast with ± 100 µs of jitter on its ticks:
/// both followed over 3 s, their drift measured to some ppm.
#[test]
fn a_free_running_target_that_drifts_is_followed_and_its_drift_reported() {
    let _g = serial();
    let (r, t) = followed_run(&["duration=3"], 300.0, 0.0);
    assert_followed(&r, &t, 300.0);
    let (r, t) = followed_run(&["duration=3"], -400.0, 100e-6);
    assert_followed(&r, &t, -400.0);
}

/// [`against_free_runner`] for a test that must complete: a run that did not while the machine
/// starved either side (the peer skipped 20 or more ticks — once 370 at load 7, and the
/// controller's command then jerked to the stroke interlock — or dss's loop or link starved, as
/// [`starved`] tells) is tried again, up to three times, saying so.
fn followed_run(overrides: &[&str], ppm: f64, jitter: f64) -> (RunReport, Ticks) {
    for attempt in 1..=3 {
        let (r, t) = against_free_runner(overrides, ppm, jitter);
        let completed = r.summary.outcome.as_ref().is_some_and(|o| o.is_completed());
        if !completed && (t.overruns >= 20 || starved(&r)) && attempt < 3 {
            eprintln!(
                "attempt {attempt}: {:?} while the peer skipped {} ticks; again",
                r.summary.outcome, t.overruns
            );
            continue;
        }
        return (r, t);
    }
    unreachable!("the last attempt returns")
}

/// A target whose clock runs 600 ppm off when the description accepts 200 ppm: once the drift
/// has been measured for a second, the test stops with the typed outcome (aborted, link) and
/// the interlock `clock_drift`; the rig is brought to rest.
#[test]
fn a_target_drifting_past_the_bound_stops_the_test() {
    let _g = serial();
    let (r, t) = against_free_runner(&["duration=3", "link.max_drift_ppm=200"], 600.0, 0.0);
    let s = &r.summary;
    let o = s.outcome.as_ref().unwrap();
    assert_eq!(o.exit_status(), dss::outcome::exit::ABORTED, "{o:?}");
    assert_eq!(s.interlock.as_deref(), Some("clock_drift"), "{o:?}");
    assert!(o.reason.contains("link.max_drift_ppm"), "{}", o.reason);
    let at = o.stopped_at_s().unwrap();
    let c = s.link.peer_clock.unwrap();
    eprintln!(
        "free-running peer at +600 ppm, bound 200 ppm: stopped at {at} s; the peer skipped {} ticks, {} of {} samples missed; {c:?}",
        t.overruns,
        s.link.stats.missed_samples,
        s.timing.as_ref().unwrap().samples
    );
    // The kernel's receive times and the clean windows' fit: sign and size are the peer's,
    // whatever either side's stalls.
    assert!((c.drift_ppm - 600.0).abs() < 50.0, "{c:?}");
    assert!((1.0..2.0).contains(&at), "stopped at {at} s");
    assert!(s.stop.as_ref().unwrap().reached);
}

/// A bad bound names its key.
#[test]
fn a_bad_drift_bound_names_its_key() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/enokida2016.toml");
    let e = dss_rt::load(
        &path,
        &[
            "link.protocol=\"raw\"".to_string(),
            "link.max_drift_ppm=-5".to_string(),
        ],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("link.max_drift_ppm"), "{e}");
}
