//! [`Link`]: one end of the UDP link — the socket, the session, the sequence numbers and the
//! acceptance rules both ends share — and [`LinkStats`], what it counted.
//!
//! A datagram is *accepted* only if it comes from the configured peer, decodes (length, magic,
//! declared length, CRC, version, kind), carries the session's id, and is neither a duplicate nor
//! too old by its sequence number ([`SequenceWindow`]). Everything else is counted by cause and
//! dropped; nothing a peer (or anybody else) sends can make this end fail. Receiving and sending
//! use buffers owned by the link: no allocation per datagram.

use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::os::fd::AsRawFd;

use serde::Serialize;

use crate::clock::now_ns;
use crate::protocol::{
    self, DecodeError, EncodeError, HEADER_LEN, Header, HeartbeatAck, Kind, MAX_DATAGRAM,
};
use crate::rx_time::RxSocket;
use crate::sequence::{SeqClass, SequenceWindow};

/// Counters of one end of a link over a session.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct LinkStats {
    /// Datagrams sent.
    pub sent: u64,
    /// Sends the operating system refused.
    pub send_errors: u64,
    /// Datagrams read from the socket.
    pub received: u64,
    /// Datagrams accepted.
    pub accepted: u64,
    /// Dropped: from another address than the peer's.
    pub wrong_peer: u64,
    /// Dropped: another session's id.
    pub wrong_session: u64,
    /// Dropped: CRC mismatch (corrupted on the way).
    pub corrupt: u64,
    /// Dropped: not a datagram of this protocol (length, magic, version, kind, payload).
    pub malformed: u64,
    /// Dropped: a valid datagram of a kind not expected at that point.
    pub unexpected: u64,
    /// Dropped: seen before (same sequence number).
    pub duplicates: u64,
    /// Accepted, but after a later-numbered one.
    pub out_of_order: u64,
    /// Dropped: older than the 64-datagram window.
    pub too_old: u64,
    /// Sequence numbers skipped by accepted datagrams (lost, or arriving out of order later).
    pub seq_gaps: u64,
    /// Dropped: a measurement (or command) for a sample already past.
    pub late: u64,
    /// Samples for which no fresh measurement arrived in time (controller side) or no command
    /// arrived in time (rig side).
    pub missed_samples: u64,
    /// Longest run of consecutive missed samples.
    pub max_consecutive_missed: u64,
    /// Heartbeats sent.
    pub heartbeats_sent: u64,
    /// Heartbeats answered.
    pub heartbeat_acks: u64,
}

impl LinkStats {
    /// Counts a sample without a fresh measurement (or command), the `consecutive`-th in a row.
    pub fn count_missed(&mut self, consecutive: u32) {
        self.missed_samples += 1;
        self.max_consecutive_missed = self.max_consecutive_missed.max(u64::from(consecutive));
    }

    /// Counts a datagram handed to the socket (`ok`) or one that could not be sent; returns `ok`.
    pub fn count_sent(&mut self, ok: bool) -> bool {
        if ok {
            self.sent += 1;
        } else {
            self.send_errors += 1;
        }
        ok
    }
}

impl LinkStats {
    /// Datagrams dropped as not ours or broken: wrong peer, wrong session, corrupt, malformed.
    pub fn rejected(&self) -> u64 {
        self.wrong_peer + self.wrong_session + self.corrupt + self.malformed
    }
}

/// Why [`Link::check`] dropped a datagram (already counted in [`LinkStats`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Dropped {
    /// From another address.
    WrongPeer(SocketAddr),
    /// Not decodable.
    Decode(DecodeError),
    /// Another session.
    WrongSession(u64),
    /// Duplicate or too old.
    Sequence(SeqClass),
}

/// One end of the link.
pub struct Link {
    socket: RxSocket,
    peer: Option<SocketAddr>,
    session: Option<u64>,
    tx_seq: u32,
    window: SequenceWindow,
    tx: [u8; MAX_DATAGRAM],
    rx: [u8; MAX_DATAGRAM + 1],
    rx_len: usize,
    rx_from: Option<SocketAddr>,
    rx_at: (i64, bool),
    /// Counters.
    pub stats: LinkStats,
}

