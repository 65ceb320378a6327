//! Each injected fault leads to the documented behaviour: no panic; a controlled stop where the
//! fault makes the test unsafe (link lost, sensor NaN / stuck / spike, rig silent, Ctrl-C, a
//! limit), with the reason and the time; the test goes on where the link merely hiccups (drops,
//! delays, duplicates, reordering, corruption), with every anomaly counted; and the log is
//! complete (one row per sample, test and stop) and a valid CSV in every case.
//!
//! The tests run one at a time (a mutex) so that their real-time loops do not compete; each takes
//! one to three seconds of real time.

mod common;

use std::sync::atomic::Ordering;

use common::*;
use dss::outcome::{DivergenceCause, OutcomeKind, SensorFault};
use dss_rt::RunMode;

/// Run with faults; check the log is complete and return (report, server report, log).
fn faulty(overrides: &[&str]) -> (dss_rt::RunReport, dss_rt::SessionReport, Csv, f64) {
    let (cfg, rt) = config(overrides);
    let dir = tempfile::tempdir().unwrap();
    let (report, server) = run(&cfg, &rt, dir.path());
    assert!(
        report.summary.dry_run.passed,
        "{:?}",
        report.summary.dry_run
    );
    let csv = Csv::read(&timeseries(dir.path()));
    let timing = report.summary.timing.as_ref().expect("the test ran");
    assert_eq!(csv.rows.len() as u64, timing.samples, "one row per sample");
    assert_eq!(report.summary.log.as_ref().unwrap().overflows, 0);
    // Consecutive sample times, test and stop alike.
    let t = csv.values("t_s");
    for (k, w) in t.windows(2).enumerate() {
        assert!(
            (w[1] - w[0] - cfg.sample_time).abs() < 1e-9,
            "row {k}: {w:?}"
        );
    }
    assert_controlled_stop(&csv, &rt, cfg.sample_time);
    (report, server, csv, cfg.sample_time)
}

/// A run that must ride out its faults (see [`common::rides_out`]).
fn goes_on(overrides: &[&str]) -> (dss_rt::RunReport, dss_rt::SessionReport, Csv, f64) {
    rides_out(&faulty, overrides)
}

#[test]
fn dropped_measurements_are_stood_in_for_and_counted_and_the_test_goes_on() {
    let _g = serial();
    let (r, server, csv, _) = goes_on(&["faults.drop=0.03", "faults.after=0.2"]);
    let s = &r.summary;
    let dropped = server.faults.dropped;
    assert!((30..90).contains(&dropped), "dropped {dropped}");
    let st = &s.link.stats;
    // Every measurement sent arrives in time, late, or never: the missed samples are the dropped
    // ones plus those that came late (the rig may drop one or two more while the session closes).
    assert!(
        st.missed_samples <= dropped + st.late,
        "{st:?} vs {dropped}"
    );
    assert!(
        dropped + st.late <= st.missed_samples + 3,
        "{st:?} vs {dropped}"
    );
    // A sample that missed its measurement is flagged in the log.
    let fresh = csv.values("fresh");
    let status = csv.values("rig_status");
    let held = fresh.iter().filter(|&&f| f == 0.0).count() as u64;
    assert_eq!(held, st.missed_samples);
    for (f, s) in fresh.iter().zip(&status) {
        if *f == 0.0 {
            assert!((*s as u32) & dss_rig::RigStatus::LINK_FAULT.0 != 0);
        }
    }
    assert!(st.seq_gaps >= dropped);
}

