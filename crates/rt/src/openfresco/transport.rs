//! How the OpenFresco site's messages travel: over TCP (OpenSees's `TCP_Socket`, the default)
//! or UDP (`TCP_Socket`'s sibling `UDP_Socket`, `genericClient … -udp`). The site reads and
//! writes whole messages through one small trait (`Transport`); everything above it (sizes,
//! action codes, refusals, the rig brought to rest) is the same for both.
//!
//! What OpenSees's `UDP_Socket` does on the client side (the `genericClient` element):
//! 1. **Handshake**: it sends one byte (`'a'`) to the site and waits for one byte back (the
//!    site answers `'b'`, as OpenSees's own server side does). The element's constructor does not
//!    ask for the endianness check (`checkEndianness = false`), so nothing else is exchanged.
//! 2. Every message (the 11 `int32` sizes, then the `dataSize` `float64` vectors) is one
//!    datagram of exactly its length, or — for a message longer than `MAX_UDP_DATAGRAM` =
//!    9126 bytes — consecutive datagrams of 9126 bytes and the rest. There is no header, no
//!    sequence number and no retransmission: a lost datagram leaves OpenSees waiting for ever
//!    (use UDP on a dedicated link, as OpenFresco's documentation advises).
//!
//! The site therefore takes a datagram of another length than the one expected as a malformed
//! message (refused, as a short TCP message is), ignores datagrams from any address but the
//! session's peer, and takes silence for `realtime.session_timeout` as the peer gone (UDP has
//! no connection to close).
//!
//! # Reference
//! OpenSees, `SRC/actor/channel/UDP_Socket.cpp` (`setUpConnection`, `sendVector`,
//! `recvVector`, `sendID`), `SRC/actor/channel/Socket.h` (`MAX_UDP_DATAGRAM`),
//! `SRC/element/generic/GenericClient.cpp` (`setupConnection`).

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crate::RtError;

/// The largest datagram OpenSees's `UDP_Socket` sends (`MAX_UDP_DATAGRAM` in `Socket.h`);
/// longer messages come in pieces of this size.
pub const MAX_UDP_DATAGRAM: usize = 9126;

/// How often a blocked read looks at the stop flag.
const POLL: Duration = Duration::from_millis(50);

/// Which socket OpenSees's element uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TransportKind {
    /// `TCP_Socket` (the element's default).
    Tcp,
    /// `UDP_Socket` (`genericClient … -udp`).
    Udp,
}

impl TransportKind {
    /// `tcp` or `udp`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Tcp => "tcp",
            Self::Udp => "udp",
        }
    }
}

/// One session's message channel to OpenSees.
pub(crate) trait Transport {
    /// Fill `buf` with the next message; silence longer than `timeout`, a closed connection, a
    /// malformed datagram or `stop` is an error (its text says which).
    fn recv(&mut self, buf: &mut [u8], timeout: Duration, stop: &AtomicBool) -> Result<(), String>;
    /// Send one message.
    fn send(&mut self, buf: &[u8]) -> Result<(), String>;
    /// End the session (TCP: shut the connection down; UDP: nothing to close).
    fn close(&mut self);
}

/// Where sessions arrive.
pub(crate) enum Listener {
    Tcp(TcpListener),
    /// The socket, and the last session's peer (its late datagrams are not a new session).
    Udp(UdpSocket, std::cell::Cell<Option<SocketAddr>>),
}

/// A session that arrived: its channel and peer, or a peer refused at the handshake.
pub(crate) enum Arrival {
    Session(Box<dyn Transport>, SocketAddr),
    Refused(SocketAddr, String),
}

impl Listener {
    /// Bind `addr` for `kind`.
    pub(crate) fn bind(addr: SocketAddr, kind: TransportKind) -> Result<Self, RtError> {
        match kind {
            TransportKind::Tcp => {
                let l = TcpListener::bind(addr)
                    .map_err(|e| RtError::io(format!("bind TCP {addr}"), e))?;
                l.set_nonblocking(true)
                    .map_err(|e| RtError::io("non-blocking listener", e))?;
                Ok(Self::Tcp(l))
            }
            TransportKind::Udp => {
                let s = UdpSocket::bind(addr)
                    .map_err(|e| RtError::io(format!("bind UDP {addr}"), e))?;
                s.set_read_timeout(Some(POLL))
                    .map_err(|e| RtError::io("UDP read timeout", e))?;
                Ok(Self::Udp(s, std::cell::Cell::new(None)))
            }
        }
    }

    /// The address bound.
    pub(crate) fn local_addr(&self) -> Result<SocketAddr, RtError> {
        match self {
            Self::Tcp(l) => l.local_addr(),
            Self::Udp(s, _) => s.local_addr(),
        }
        .map_err(|e| RtError::io("local address", e))
    }