impl Link {
    /// A non-blocking link on `socket`, without peer or session yet.
    pub fn new(socket: UdpSocket) -> io::Result<Self> {
        socket.set_nonblocking(true)?;
        Ok(Self {
            socket: RxSocket::new(socket),
            peer: None,
            session: None,
            tx_seq: 0,
            window: SequenceWindow::new(),
            tx: [0; MAX_DATAGRAM],
            rx: [0; MAX_DATAGRAM + 1],
            rx_len: 0,
            rx_from: None,
            rx_at: (0, false),
            stats: LinkStats::default(),
        })
    }

    /// Bind a UDP socket to `addr` (`0.0.0.0:0` for any port).
    pub fn bind(addr: SocketAddr) -> io::Result<Self> {
        Self::new(UdpSocket::bind(addr)?)
    }

    /// The local address.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.socket().local_addr()
    }

    /// The peer, once set.
    pub fn peer(&self) -> Option<SocketAddr> {
        self.peer
    }

    /// Accept datagrams from `peer` only (None: from anybody — a server waiting for a Hello).
    pub fn set_peer(&mut self, peer: Option<SocketAddr>) {
        self.peer = peer;
    }

    /// The session id (None: any id is accepted and sequence numbers are not tracked — the
    /// handshake).
    pub fn session(&self) -> Option<u64> {
        self.session
    }

    /// Enter a session: its id, fresh sequence numbers both ways, fresh counters.
    pub fn open_session(&mut self, session: u64) {
        self.session = Some(session);
        self.tx_seq = 0;
        self.window.reset();
        self.stats = LinkStats::default();
    }

    /// Leave the session (back to accepting any id).
    pub fn close_session(&mut self) {
        self.session = None;
        self.window.reset();
    }

    /// Encode a message into the send buffer with the next header; returns its length.
    pub fn encode(
        &mut self,
        kind: Kind,
        sample: u64,
        f: impl FnOnce(&mut [u8], &Header) -> Result<usize, EncodeError>,
    ) -> Result<usize, EncodeError> {
        let h = Header {
            kind,
            flags: 0,
            session: self.session.unwrap_or(0),
            seq: self.tx_seq,
            sample,
            timestamp_ns: now_ns() as u64,
        };
        let n = f(&mut self.tx, &h)?;
        self.tx_seq = self.tx_seq.wrapping_add(1);
        Ok(n)
    }

    /// The first `len` bytes of the send buffer (the message just encoded).
    pub fn encoded(&self, len: usize) -> &[u8] {
        &self.tx[..len]
    }

    /// Send the message just encoded to the peer (or `to`).
    pub fn send_encoded(&mut self, len: usize, to: Option<SocketAddr>) -> bool {
        let dest = to.or(self.peer);
        let ok = dest.is_some_and(|d| self.socket.socket().send_to(&self.tx[..len], d).is_ok());
        self.stats.count_sent(ok)
    }

    /// Send raw bytes (a copy kept by a fault injector) to the peer.
    pub fn send_bytes(&mut self, bytes: &[u8]) -> bool {
        let ok = self
            .peer
            .is_some_and(|d| self.socket.socket().send_to(bytes, d).is_ok());
        self.stats.count_sent(ok)
    }

    /// Encode and send a message of f64 values (allocation-free).
    pub fn send_values(&mut self, kind: Kind, sample: u64, values: &[f64]) -> bool {
        match self.encode(kind, sample, |b, h| protocol::encode_values(b, h, values)) {
            Ok(n) => self.send_encoded(n, None),
            Err(_) => self.stats.count_sent(false),
        }
    }

    /// Answer the heartbeat `h` with a [`HeartbeatAck`] (its timestamp and sequence number
    /// echoed) for sample `sample` (allocation-free).
    pub fn answer_heartbeat(&mut self, h: &Header, sample: u64) {
        let ack = HeartbeatAck {
            echo_timestamp_ns: h.timestamp_ns,
            echo_seq: h.seq,
        };
        if let Ok(n) = self.encode(Kind::HeartbeatAck, sample, |b, hh| ack.encode(b, hh)) {
            self.send_encoded(n, None);
        }
    }

    /// Encode and send an empty message (allocation-free).
    pub fn send_empty(&mut self, kind: Kind, sample: u64, to: Option<SocketAddr>) -> bool {
        match self.encode(kind, sample, protocol::encode_empty) {
            Ok(n) => self.send_encoded(n, to),
            Err(_) => self.stats.count_sent(false),
        }
    }

    /// Read one pending datagram into the receive buffer (non-blocking). `None` when nothing is
    /// pending.
    pub fn recv(&mut self) -> Option<SocketAddr> {
        loop {
            match self.socket.recv_from(&mut self.rx) {
                Ok(r) => {
                    self.stats.received += 1;
                    self.rx_len = r.len;
                    self.rx_from = Some(r.from);
                    self.rx_at = (r.at_ns, !r.kernel);
                    return Some(r.from);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                // WouldBlock, or an ICMP "port unreachable" reported on a later receive
                // (ConnectionRefused): nothing to read.
                Err(_) => return None,
            }
        }
    }

    /// When the datagram just received arrived (monotonic ns): the kernel's receive time
    /// ([`crate::rx_time`]), else its read time.
    pub fn arrived_ns(&self) -> i64 {
        self.rx_at.0
    }

    /// Whether [`arrived_ns`](Self::arrived_ns) is the read time (the kernel gave no stamp).
    pub fn arrived_at_read_time(&self) -> bool {
        self.rx_at.1
    }

    /// The datagram just received.
    pub fn datagram(&self) -> &[u8] {
        &self.rx[..self.rx_len]
    }

    /// The payload of the datagram just received (valid after an accepting [`check`](Self::check)).
    pub fn payload(&self) -> &[u8] {
        if self.rx_len < HEADER_LEN + protocol::CRC_LEN {
            return &[];
        }
        &self.rx[HEADER_LEN..self.rx_len - protocol::CRC_LEN]
    }

    /// Apply the acceptance rules to the datagram just received; counts it either way.
    pub fn check(&mut self) -> Result<Header, Dropped> {
        let from = self
            .rx_from
            .unwrap_or_else(|| SocketAddr::from(([0, 0, 0, 0], 0)));
        if let Some(p) = self.peer {
            if from != p {
                self.stats.wrong_peer += 1;
                return Err(Dropped::WrongPeer(from));
            }
        }
        if self.rx_len > MAX_DATAGRAM {
            self.stats.malformed += 1;
            return Err(Dropped::Decode(DecodeError::Length {
                declared: 0,
                actual: self.rx_len,
            }));
        }
        let h = match protocol::decode(&self.rx[..self.rx_len]) {
            Ok((h, _)) => h,
            Err(e) => {
                if matches!(e, DecodeError::Crc { .. }) {
                    self.stats.corrupt += 1;
                } else {
                    self.stats.malformed += 1;
                }
                return Err(Dropped::Decode(e));
            }
        };
        if h.kind == Kind::Hello {
            // A Hello opens a session: it carries session 0 and is not sequence-tracked (a
            // controller resends it until the Welcome arrives).
            if h.session != 0 {
                self.stats.malformed += 1;
                return Err(Dropped::WrongSession(h.session));
            }
        } else if let Some(s) = self.session {
            if h.session != s {
                self.stats.wrong_session += 1;
                return Err(Dropped::WrongSession(h.session));
            }
            match self.window.classify(h.seq) {
                SeqClass::New { gap } => self.stats.seq_gaps += u64::from(gap),
                SeqClass::OutOfOrder => self.stats.out_of_order += 1,
                c @ SeqClass::Duplicate => {
                    self.stats.duplicates += 1;
                    return Err(Dropped::Sequence(c));
                }
                c @ SeqClass::TooOld => {
                    self.stats.too_old += 1;
                    return Err(Dropped::Sequence(c));
                }
            }
        }
        self.stats.accepted += 1;
        Ok(h)
    }

    /// Wait until a datagram is pending or the monotonic instant `until_ns` has passed; true if
    /// one is pending. Uses `ppoll` (nanosecond timeout).
    pub fn wait_readable(&self, until_ns: i64) -> bool {
        wait_readable(self.socket.socket().as_raw_fd(), until_ns)
    }
}