/// A missed measurement is stood in for by the line through the last two received. Held instead,
/// it is stale by the distance the specimen moved in a sample, and the controller answers with a
/// jerk of the command (on this test about six times the largest command acceleration of the
/// virtual test); extrapolated, the command at the missed samples stays as smooth as in the
/// virtual test.
#[test]
fn extrapolating_missed_measurements_beats_holding_them() {
    let _g = serial();
    let faults = [
        "faults.drop=0.05",
        "faults.after=0.2",
        "faults.seed=11",
        "duration=2",
    ];
    let mut worst = Vec::new();
    for missing in ["hold", "extrapolate"] {
        let mut o = faults.to_vec();
        let m = format!("realtime.missing=\"{missing}\"");
        o.push(&m);
        let (cfg, rt) = config(&o);
        let offline = dss::simulate(&cfg, &mut |_, _| {}).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let (r, server) = run(&cfg, &rt, dir.path());
        assert!(
            r.summary.outcome.as_ref().unwrap().is_completed(),
            "{missing}: {:?}",
            r.summary.outcome
        );
        assert!(server.faults.dropped > 50);
        let csv = Csv::read(&timeseries(dir.path()));
        let phase = csv.values("phase");
        let x = csv.values("x_n_m");
        let x_off = offline.outcome.record.column(dss::engine::ch::X_N);
        let e = (0..phase.len())
            .filter(|&i| phase[i] == 0.0)
            .map(|i| (x[i] - x_off[i]).abs())
            .fold(0.0, f64::max);
        let u = csv.values("u_m");
        let fresh = csv.values("fresh");
        let u_off = offline.outcome.record.column(dss::engine::ch::U);
        let ts = cfg.sample_time;
        // The command's acceleration at the missed samples against the virtual test's largest.
        let dd = |u: &[f64], k: usize| (u[k + 1] - 2.0 * u[k] + u[k - 1]) / (ts * ts);
        let n = phase.iter().filter(|&&p| p == 0.0).count() - 1;
        let jerk = (1..n)
            .filter(|&k| fresh[k] == 0.0)
            .map(|k| dd(&u, k).abs())
            .fold(0.0, f64::max);
        let jerk_off = (1..n).map(|k| dd(u_off, k).abs()).fold(0.0, f64::max);
        eprintln!(
            "{missing}: max |x_n − x_n,virtual| = {:.3} µm; command acceleration at missed samples up to {jerk:.1} m/s² (virtual test: {jerk_off:.1} m/s²)",
            1e6 * e
        );
        worst.push((jerk, jerk_off));
    }
    let ((hold, _), (extrapolate, virtual_max)) = (worst[0], worst[1]);
    // The two runs miss different samples (the injected losses plus whatever the VM's own stalls
    // add), and the figure is a maximum over them: the ratio was 0.13–0.52 over runs on an idle
    // and on a loaded 2-core machine. Extrapolating at least 40 % gentler is the claim.
    assert!(
        extrapolate < 0.6 * hold,
        "extrapolate {extrapolate} vs hold {hold} m/s²"
    );
    // Within the virtual test's own range (held, it is six times that): the bound leaves room
    // for what a stalled two-core VM does to the link (a burst of missed samples in a row, which
    // the line through the last two bridges less well).
    assert!(
        extrapolate < 4.0 * virtual_max,
        "{extrapolate} vs {virtual_max} m/s²"
    );
}

#[test]
fn losing_every_measurement_stops_after_link_loss_samples() {
    let _g = serial();
    let (r, server, _, _) = assert_link_lost(
        &faulty,
        &["faults.drop=1.0", "faults.after=0.5", "safety.link_loss=10"],
        0.5,
    );
    assert!(
        r.summary
            .outcome
            .as_ref()
            .unwrap()
            .reason
            .contains("10 consecutive")
    );
    // The commands of the ramp still reached the rig: it did not trip.
    assert!(server.watchdog_tripped_at_s.is_none());
    assert!(server.end.contains("bye"), "{}", server.end);
}

#[test]
fn a_rig_that_stops_answering_is_a_lost_link_and_its_watchdog_trips() {
    let _g = serial();
    let (r, server, _, _) = assert_link_lost(
        &faulty,
        &[
            "faults.stop_answering=0.5",
            "realtime.session_timeout=0.3",
            "safety.link_loss=10",
        ],
        0.5,
    );
    // The silent rig ignores the ramp's commands: its watchdog trips 50 samples on and it ramps
    // itself to rest.
    let tripped = server.watchdog_tripped_at_s.expect("watchdog");
    assert!((tripped - 0.55).abs() < 0.01, "tripped at {tripped}");
    assert!(server.end.contains("stopped answering"), "{}", server.end);
    assert!(!r.summary.stop.as_ref().unwrap().rig_acknowledged);
}