    /// Wait for the next session; `None` if `stop` came first.
    pub(crate) fn accept(&self, stop: &AtomicBool) -> Result<Option<Arrival>, RtError> {
        loop {
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
            match self {
                Self::Tcp(l) => match l.accept() {
                    Ok((s, peer)) => {
                        let _ = s.set_nonblocking(false);
                        let _ = s.set_nodelay(true);
                        let _ = s.set_read_timeout(Some(POLL));
                        return Ok(Some(Arrival::Session(Box::new(Tcp(s)), peer)));
                    }
                    Err(e) if e.kind() == ErrorKind::WouldBlock => std::thread::sleep(POLL),
                    Err(e) => return Err(RtError::io("accept", e)),
                },
                Self::Udp(s, last) => {
                    let mut hello = vec![0u8; MAX_UDP_DATAGRAM + 1];
                    match s.recv_from(&mut hello) {
                        Ok((n, peer)) if n != 1 && last.get() == Some(peer) => {}
                        Ok((1, peer)) => {
                            last.set(Some(peer));
                            s.send_to(b"b", peer)
                                .map_err(|e| RtError::io("UDP handshake answer", e))?;
                            let sock = s.try_clone().map_err(|e| RtError::io("UDP socket", e))?;
                            return Ok(Some(Arrival::Session(Box::new(Udp { sock, peer }), peer)));
                        }
                        Ok((n, peer)) => {
                            return Ok(Some(Arrival::Refused(
                                peer,
                                format!(
                                    "refused: a {n}-byte datagram where OpenSees's UDP_Socket sends its 1-byte hello"
                                ),
                            )));
                        }
                        Err(e) if is_timeout(&e) => {}
                        // An ICMP "port unreachable" from an earlier peer: not a session.
                        Err(e) if e.kind() == ErrorKind::ConnectionRefused => {}
                        Err(e) => return Err(RtError::io("UDP receive", e)),
                    }
                }
            }
        }
    }
}

fn is_timeout(e: &std::io::Error) -> bool {
    matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut)
}

/// A read that returned `e`: one more poll interval of silence (an error once `idle` reaches
/// `timeout`), a signal (nothing), or the error itself.
fn waited(e: &std::io::Error, idle: &mut Duration, timeout: Duration) -> Result<(), String> {
    if is_timeout(e) {
        *idle += POLL;
        if *idle >= timeout {
            return Err(format!("silent for {:.1} s", timeout.as_secs_f64()));
        }
        Ok(())
    } else if e.kind() == ErrorKind::Interrupted {
        Ok(())
    } else {
        Err(e.to_string())
    }
}

/// OpenSees's `TCP_Socket`: a byte stream without framing.
struct Tcp(TcpStream);

impl Transport for Tcp {
    fn recv(&mut self, buf: &mut [u8], timeout: Duration, stop: &AtomicBool) -> Result<(), String> {
        let mut got = 0;
        let mut idle = Duration::ZERO;
        while got < buf.len() {
            quick_ack(&self.0);
            if stop.load(Ordering::Relaxed) {
                return Err("stopped (Ctrl-C)".into());
            }
            match self.0.read(&mut buf[got..]) {
                Ok(0) => {
                    return Err(if got == 0 {
                        "the connection closed".into()
                    } else {
                        format!("the connection closed after {got} of {} bytes", buf.len())
                    });
                }
                Ok(k) => {
                    got += k;
                    idle = Duration::ZERO;
                }
                Err(e) => waited(&e, &mut idle, timeout)?,
            }
        }
        Ok(())
    }

    fn send(&mut self, buf: &[u8]) -> Result<(), String> {
        self.0.write_all(buf).map_err(|e| e.to_string())
    }

    fn close(&mut self) {
        let _ = self.0.shutdown(std::net::Shutdown::Both);
    }
}

/// Acknowledge at once (Linux `TCP_QUICKACK`, which the kernel clears again): OpenSees writes
/// a trial and the force request back to back without `TCP_NODELAY`, so Nagle's algorithm holds
/// the request until the trial is acknowledged — 40 ms of delayed ACK per step otherwise.
fn quick_ack(s: &TcpStream) {
    use std::os::fd::AsRawFd;
    let one: libc::c_int = 1;
    // SAFETY: a valid socket and a c_int option of its size.
    unsafe {
        libc::setsockopt(
            s.as_raw_fd(),
            libc::IPPROTO_TCP,
            libc::TCP_QUICKACK,
            (&one as *const libc::c_int).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        );
    }
}

/// OpenSees's `UDP_Socket`: one datagram per message (or per 9126-byte piece of it).
struct Udp {
    sock: UdpSocket,
    peer: SocketAddr,
}

impl Transport for Udp {
    fn recv(&mut self, buf: &mut [u8], timeout: Duration, stop: &AtomicBool) -> Result<(), String> {
        let mut got = 0;
        let mut idle = Duration::ZERO;
        // One byte more than a piece: a longer datagram is seen as longer, not cut to size.
        let mut piece = [0u8; MAX_UDP_DATAGRAM + 1];
        while got < buf.len() {
            if stop.load(Ordering::Relaxed) {
                return Err("stopped (Ctrl-C)".into());
            }
            let want = (buf.len() - got).min(MAX_UDP_DATAGRAM);
            match self.sock.recv_from(&mut piece) {
                Ok((_, from)) if from != self.peer => {} // another peer: not this session's
                Ok((n, _)) if n != want => {
                    return Err(format!(
                        "a {n}-byte datagram where {want} bytes were expected (message of {} bytes)",
                        buf.len()
                    ));
                }
                Ok((n, _)) => {
                    buf[got..got + n].copy_from_slice(&piece[..n]);
                    got += n;
                    idle = Duration::ZERO;
                }
                // An ICMP "port unreachable" for an answer: the peer is not (yet) gone for good.
                Err(e) if e.kind() == ErrorKind::ConnectionRefused => {
                    waited(&ErrorKind::TimedOut.into(), &mut idle, timeout)?;
                }
                Err(e) => waited(&e, &mut idle, timeout)?,
            }
        }
        Ok(())
    }

    fn send(&mut self, buf: &[u8]) -> Result<(), String> {
        for piece in buf.chunks(MAX_UDP_DATAGRAM) {
            self.sock
                .send_to(piece, self.peer)
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    fn close(&mut self) {}
}
