//! The wire format against datagrams built from `docs/protocol.md` alone, by
//! `scripts/rt_protocol_fixtures.py` (Python's struct and zlib.crc32): the Rust encoder produces
//! them byte for byte and the decoder reads them back. A rig written from the document speaks
//! with dss. Plus: arbitrary bytes never make the decoder panic.

use dss_rt::protocol::{
    self, Bye, ByeReason, ChannelRequest, Header, HeartbeatAck, Hello, Kind, MAX_DATAGRAM, Reject,
    RejectCode, Welcome,
};
use proptest::prelude::*;
use serde_json::Value;

fn hex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn strings(v: &Value) -> Vec<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn the_encoder_writes_the_documented_bytes_and_the_decoder_reads_them() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/datagrams.json");
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 11);
    let mut buf = [0u8; MAX_DATAGRAM];
    for c in cases {
        let label = c["label"].as_str().unwrap();
        let want = hex(c["hex"].as_str().unwrap());
        let kind = match c["kind"].as_str().unwrap() {
            "Hello" => Kind::Hello,
            "Welcome" => Kind::Welcome,
            "Reject" => Kind::Reject,
            "Start" => Kind::Start,
            "Started" => Kind::Started,
            "Command" => Kind::Command,
            "Measurement" => Kind::Measurement,
            "Heartbeat" => Kind::Heartbeat,
            "HeartbeatAck" => Kind::HeartbeatAck,
            "Bye" => Kind::Bye,
            "ByeAck" => Kind::ByeAck,
            k => panic!("{k}"),
        };
        let h = Header {
            kind,
            flags: 0,
            session: c["session"].as_u64().unwrap(),
            seq: c["seq"].as_u64().unwrap() as u32,
            sample: c["sample"].as_u64().unwrap(),
            timestamp_ns: c["timestamp_ns"].as_u64().unwrap(),
        };
        let f = &c["fields"];
        let n = match kind {
            Kind::Hello => Hello {
                sample_time: f["sample_time"].as_f64().unwrap(),
                commands: strings(&f["commands"]),
                measurements: f["measurements"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|m| ChannelRequest {
                        name: m[0].as_str().unwrap().into(),
                        required: m[1].as_bool().unwrap(),
                    })
                    .collect(),
                client: f["client"].as_str().unwrap().into(),
            }
            .encode(&mut buf, &h),
            Kind::Welcome => Welcome {
                sample_time: f["sample_time"].as_f64().unwrap(),
                tick_phase: f["tick_phase"].as_f64().unwrap(),
                stroke: f["stroke"].as_f64().unwrap(),
                force: f["force"].as_f64().unwrap(),
                watchdog_samples: f["watchdog_samples"].as_u64().unwrap() as u32,
                commands: strings(&f["commands"]),
                measurements: strings(&f["measurements"]),
                rest: f64s(&f["rest"]),
                description: f["description"].as_str().unwrap().into(),
            }
            .encode(&mut buf, &h),
            Kind::Reject => Reject {
                code: RejectCode::SampleTime,
                message: f["message"].as_str().unwrap().into(),
            }
            .encode(&mut buf, &h),
            Kind::Start => protocol::encode_start(&mut buf, &h, 1, &[]),
            Kind::Started => protocol::encode_start(&mut buf, &h, 1, &f64s(&f["values"])),
            Kind::Command | Kind::Measurement => {
                protocol::encode_values(&mut buf, &h, &f64s(&f["values"]))
            }
            Kind::Heartbeat | Kind::ByeAck => protocol::encode_empty(&mut buf, &h),
            Kind::HeartbeatAck => HeartbeatAck {
                echo_timestamp_ns: f["echo_timestamp_ns"].as_u64().unwrap(),
                echo_seq: f["echo_seq"].as_u64().unwrap() as u32,
            }
            .encode(&mut buf, &h),
            Kind::Bye => Bye {
                reason: ByeReason::Aborted,
                message: f["message"].as_str().unwrap().into(),
            }
            .encode(&mut buf, &h),
        }
        .unwrap();
        assert_eq!(&buf[..n], &want[..], "{label}: the encoder's bytes");
        // And back.
        let (h2, p) = protocol::decode(&want).unwrap();
        assert_eq!(h2, h, "{label}: header");
        match kind {
            Kind::Welcome => {
                let w = Welcome::decode(p).unwrap();
                assert_eq!(w.rest, f64s(&f["rest"]));
                assert_eq!(w.watchdog_samples, 50);
            }
            Kind::Hello => assert_eq!(Hello::decode(p).unwrap().measurements.len(), 4),
            Kind::Measurement | Kind::Command => {
                let want = f64s(&f["values"]);
                let mut v = vec![0.0; want.len()];
                protocol::decode_values(kind, p, &mut v).unwrap();
                assert_eq!(v, want);
            }
            Kind::Reject => assert_eq!(Reject::decode(p).unwrap().code, RejectCode::SampleTime),
            Kind::Bye => assert_eq!(Bye::decode(p).unwrap().reason, ByeReason::Aborted),
            _ => {}
        }
    }
}

proptest! {
    /// Whatever arrives, the decoders return an error or a value; they never panic.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200), fix in any::<bool>()) {
        // The fuzz target's entry function: with `fix` (first byte odd), the framing and CRC are
        // repaired first so that the payload decoders are exercised.
        let mut data = vec![u8::from(fix)];
        data.extend_from_slice(&bytes);
        dss_rt::fuzzing::protocol(&data);
    }

    /// Any header and values survive the round trip.
    #[test]
    fn values_round_trip(session in any::<u64>(), seq in any::<u32>(), sample in any::<u64>(), ts in any::<u64>(),
                         values in proptest::collection::vec(any::<f64>(), 0..16)) {
        let h = Header { kind: Kind::Measurement, flags: 0, session, seq, sample, timestamp_ns: ts };
        let mut buf = [0u8; MAX_DATAGRAM];
        let n = protocol::encode_values(&mut buf, &h, &values).unwrap();
        let (h2, p) = protocol::decode(&buf[..n]).unwrap();
        prop_assert_eq!(h2, h);
        let mut v = vec![0.0; values.len()];
        protocol::decode_values(h.kind, p, &mut v).unwrap();
        for (a, b) in v.iter().zip(&values) {
            prop_assert_eq!(a.to_bits(), b.to_bits());
        }
    }
}
