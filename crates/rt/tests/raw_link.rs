//! The raw UDP profile (`[link] protocol = "raw"`): a peer that packs its datagrams exactly as a
//! Simulink Byte Pack block does, written here from the documented layout (docs/lab-links.md),
//! not with dss's encoder; and the fault suite of dss's own protocol (`tests/faults.rs`)
//! repeated on the raw profile against `dss rig serve --protocol raw`'s stand-in
//! ([`dss_rt::raw_server::RawServer`]).
//!
//! The tests run one at a time (a mutex) so that their real-time loops do not compete.

mod common;

use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use common::*;
use dss_rig::{Rig, VirtualRig};
use dss_rt::raw_server::RawServer;
use dss_rt::{RunReport, SessionReport};

const RAW: &str = "link.protocol=\"raw\"";

/// Run against the raw stand-in with `overrides`; the log is checked complete.
fn raw_run(overrides: &[&str]) -> (RunReport, SessionReport, Csv, f64) {
    let mut o = vec![RAW];
    o.extend_from_slice(overrides);
    let (cfg, rt) = config(&o);
    let server = raw_server(&cfg, &rt);
    let addr = server.local_addr().unwrap();
    let (_stop, h) = spawn_session(server, RawServer::serve_session, rt.realtime.priority);
    let dir = tempfile::tempdir().unwrap();
    let report = dss_rt::run(&cfg, &rt, &options(addr, dir.path()), &|_, _| {}).unwrap();
    let served = h.join().unwrap().expect("a session");
    assert!(
        report.summary.dry_run.passed,
        "{:?}",
        report.summary.dry_run
    );
    let csv = Csv::read(&timeseries(dir.path()));
    let timing = report.summary.timing.as_ref().expect("the test ran");
    assert_eq!(csv.rows.len() as u64, timing.samples, "one row per sample");
    assert_controlled_stop(&csv, &rt, cfg.sample_time);
    (report, served, csv, cfg.sample_time)
}