#[test]
fn late_measurements_are_detected_dropped_and_the_test_goes_on() {
    let _g = serial();
    // 0.8 ms more on 5 % of the measurements: they arrive after the instant they were for.
    let (r, server, _, _) = goes_on(&[
        "faults.delay=0.0008",
        "faults.delay_fraction=0.05",
        "faults.after=0.2",
    ]);
    let s = &r.summary;
    let delayed = server.faults.delayed;
    assert!((40..160).contains(&delayed), "{delayed}");
    let st = &s.link.stats;
    // Late, unless the loop itself was behind when one arrived (a stall of this VM; each such
    // sample is a missed deadline of the loop).
    let behind = s.timing.as_ref().unwrap().missed_deadlines;
    assert!(
        st.late + behind + 1 >= delayed,
        "late {} of {delayed} delayed, {behind} behind",
        st.late
    );
    assert!(st.missed_samples + behind >= delayed);
}

#[test]
fn duplicates_are_dropped_by_their_sequence_number() {
    let _g = serial();
    let (r, server, _, _) = goes_on(&["faults.duplicate=0.05"]);
    let s = &r.summary;
    let dup = server.faults.duplicated;
    assert!((50..160).contains(&dup), "{dup}");
    // The second copy has the first's sequence number: dropped as a duplicate, whenever it
    // arrives.
    let st = &s.link.stats;
    assert_eq!(st.duplicates, dup, "{st:?}");
}

#[test]
fn reordered_measurements_are_detected() {
    let _g = serial();
    let (r, server, _, _) = goes_on(&["faults.reorder=0.05"]);
    let s = &r.summary;
    let re = server.faults.reordered;
    assert!((40..160).contains(&re), "{re}");
    // Held back behind the next one, each arrives after its sample: out of order by sequence
    // number, late by sample index, its sample missed.
    let st = &s.link.stats;
    // (One held back at the session's end may never be sent; one that a stall of this VM held
    // for more than 64 datagrams is "too old" rather than out of order.)
    assert!(
        st.out_of_order <= re && st.out_of_order + st.too_old + 1 >= re,
        "{re} reordered by the rig; {st:?}"
    );
    // Late, unless the loop itself was behind when both reached it (a stall of this VM: it then
    // reads the held-back one in time); each such sample is a missed deadline of the loop.
    let behind = r.summary.timing.as_ref().unwrap().missed_deadlines;
    assert!(st.late + behind >= st.out_of_order, "{behind}: {st:?}");
    assert!(
        st.missed_samples + behind >= st.out_of_order,
        "{behind}: {st:?}"
    );
}

#[test]
fn corrupted_datagrams_fail_their_crc_and_the_test_goes_on() {
    let _g = serial();
    let (r, server, _, _) = goes_on(&["faults.corrupt=0.05"]);
    let s = &r.summary;
    let c = server.faults.corrupted;
    assert!((40..160).contains(&c), "{c}");
    let st = &s.link.stats;
    // A flipped bit is caught by the CRC, or (in the magic or the length) as malformed.
    assert_eq!(st.corrupt + st.malformed, c);
    assert!(st.missed_samples >= c);
}

#[test]
fn a_nan_from_a_sensor_stops_the_test_at_once() {
    let _g = serial();
    let (r, _, csv, _) = assert_nan_stops(&faulty);
    assert!(r.summary.outcome.as_ref().unwrap().reason.contains("force"));
    // The NaN sample is in the log.
    let f = csv.values("f_p_N");
    assert!(f.iter().any(|v| v.is_nan()));
}

#[test]
fn a_stuck_sensor_is_noticed_while_the_command_moves() {
    let _g = serial();
    let (r, _, _, _) = faulty(&[
        "faults.sensor=[{ kind = \"stuck\", channel = \"x_p_m\", at = 0.8 }]",
        "safety.stuck_samples=50",
        "safety.stuck_motion=2e-4",
    ]);
    assert_aborted(&r, "sensor_stuck", (0.849, 1.5));
    assert!(
        r.summary
            .outcome
            .as_ref()
            .unwrap()
            .reason
            .contains("displacement")
    );
}

#[test]
fn a_spike_is_a_sensor_fault() {
    let _g = serial();
    assert_spike_stops(&faulty);
}

