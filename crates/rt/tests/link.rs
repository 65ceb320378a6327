//! The link against the wrong people: bad handshakes are rejected and counted and the rig stays
//! available; garbage, forged and other controllers' datagrams during a test are counted and
//! dropped and the test goes on unchanged; a controller that goes silent trips the rig's watchdog.
//! The `UdpRig` also drives the offline engine (`dss::engine::run`) through the `Rig` seam.

mod common;

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use common::*;
use dss_rig::{Rig, RigStatus};
use dss_rt::clock::now_ns;
use dss_rt::protocol::{self, ChannelRequest, Header, Hello, Kind, MAX_DATAGRAM, RejectCode};
use dss_rt::{RealTimeClock, RtError, UdpRig};

fn hello(sample_time: f64, extra: Option<&str>) -> Hello {
    let mut measurements: Vec<ChannelRequest> = ["x_p_m", "f_p_N", "rig_status"]
        .iter()
        .map(|n| ChannelRequest {
            name: n.to_string(),
            required: true,
        })
        .collect();
    if let Some(e) = extra {
        measurements.push(ChannelRequest {
            name: e.into(),
            required: true,
        });
    }
    Hello {
        sample_time,
        commands: vec!["u_m".into()],
        measurements,
        client: "intruder".into(),
    }
}

fn header(kind: Kind, session: u64, seq: u32, sample: u64) -> Header {
    Header {
        kind,
        flags: 0,
        session,
        seq,
        sample,
        timestamp_ns: now_ns() as u64,
    }
}

/// Send a datagram from a socket of its own and wait for the answer (decoded).
fn ask(to: SocketAddr, bytes: &[u8]) -> Option<(Header, Vec<u8>)> {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.set_read_timeout(Some(Duration::from_millis(300)))
        .unwrap();
    s.send_to(bytes, to).unwrap();
    let mut buf = [0u8; MAX_DATAGRAM];
    let (n, _) = s.recv_from(&mut buf).ok()?;
    let (h, p) = protocol::decode(&buf[..n]).ok()?;
    Some((h, p.to_vec()))
}