fn completed(r: &RunReport) {
    let o = r.summary.outcome.as_ref().unwrap();
    assert!(o.is_completed(), "{o:?}");
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320, initial and final 0xFFFFFFFF), bit by
/// bit as its definition reads: zlib's `crc32`.
fn crc32_ieee(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0xedb8_8320
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A target as a Simulink Real-Time model builds it: UDP Receive (4 + 8 bytes) → Byte Unpack
/// {uint32 counter, double u} (little-endian, alignment 1) → the rig (here the description's
/// virtual rig, stepped once per datagram: a model triggered by the datagram's arrival) → Byte
/// Pack {uint32 counter + 1, double x_p, double f_p} → a CRC-32 of those 20 bytes appended →
/// UDP Send. Counters from 2³¹ (the dry run's exchanges) answer the rest; 2³² − 1 starts.
fn simulink_peer(sock: UdpSocket, mut rig: VirtualRig, stop: Arc<AtomicBool>) -> (u64, u64) {
    sock.set_read_timeout(Some(std::time::Duration::from_millis(20)))
        .unwrap();
    let rest = rig.start().unwrap();
    let (mut steps, mut refused) = (0u64, 0u64);
    let mut buf = [0u8; 64];
    while !stop.load(Ordering::Relaxed) {
        let Ok((n, from)) = sock.recv_from(&mut buf) else {
            continue;
        };
        if n != 16 || crc32_ieee(&buf[..12]) != u32::from_le_bytes(buf[12..16].try_into().unwrap())
        {
            refused += 1;
            continue;
        }
        let counter = u32::from_le_bytes(buf[0..4].try_into().unwrap());
        let u = f64::from_le_bytes(buf[4..12].try_into().unwrap());
        let m = if counter == u32::MAX || counter >= 1 << 31 {
            rest
        } else {
            steps += 1;
            rig.step(u).unwrap()
        };
        let mut out = [0u8; 24];
        out[0..4].copy_from_slice(&counter.wrapping_add(1).to_le_bytes());
        out[4..12].copy_from_slice(&m.x_p.to_le_bytes());
        out[12..20].copy_from_slice(&m.f_p.to_le_bytes());
        let crc = crc32_ieee(&out[..20]);
        out[20..24].copy_from_slice(&crc.to_le_bytes());
        let _ = sock.send_to(&out, from);
    }
    (steps, refused)
}

/// Against a Byte Pack peer, a clean raw link reproduces the virtual test: the peer steps the
/// rig once per command, so measurement k + 1 is the response to u[0..k], as in `engine::run`;
/// every sample up to the first one that missed its deadline is the same f64 (as printed).
#[test]
fn a_simulink_byte_pack_peer_reproduces_the_virtual_test() {
    let _g = serial();
    let (cfg, rt) = config(&[RAW, "link.checksum=\"crc32\"", "duration=2"]);
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = sock.local_addr().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let rig = VirtualRig::new(&cfg.rig).unwrap();
    let s = stop.clone();
    let priority = rt.realtime.priority;
    let peer = std::thread::spawn(move || {
        peer_thread(priority, 10);
        simulink_peer(sock, rig, s)
    });
    let dir = tempfile::tempdir().unwrap();
    let report = dss_rt::run(&cfg, &rt, &options(addr, dir.path()), &|_, _| {}).unwrap();
    stop.store(true, Ordering::Relaxed);
    let (steps, refused) = peer.join().unwrap();
    let s = &report.summary;
    assert!(s.dry_run.passed, "{:?}", s.dry_run);
    completed(&report);
    assert_eq!(
        refused, 0,
        "every command datagram had the documented layout and CRC"
    );
    let timing = s.timing.as_ref().unwrap();
    assert_eq!(timing.test_samples, 2001);
    assert!(steps >= 2001, "{steps}");
    assert_eq!(s.link.stats.corrupt + s.link.stats.malformed, 0);
    let offline = dss::simulate(&cfg, &mut |_, _| {}).unwrap();
    let csv = Csv::read(&timeseries(dir.path()));
    let phase = csv.values("phase");
    let fresh = csv.values("fresh");
    let x = csv.values("x_p_m");
    let xn = csv.values("x_n_m");
    let rec = &offline.outcome.record;
    let ox = rec.column(dss::engine::ch::X_P);
    let oxn = rec.column(dss::engine::ch::X_N);
    let peak = oxn.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut same = 0;
    let mut parted = false;
    for i in 0..csv.rows.len() {
        if phase[i] != 0.0 {
            break;
        }
        parted |= fresh[i] == 0.0;
        if parted {
            // After a missed deadline the records part: a stand-in measurement, then the
            // response to the same commands a sample later; the interface stays close (within
            // 15 % of its peak: a loaded machine misses dozens of deadlines, and each one shifts
            // the rest of the test by a sample; 5 % was exceeded at a load average of 10).
            assert!(
                (xn[i] - oxn[i]).abs() < 0.15 * peak,
                "x_n at sample {i}: {} vs {} (peak {peak})",
                xn[i],
                oxn[i]
            );
            continue;
        }
        assert_eq!(x[i], ox[i], "x_p at sample {i}");
        assert_eq!(xn[i], oxn[i], "x_n at sample {i}");
        same += 1;
    }
    eprintln!(
        "byte-pack peer: {same} samples identical to dss simulate; missed {}, rtt p50 {:.1} µs p99 {:.1} µs",
        s.link.stats.missed_samples,
        1e6 * s.link.rtt_s.p50,
        1e6 * s.link.rtt_s.p99
    );
    // On an idle machine every sample; a loaded one parts at its first missed deadline.
    assert!(same > 0, "{same}");
}

#[test]
fn dropped_measurements_are_stood_in_for_and_counted_and_the_test_goes_on() {
    let _g = serial();
    let (r, server, csv, _) = rides_out(&raw_run, &["faults.drop=0.02", "faults.after=0.2"]);
    let dropped = server.faults.dropped;
    assert!((10..100).contains(&dropped), "{dropped}");
    let st = &r.summary.link.stats;
    assert!(st.missed_samples >= dropped, "{st:?}");
    let fresh = csv.values("fresh");
    assert!(fresh.iter().filter(|f| **f == 0.0).count() as u64 >= dropped);
}

#[test]
fn losing_every_measurement_stops_after_link_loss_samples() {
    let _g = serial();
    let (_, server, _, _) = assert_link_lost(
        &raw_run,
        &["faults.drop=1.0", "faults.after=0.5", "safety.link_loss=10"],
        0.5,
    );
    // The ramp's commands still reached the rig; it was brought to rest when they stopped.
    assert!(server.end.contains("ramped to rest"), "{}", server.end);
}

#[test]
fn a_rig_that_stops_answering_is_a_lost_link_and_the_rig_is_brought_to_rest() {
    let _g = serial();
    let (r, server, _, _) = assert_link_lost(
        &raw_run,
        &["faults.stop_answering=0.5", "safety.link_loss=10"],
        0.5,
    );
    assert!(server.end.contains("stopped answering"), "{}", server.end);
    assert!(!r.summary.stop.as_ref().unwrap().rig_acknowledged);
}

#[test]
fn late_measurements_are_detected_dropped_and_the_test_goes_on() {
    let _g = serial();
    let (r, server, _, _) = rides_out(
        &raw_run,
        &[
            "faults.delay=0.0015",
            "faults.delay_fraction=0.05",
            "faults.after=0.2",
        ],
    );
    let delayed = server.faults.delayed;
    assert!((40..160).contains(&delayed), "{delayed}");
    let st = &r.summary.link.stats;
    // By their counter: older than the sample awaited when they arrive (unless the loop itself
    // was behind then: a stall of this VM; each such sample is a missed deadline of the loop).
    let behind = r.summary.timing.as_ref().unwrap().missed_deadlines;
    assert!(
        st.late + behind + 2 >= delayed,
        "late {} of {delayed}, {behind} behind",
        st.late
    );
    assert!(st.missed_samples + behind >= delayed);
}

#[test]
fn duplicates_are_dropped_by_their_counter() {
    let _g = serial();
    let (r, server, _, _) = rides_out(&raw_run, &["faults.duplicate=0.05"]);
    let dup = server.faults.duplicated;
    assert!((50..160).contains(&dup), "{dup}");
    let st = &r.summary.link.stats;
    // The second copy carries the first's counter: dropped as a duplicate whenever it arrives
    // (but the last, which may still be on its way when the test ends).
    assert!(
        st.duplicates <= dup && st.duplicates + 2 >= dup,
        "{dup}: {st:?}"
    );
}

/// A stand-in driven by the commands holds a reordered measurement until the next command's
/// answer: by then its sample has passed, so it is late (its sample missed).
#[test]
fn reordered_measurements_are_late_and_their_samples_missed() {
    let _g = serial();
    let (r, server, _, _) = rides_out(&raw_run, &["faults.reorder=0.05"]);
    let re = server.faults.reordered;
    assert!((40..160).contains(&re), "{re}");
    let st = &r.summary.link.stats;
    let behind = r.summary.timing.as_ref().unwrap().missed_deadlines;
    assert!(st.late + behind + 2 >= re, "{behind} behind: {st:?}");
    assert!(st.missed_samples + behind >= re, "{behind} behind: {st:?}");
}

#[test]
fn corrupted_datagrams_fail_their_checksum_and_the_test_goes_on() {
    let _g = serial();
    let (r, server, _, _) = rides_out(
        &raw_run,
        &["faults.corrupt=0.05", "link.checksum=\"crc32\""],
    );
    let c = server.faults.corrupted;
    assert!((40..160).contains(&c), "{c}");
    let st = &r.summary.link.stats;
    assert_eq!(st.corrupt, c, "{st:?}");
    assert!(st.missed_samples >= c);
}

#[test]
fn a_nan_from_a_sensor_stops_the_test_at_once() {
    let _g = serial();
    let (_, _, csv, _) = assert_nan_stops(&raw_run);
    assert!(csv.values("f_p_N").iter().any(|v| v.is_nan()));
}

#[test]
fn a_stuck_sensor_is_noticed_while_the_command_moves() {
    let _g = serial();
    let (r, _, _, _) = raw_run(&[
        "faults.sensor=[{ kind = \"stuck\", channel = \"x_p_m\", at = 0.8 }]",
        "safety.stuck_samples=50",
        "safety.stuck_motion=2e-4",
    ]);
    assert_aborted(&r, "sensor_stuck", (0.849, 1.5));
}

#[test]
fn a_spike_is_a_sensor_fault() {
    let _g = serial();
    assert_spike_stops(&raw_run);
}

#[test]
fn the_stroke_interlock_ramps_back_at_limited_velocity() {
    let _g = serial();
    let (r, _, csv, _) = raw_run(&[
        "safety.stroke=0.010",
        "realtime.rehearse=false",
        "safety.ramp_velocity=0.02",
    ]);
    assert_aborted(&r, "command_stroke", (0.0, 2.0));
    let stop = r.summary.stop.as_ref().unwrap();
    // Back from where it stopped at no more than 20 mm/s (or, where it was already heading back
    // faster, the velocity it stopped at): 8 mm take at least 0.4 s.
    let back = if stop.from_m * stop.from_velocity_m_s >= 0.0 {
        0.02
    } else {
        stop.from_velocity_m_s.abs().max(0.02)
    };
    assert!(stop.ramp_s >= stop.from_m.abs() / back - 1e-3, "{stop:?}");
    assert!(csv.values("u_m").iter().all(|v| v.abs() <= 0.010 + 1e-12));
}

/// Big-endian float32 without a counter (LabVIEW's defaults): the test runs; the link reports
/// what it cannot tell apart.
#[test]
fn float32_big_endian_without_a_counter_runs() {
    let _g = serial();
    let (r, server, _, _) = rides_out(
        &raw_run,
        &[
            "link.type=\"float32\"",
            "link.byte_order=\"big\"",
            "link.sequence=false",
        ],
    );
    assert!(server.commands >= 2000, "{}", server.commands);
    let s = &r.summary;
    assert!(
        s.dry_run
            .checks
            .iter()
            .any(|c| c.detail.contains("no counter")),
        "{:?}",
        s.dry_run
    );
}

#[test]
fn a_silent_peer_fails_the_dry_run_and_a_bad_link_table_names_its_key() {
    let _g = serial();
    let (cfg, rt) = config(&[RAW, "realtime.ping_count=5"]);
    // Nobody answers on this port.
    let quiet = UdpSocket::bind("127.0.0.1:0").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let r = dss_rt::run(
        &cfg,
        &rt,
        &options(quiet.local_addr().unwrap(), dir.path()),
        &|_, _| {},
    )
    .unwrap();
    assert!(!r.summary.dry_run.passed);
    assert!(r.summary.timing.is_none(), "the rig was not started");
    let why = r.summary.dry_run.failure().unwrap();
    assert!(why.contains("no answer"), "{why}");
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/enokida2016.toml");
    let e = dss_rt::load(&path, &[RAW.into(), "link.receive=[\"x_p_m\"]".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("link.receive") && e.contains("f_p_N"), "{e}");
}
