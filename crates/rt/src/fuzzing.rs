//! The entry point of the fuzz target `protocol` (`fuzz/fuzz_targets/protocol.rs`), shared with
//! the test that replays its corpus (`crates/cli/tests/fuzz_targets.rs`, with a bounded mutation run).

use crate::protocol::{self, Bye, CRC_LEN, HEADER_LEN, HeartbeatAck, Hello, Reject, Welcome};

/// Runs the datagram decoder and every payload decoder on `data`. When the first byte is odd, the
/// rest is first given a valid magic, version, length and CRC, so that the payload decoders are
/// reached (a fuzzer does not find a CRC-32 by chance). Any error is fine, a panic is a bug.
pub fn protocol(data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let mut b = rest.to_vec();
    if mode & 1 == 1 && b.len() >= HEADER_LEN + CRC_LEN {
        b[..4].copy_from_slice(&protocol::MAGIC);
        b[4..6].copy_from_slice(&protocol::VERSION.to_le_bytes());
        let Ok(n) = u16::try_from(b.len() - HEADER_LEN - CRC_LEN) else {
            return;
        };
        b[20..22].copy_from_slice(&n.to_le_bytes());
        let end = b.len() - CRC_LEN;
        let crc = crc32fast::hash(&b[..end]);
        b[end..].copy_from_slice(&crc.to_le_bytes());
    }
    if let Ok((h, p)) = protocol::decode(&b) {
        let _ = Hello::decode(p);
        let _ = Welcome::decode(p);
        let _ = Reject::decode(p);
        let _ = Bye::decode(p);
        let _ = HeartbeatAck::decode(p);
        let mut v = [0.0; 8];
        let _ = protocol::decode_values(h.kind, p, &mut v);
        let _ = protocol::decode_start(h.kind, p, &mut v[..2]);
    }
}