#[test]
fn bad_handshakes_are_rejected_and_counted_and_the_rig_stays_available() {
    let _g = serial();
    let (cfg, rt) = config(&[]);
    let server = serve(&cfg, &rt, 1);
    let mut buf = [0u8; MAX_DATAGRAM];

    // Another protocol version: rejected, with the reason.
    let n = hello(1e-3, None)
        .encode(&mut buf, &header(Kind::Hello, 0, 0, 0))
        .unwrap();
    let mut v2 = buf[..n].to_vec();
    v2[4] = 2;
    let crc = crc32fast::hash(&v2[..n - 4]);
    v2[n - 4..].copy_from_slice(&crc.to_le_bytes());
    let (h, p) = ask(server.addr, &v2).expect("a Reject");
    assert_eq!(h.kind, Kind::Reject);
    assert_eq!(
        protocol::Reject::decode(&p).unwrap().code,
        RejectCode::Version
    );

    // A channel the rig does not have.
    let n = hello(1e-3, Some("temperature_K"))
        .encode(&mut buf, &header(Kind::Hello, 0, 0, 0))
        .unwrap();
    let (_, p) = ask(server.addr, &buf[..n]).expect("a Reject");
    let r = protocol::Reject::decode(&p).unwrap();
    assert_eq!(r.code, RejectCode::Channel);
    assert!(r.message.contains("temperature_K"), "{}", r.message);

    // Another sample time, through the client: a typed error.
    let mut o = rt.link_options(2e-3);
    o.connect_timeout = 0.5;
    match UdpRig::connect(server.addr, o) {
        Err(RtError::Rejected { code, message }) => {
            assert_eq!(code, RejectCode::SampleTime);
            assert!(message.contains("0.001"), "{message}");
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("accepted another sample time"),
    }

    // Garbage and a truncated datagram: no answer.
    assert!(ask(server.addr, b"GET / HTTP/1.1\r\n\r\n").is_none());
    assert!(ask(server.addr, &buf[..n - 3]).is_none());

    // The real controller is served as if nothing had happened.
    let dir = tempfile::tempdir().unwrap();
    let report = dss_rt::run(&cfg, &rt, &options(server.addr, dir.path()), &|_, _| {}).unwrap();
    let s = server.finish();
    assert!(
        report.summary.outcome.as_ref().unwrap().is_completed(),
        "{:?}",
        report.summary.outcome
    );
    assert_eq!(s.rejected_hellos, 3);
    // The other version, the garbage, the truncated datagram.
    assert_eq!(s.before_session.malformed, 3);
}

#[test]
fn intruders_are_counted_and_dropped_and_change_nothing() {
    let _g = serial();
    let (cfg, rt) = config(&["duration=1.5", "realtime.priority=80"]);
    let ts = cfg.sample_time;
    let offline = dss::simulate(&cfg, &mut |_, _| {}).unwrap();
    let server = serve(&cfg, &rt, 1);
    let mut rig = UdpRig::connect(server.addr, rt.link_options(ts)).unwrap();
    let session = rig.session();
    let client = SocketAddr::from(([127, 0, 0, 1], rig.local_addr().unwrap().port()));

    // The offline engine, unchanged, driving the remote rig in real time.
    let motion =
        dss::simulation::prepare_motion(&cfg.ground_motion, &cfg.base_dir, ts, cfg.duration)
            .unwrap();
    let design = dss::simulation::design(&cfg).unwrap();
    let mut controller = dss::simulation::build_controller(&cfg, Some(&design)).unwrap();
    let mut numerical = dss_structure::build_realtime(&cfg.numerical, &cfg.integrator, ts).unwrap();
    let mut clock = RealTimeClock::at_first_wait(rt.realtime.spin);
    let done = AtomicBool::new(false);
    let (outcome, sent) = std::thread::scope(|s| {
        let intruder = s.spawn(|| {
            // Under the rig's priority: on this loaded VM a normal thread beside two real-time
            // ones may be let run only a few times in the test's 2 s.
            peer_thread(rt.realtime.priority, 20);
            let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
            let mut buf = [0u8; MAX_DATAGRAM];
            let mut sent = 0u64;
            let mut seq = 1_000_000;
            while !done.load(Ordering::Relaxed) {
                // To the controller: garbage, a forged measurement of the right session from the
                // wrong address, one of another session.
                sock.send_to(b"\x00\x01garbage", client).unwrap();
                let n = protocol::encode_values(
                    &mut buf,
                    &header(Kind::Measurement, session, seq, 0),
                    &[0.5, 1e4, 0.0, 0.5, 1e4],
                )
                .unwrap();
                sock.send_to(&buf[..n], client).unwrap();
                let n = protocol::encode_values(
                    &mut buf,
                    &header(Kind::Measurement, session ^ 1, seq, 0),
                    &[0.5, 1e4, 0.0],
                )
                .unwrap();
                sock.send_to(&buf[..n], client).unwrap();
                // To the rig: a forged command, another controller's Hello.
                let n = protocol::encode_values(
                    &mut buf,
                    &header(Kind::Command, session, seq, 0),
                    &[0.1],
                )
                .unwrap();
                sock.send_to(&buf[..n], server.addr).unwrap();
                let n = hello(1e-3, None)
                    .encode(&mut buf, &header(Kind::Hello, 0, 0, 0))
                    .unwrap();
                sock.send_to(&buf[..n], server.addr).unwrap();
                seq += 1;
                sent += 1;
                std::thread::sleep(Duration::from_millis(10));
            }
            sent
        });
        let outcome = dss::engine::run(
            numerical.as_mut(),
            controller.as_mut(),
            &mut rig,
            &mut clock,
            &motion.acc,
            &cfg.limits,
            &mut |_, _| {},
        )
        .unwrap();
        done.store(true, Ordering::Relaxed);
        (outcome, intruder.join().unwrap())
    });
    let st = *rig.stats();
    let report = server.finish();
    assert!(sent >= 50, "{sent}");
    assert!(outcome.outcome.is_completed(), "{:?}", outcome.outcome);
    assert_eq!(outcome.steps, offline.outcome.steps);
    // Everything the intruder sent was dropped by cause, at both ends.
    assert!(st.wrong_peer >= 3 * (sent - 2), "{st:?}");
    assert_eq!(
        st.wrong_session, 0,
        "the other session's datagram came from the wrong peer"
    );
    assert!(
        report.link.wrong_peer >= 2 * (sent - 2),
        "{:?}",
        report.link
    );
    assert!(report.busy_rejections >= sent - 2);
    // The record is the offline one until the first held sample (none on an idle machine).
    let a = &outcome.record;
    let b = &offline.outcome.record;
    let status = a.column(dss::engine::ch::STATUS);
    let first_bad = status
        .iter()
        .position(|&s| (s as u32) & (RigStatus::LINK_FAULT.0 | RigStatus::DEADLINE_MISS.0) != 0)
        .unwrap_or(a.len());
    for i in [
        dss::engine::ch::X_N,
        dss::engine::ch::X_P,
        dss::engine::ch::F_P,
        dss::engine::ch::U,
    ] {
        assert_eq!(
            a.column(i)[..first_bad],
            b.column(i)[..first_bad],
            "channel {i}"
        );
    }
    // The noise-free channels came over the link too.
    assert_eq!(
        a.column(dss::engine::ch::X_P_TRUE)[..first_bad],
        b.column(dss::engine::ch::X_P_TRUE)[..first_bad]
    );
    eprintln!(
        "identical for {first_bad} of {} samples (status there {}); dropped {} at the controller, {} at the rig; rig held {}, tick lateness {:?}",
        a.len(),
        status.get(first_bad).map_or(0, |s| *s as u32),
        st.rejected(),
        report.link.rejected(),
        report.held,
        report.tick_lateness_s
    );
}

#[test]
fn a_silent_controller_trips_the_rig_watchdog() {
    let _g = serial();
    let (cfg, rt) = config(&["realtime.session_timeout=0.3"]);
    let ts = cfg.sample_time;
    let server = serve(&cfg, &rt, 1);
    let mut rig = UdpRig::connect(server.addr, rt.link_options(ts)).unwrap();
    rig.start().unwrap();
    // 100 samples of a 5 mm command, then silence while still listening.
    for _ in 0..100 {
        let m = rig.step(0.005).unwrap();
        assert!(!m.status.contains(RigStatus::INTERLOCK));
    }
    let t0 = Instant::now();
    let mut interlock_at = None;
    let mut last = None;
    for k in 101..400u64 {
        let r = rig.wait_measurement(k, rig.receive_deadline_ns(k + 1));
        if r.fresh {
            last = Some(r.measurement);
            if interlock_at.is_none() && r.measurement.status.contains(RigStatus::INTERLOCK) {
                interlock_at = Some(k);
            }
        }
    }
    assert!(t0.elapsed() < Duration::from_secs(2));
    let k = interlock_at.expect("the rig reports its interlock");
    assert!((150..=153).contains(&k), "tripped at sample {k}");
    // The rig ramped itself back toward rest at 50 mm/s: 5 mm take 0.1 s.
    let m = last.unwrap();
    assert!(m.x_p.abs() < 0.5e-3, "x_p = {}", m.x_p);
    drop(rig);
    let report = server.finish();
    assert!((report.watchdog_tripped_at_s.unwrap() - 0.15).abs() < 0.003);
    assert!(report.end.contains("no datagram"), "{}", report.end);
    assert_eq!(report.commands, 100);
}