#[test]
fn ctrl_c_is_a_controlled_stop() {
    let _g = serial();
    let (cfg, rt) = config(&[]);
    let dir = tempfile::tempdir().unwrap();
    let server = serve(&cfg, &rt, 1);
    let opts = options(server.addr, dir.path());
    let flag = opts.stop.clone();
    let report = std::thread::scope(|s| {
        let h = s.spawn(|| dss_rt::run(&cfg, &rt, &opts, &|_, _| {}));
        // Interrupt 0.7 s into the test (the dry run takes a moment first).
        s.spawn(|| {
            let t0 = std::time::Instant::now();
            loop {
                std::thread::sleep(std::time::Duration::from_millis(5));
                if t0.elapsed().as_secs_f64() > 2.5 || dir.path().join("timeseries.csv").exists() {
                    break;
                }
            }
            std::thread::sleep(std::time::Duration::from_millis(700));
            flag.store(true, Ordering::SeqCst);
        });
        h.join().unwrap().unwrap()
    });
    let _ = server.finish();
    assert_aborted(&report, "interrupted", (0.3, 1.5));
    let csv = Csv::read(&timeseries(dir.path()));
    assert_controlled_stop(&csv, &rt, cfg.sample_time);
}

#[test]
fn the_stroke_interlock_ramps_back_at_limited_velocity() {
    let _g = serial();
    // 10 mm of stroke is reached early in the built-in motion; no rehearsal (it would refuse).
    let (r, server, csv, ts) = faulty(&[
        "safety.stroke=0.010",
        "realtime.rehearse=false",
        "safety.ramp_velocity=0.02",
    ]);
    assert_aborted(&r, "command_stroke", (0.0, 2.0));
    let stop = r.summary.stop.as_ref().unwrap();
    // Stopped before the stroke, early enough to brake within it.
    assert!(
        stop.from_m.abs() > 0.008 && stop.from_m.abs() < 0.010,
        "{stop:?}"
    );
    assert!(
        stop.peak_velocity_m_s <= 0.02 + 1e-9
            || stop.peak_velocity_m_s <= stop.from_velocity_m_s.abs() + 1e-9
    );
    // Back from where it stopped at no more than 20 mm/s (or, where it was already heading back
    // faster, the velocity it stopped at): 8 mm take at least 0.4 s.
    let back = if stop.from_m * stop.from_velocity_m_s >= 0.0 {
        0.02
    } else {
        stop.from_velocity_m_s.abs().max(0.02)
    };
    assert!(stop.ramp_s >= stop.from_m.abs() / back - 1e-3, "{stop:?}");
    let u = csv.values("u_m");
    assert!(
        u.iter().all(|v| v.abs() <= 0.010 + 1e-12),
        "never commanded beyond the stroke"
    );
    assert!(server.end.contains("bye"));
    let _ = ts;
}

#[test]
fn a_failed_dry_run_refuses_the_test_and_a_dry_run_stops_after_the_checks() {
    let _g = serial();
    let (cfg, rt) = config(&["safety.stroke=0.010"]);
    let dir = tempfile::tempdir().unwrap();
    let (r, server) = run(&cfg, &rt, dir.path());
    assert_eq!(r.summary.mode, RunMode::DryRun);
    assert!(r.summary.outcome.is_none() && !r.summary.dry_run.passed);
    assert!(r.summary.dry_run.failure().is_some());
    let failed: Vec<&str> = r
        .summary
        .dry_run
        .checks
        .iter()
        .filter(|c| !c.ok)
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(failed, ["rehearsal"], "{:?}", r.summary.dry_run);
    assert!(!dir.path().join("timeseries.csv").exists());
    assert!(!server.started);

    let (cfg, rt) = config(&[]);
    let server = serve(&cfg, &rt, 1);
    let mut opts = options(server.addr, dir.path());
    opts.dry_run = true;
    let r = dss_rt::run(&cfg, &rt, &opts, &|_, _| {}).unwrap();
    let server = server.finish();
    assert_eq!(r.summary.mode, RunMode::DryRun);
    assert!(
        r.summary.outcome.is_none() && r.summary.dry_run.passed,
        "{:?}",
        r.summary.dry_run
    );
    let names: Vec<&str> = r
        .summary
        .dry_run
        .checks
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(
        names,
        [
            "storage",
            "rehearsal",
            "wake-up latency",
            "link",
            "channel map",
            "round trip",
            "initial offsets",
            "limits",
            "scheduling"
        ]
    );
    assert_eq!(r.summary.link.rtt_s.count, 200);
    assert!(!server.started);
    assert!(server.end.contains("DryRun"), "{}", server.end);
}