/// Wait until the socket `fd` has a datagram pending or the monotonic instant `until_ns` has
/// passed; true if one is pending. Uses `ppoll` (nanosecond timeout).
pub(crate) fn wait_readable(fd: std::os::fd::RawFd, until_ns: i64) -> bool {
    let mut fds = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    loop {
        let left = (until_ns - now_ns()).max(0);
        let ts = libc::timespec {
            tv_sec: left / 1_000_000_000,
            tv_nsec: left % 1_000_000_000,
        };
        // SAFETY: one valid pollfd; a valid timespec; no signal mask.
        let r = unsafe { libc::ppoll(&mut fds, 1, &ts, std::ptr::null()) };
        if r > 0 {
            return true;
        }
        if r == 0 || io::Error::last_os_error().kind() != io::ErrorKind::Interrupted {
            return false;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair() -> (Link, Link) {
        let a = Link::bind("127.0.0.1:0".parse().unwrap()).unwrap();
        let b = Link::bind("127.0.0.1:0".parse().unwrap()).unwrap();
        (a, b)
    }

    fn recv_one(l: &mut Link) -> Result<Header, Dropped> {
        assert!(l.wait_readable(now_ns() + 1_000_000_000));
        l.recv().expect("a datagram");
        l.check()
    }

    #[test]
    fn only_the_peer_with_the_session_id_gets_through() {
        let (mut a, mut b) = pair();
        let mut c = Link::bind("127.0.0.1:0".parse().unwrap()).unwrap();
        let (aa, ba) = (a.local_addr().unwrap(), b.local_addr().unwrap());
        a.set_peer(Some(ba));
        b.set_peer(Some(aa));
        c.set_peer(Some(aa));
        a.open_session(5);
        b.open_session(5);
        c.open_session(5);
        // In order.
        assert!(b.send_values(Kind::Measurement, 1, &[1.0]));
        let h = recv_one(&mut a).unwrap();
        assert_eq!((h.kind, h.sample, h.seq), (Kind::Measurement, 1, 0));
        let mut v = [0.0];
        protocol::decode_values(h.kind, a.payload(), &mut v).unwrap();
        assert_eq!(v, [1.0]);
        // Another address, same session: wrong peer.
        assert!(c.send_values(Kind::Measurement, 2, &[2.0]));
        assert!(matches!(recv_one(&mut a), Err(Dropped::WrongPeer(_))));
        // The peer, another session.
        b.open_session(6);
        b.send_values(Kind::Measurement, 3, &[3.0]);
        assert_eq!(recv_one(&mut a), Err(Dropped::WrongSession(6)));
        // Replayed datagram: a duplicate.
        b.open_session(5);
        let n = b
            .encode(Kind::Measurement, 4, |buf, h| {
                protocol::encode_values(buf, h, &[4.0])
            })
            .unwrap();
        let bytes = b.encoded(n).to_vec();
        b.send_bytes(&bytes);
        b.send_bytes(&bytes);
        // seq 0 again (b's session restarted): already seen by a.
        assert!(matches!(recv_one(&mut a), Err(Dropped::Sequence(_))));
        assert!(matches!(recv_one(&mut a), Err(Dropped::Sequence(_))));
        // Garbage and a flipped bit.
        b.send_bytes(b"definitely not a dss datagram, but long enough to look like one");
        assert!(matches!(
            recv_one(&mut a),
            Err(Dropped::Decode(DecodeError::BadMagic { .. }))
        ));
        let mut bad = bytes.clone();
        bad[45] ^= 0x10;
        b.send_bytes(&bad);
        assert!(matches!(
            recv_one(&mut a),
            Err(Dropped::Decode(DecodeError::Crc { .. }))
        ));
        let st = a.stats;
        assert_eq!(
            (
                st.accepted,
                st.wrong_peer,
                st.wrong_session,
                st.duplicates,
                st.malformed,
                st.corrupt
            ),
            (1, 1, 1, 2, 1, 1)
        );
        assert_eq!(st.rejected(), 4);
        assert_eq!(st.received, 7);
    }

    #[test]
    fn wait_readable_times_out() {
        let (a, _b) = pair();
        let t0 = now_ns();
        assert!(!a.wait_readable(t0 + 2_000_000));
        let dt = now_ns() - t0;
        assert!(dt >= 2_000_000, "{dt}");
    }
}