#[test]
fn offsets_beyond_their_limit_fail_the_dry_run() {
    let _g = serial();
    let (cfg, rt) = config(&[
        "rig.sensors.lvdt={ range = 0.125, bits = 16, noise_std = 5e-6, offset = 0.002 }",
        "realtime.rehearse=false",
    ]);
    let dir = tempfile::tempdir().unwrap();
    let (r, _) = run(&cfg, &rt, dir.path());
    assert_eq!(r.summary.mode, RunMode::DryRun);
    assert!(r.summary.outcome.is_none() && !r.summary.dry_run.passed);
    assert!(r.summary.dry_run.failure().is_some());
    let c = r.summary.dry_run.checks.iter().find(|c| !c.ok).unwrap();
    assert_eq!(c.name, "initial offsets", "{c:?}");
    assert!(c.detail.contains("x_p = 1.99"), "{}", c.detail);
}

#[test]
fn an_unstable_test_is_stopped_the_controlled_way() {
    let _g = serial();
    // HS without compensation on this rig diverges; stop early with a tight error limit.
    let (r, _, _, _) = faulty(&[
        "controller.scheme=hs",
        "limits.max_error=0.002",
        "realtime.rehearse=false",
        "safety.tracking_error=0.05",
        "duration=3",
    ]);
    let s = &r.summary;
    let o = s.outcome.as_ref().unwrap();
    assert_eq!(
        o.kind,
        OutcomeKind::Diverged(DivergenceCause::ErrorLimit),
        "{o:?}"
    );
    assert!(o.reason.contains("max_error"));
    assert!(s.interlock.is_none());
    assert!(s.stop.as_ref().unwrap().reached);
}

#[test]
fn a_clipping_sensor_stops_the_test_the_controlled_way() {
    let _g = serial();
    // The LVDT's range (10 mm) is reached within the test's 2 s; the controller must not run on
    // the clipped reading. (The offline rehearsal would stop the same way: off.)
    let (r, _, csv, _) = faulty(&[
        "rig.sensors.lvdt.range=0.01",
        "rig.sensors.allow_clipping=true",
        "realtime.rehearse=false",
    ]);
    let s = &r.summary;
    let o = s.outcome.as_ref().unwrap();
    assert_eq!(
        o.kind,
        OutcomeKind::SensorFault {
            fault: SensorFault::Clipped,
            sensor: None
        },
        "{o:?}"
    );
    assert_eq!(o.exit_status(), dss::outcome::exit::ABORTED);
    assert!(o.at_s > 0.1 && o.at_s < 2.0, "{o:?}");
    assert!(s.interlock.is_none());
    assert!(s.stop.as_ref().unwrap().reached, "the controlled stop ran");
    assert_eq!(&s.evaluation.as_ref().unwrap().outcome, o);
    // The test phase ends at the first clipped reading: no command was computed from one.
    let phase = csv.values("phase");
    let status = csv.values("rig_status");
    let fault = f64::from(dss_rig::RigStatus::SENSOR_FAULT.0);
    let clipped = |st: f64| (st as u32) & (fault as u32) != 0;
    assert!(
        phase
            .iter()
            .zip(&status)
            .all(|(p, st)| *p != 0.0 || !clipped(*st)),
        "no clipped reading drove the loop"
    );
    assert!(status.iter().any(|st| clipped(*st)), "the LVDT clipped");
}

#[test]
fn a_failed_reference_keeps_the_summary_and_the_verdict() {
    let _g = serial();
    // One Newton iteration cannot converge: the monolithic reference fails at its first loaded
    // step, after the real-time test; the test's verdict and summary stand, the evaluation marks
    // the reference failed and the warnings say why.
    let (r, _, _, _) = faulty(&["duration=1", "reference.max_iterations=1"]);
    let s = &r.summary;
    let o = s.outcome.as_ref().unwrap();
    assert!(o.is_completed(), "{o:?}");
    let reference = s.evaluation.as_ref().unwrap().reference.as_ref().unwrap();
    assert_eq!(
        reference.status,
        dss::simulation::ReferenceStatus::Failed,
        "{reference:?}"
    );
    assert!(reference.failed_at_s.unwrap() < 1.0);
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("monolithic reference") && w.contains("reference.max_iterations")),
        "{:?}",
        s.warnings
    );
    assert!(r.files.iter().any(|f| f.ends_with("summary.json")));
}
