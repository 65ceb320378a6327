//! When a datagram arrived: the kernel's receive timestamp (`SO_TIMESTAMPNS`), on the loop's
//! clock.
//!
//! A loop that reads its socket after a late wake-up sees every datagram "late" if it takes the
//! read time as the arrival: on a loaded VM that is most of what a clock follower
//! ([`crate::peer_clock`]) would measure. The kernel stamps each datagram when the network
//! stack received it, before any wake-up of the reader; [`RxSocket::recv_from`] reads it with
//! `recvmsg` from the `SCM_TIMESTAMPNS` control message (a stack buffer: nothing allocates).
//!
//! The stamp is on `CLOCK_REALTIME`, the loop's deadlines on `CLOCK_MONOTONIC`
//! ([`crate::clock::now_ns`]). Both advance at the same (NTP-disciplined) rate; their difference
//! changes only when the wall clock is stepped. [`RxSocket`] estimates it as the realtime
//! reading bracketed by the narrowest of a few pairs of monotonic readings (the vDSO, no
//! system call), refreshes it every [`RxSocket::REFRESH_NS`], and takes a stamp that converts to
//! after the read or more than [`RxSocket::MAX_AGE_NS`] before it (a step of the wall clock, a
//! kernel without the option) as absent: the datagram's arrival is then its read time, and
//! [`RxSocket::read_timestamps`] counts it.
//!
//! The kernel turns its receive stamping on shortly after the first socket of the machine asks
//! for it (a deferred switch): until then it stamps a datagram when it is read. The links open
//! their sockets before the dry run, long before the test's first datagram.
//!
//! # Reference
//! Linux kernel documentation, *Timestamping* (`Documentation/networking/timestamping.rst`):
//! `SO_TIMESTAMPNS`, `SCM_TIMESTAMPNS`; `clock_gettime(2)` on `CLOCK_REALTIME` and
//! `CLOCK_MONOTONIC`.

use std::io;
use std::net::{SocketAddr, SocketAddrV4, SocketAddrV6, UdpSocket};
use std::os::fd::AsRawFd;

use crate::clock::now_ns;

/// `CLOCK_REALTIME` now (ns).
fn realtime_ns() -> i64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid out-pointer; CLOCK_REALTIME always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_REALTIME, &mut ts) };
    ts.tv_sec * 1_000_000_000 + ts.tv_nsec
}

/// `CLOCK_REALTIME` − `CLOCK_MONOTONIC` (ns): the realtime reading taken between the two
/// monotonic readings closest together of five tries.
pub fn realtime_offset_ns() -> i64 {
    let mut best = (i64::MAX, 0);
    for _ in 0..5 {
        let m1 = now_ns();
        let r = realtime_ns();
        let m2 = now_ns();
        if m2 - m1 < best.0 {
            best = (m2 - m1, r - (m1 + (m2 - m1) / 2));
        }
    }
    best.1
}

/// A datagram read: its length, sender and arrival (monotonic ns).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Received {
    /// Bytes in the buffer.
    pub len: usize,
    /// The sender.
    pub from: SocketAddr,
    /// When it arrived on `CLOCK_MONOTONIC` (the kernel's stamp, else the read time).
    pub at_ns: i64,
    /// Whether `at_ns` is the kernel's stamp.
    pub kernel: bool,
}

/// Control-message space for one `timespec` (8-byte aligned, as `cmsghdr` wants).
#[repr(C, align(8))]
struct Control([u8; 64]);

/// A UDP socket whose datagrams carry the kernel's receive time.
#[derive(Debug)]
pub struct RxSocket {
    socket: UdpSocket,
    enabled: bool,
    offset_ns: i64,
    refreshed_ns: i64,
    kernel: u64,
    read: u64,
}

impl RxSocket {
    /// How often the realtime → monotonic offset is measured again (ns).
    pub const REFRESH_NS: i64 = 100_000_000;
    /// A kernel stamp older than this when read is taken as wrong (ns).
    pub const MAX_AGE_NS: i64 = 1_000_000_000;

    /// `socket` with kernel receive timestamps asked for (the read time where refused).
    pub fn new(socket: UdpSocket) -> Self {
        let on: libc::c_int = 1;
        // SAFETY: a valid socket and a valid option value of its size.
        let r = unsafe {
            libc::setsockopt(
                socket.as_raw_fd(),
                libc::SOL_SOCKET,
                libc::SO_TIMESTAMPNS,
                (&raw const on).cast(),
                std::mem::size_of::<libc::c_int>() as libc::socklen_t,
            )
        };
        let now = now_ns();
        Self {
            socket,
            enabled: r == 0,
            offset_ns: realtime_offset_ns(),
            refreshed_ns: now,
            kernel: 0,
            read: 0,
        }
    }

    /// The socket.
    pub fn socket(&self) -> &UdpSocket {
        &self.socket
    }

    /// Whether the kernel accepted `SO_TIMESTAMPNS`.
    pub fn kernel_enabled(&self) -> bool {
        self.enabled
    }

    /// Datagrams whose arrival is the kernel's stamp.
    pub fn kernel_timestamps(&self) -> u64 {
        self.kernel
    }

    /// Datagrams whose arrival is their read time (no usable stamp).
    pub fn read_timestamps(&self) -> u64 {
        self.read
    }

    /// Read one pending datagram into `buf` (the socket's own blocking mode applies).
    ///
    /// # Errors
    /// As `recvmsg(2)`: `WouldBlock` when nothing is pending, and the rest.
    pub fn recv_from(&mut self, buf: &mut [u8]) -> io::Result<Received> {
        // SAFETY: all-zero is a valid sockaddr_storage.
        let mut name: libc::sockaddr_storage = unsafe { std::mem::zeroed() };
        let mut control = Control([0; 64]);
        let mut iov = libc::iovec {
            iov_base: buf.as_mut_ptr().cast(),
            iov_len: buf.len(),
        };
        // SAFETY: all-zero is a valid msghdr; its pointers are set below.
        let mut msg: libc::msghdr = unsafe { std::mem::zeroed() };
        msg.msg_name = (&raw mut name).cast();
        msg.msg_namelen = std::mem::size_of::<libc::sockaddr_storage>() as libc::socklen_t;
        msg.msg_iov = &raw mut iov;
        msg.msg_iovlen = 1;
        msg.msg_control = control.0.as_mut_ptr().cast();
        msg.msg_controllen = control.0.len() as _;
        // SAFETY: `msg` points at live buffers of the lengths it declares.
        let n = unsafe { libc::recvmsg(self.socket.as_raw_fd(), &raw mut msg, 0) };
        if n < 0 {
            return Err(io::Error::last_os_error());
        }
        let read_ns = now_ns();
        let from = socket_addr(&name)
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidData, "unknown address family"))?;
        let mut stamp = None;
        // SAFETY: the control buffer was filled by the kernel; the CMSG macros walk it within
        // `msg_controllen`.
        unsafe {
            let mut c = libc::CMSG_FIRSTHDR(&raw const msg);
            while !c.is_null() {
                if (*c).cmsg_level == libc::SOL_SOCKET && (*c).cmsg_type == libc::SCM_TIMESTAMPNS {
                    let ts: libc::timespec =
                        std::ptr::read_unaligned(libc::CMSG_DATA(c).cast::<libc::timespec>());
                    stamp = Some(ts.tv_sec * 1_000_000_000 + ts.tv_nsec);
                }
                c = libc::CMSG_NXTHDR(&raw const msg, c);
            }
        }
        if read_ns - self.refreshed_ns > Self::REFRESH_NS {
            self.offset_ns = realtime_offset_ns();
            self.refreshed_ns = read_ns;
        }
        let at = stamp
            .map(|s| s - self.offset_ns)
            // A few µs of slack: the offset is known to the width of its bracket.
            .filter(|&at| at <= read_ns + 20_000 && read_ns - at < Self::MAX_AGE_NS);
        let (at_ns, kernel) = match at {
            Some(at) => {
                self.kernel += 1;
                (at.min(read_ns), true)
            }
            None => {
                self.read += 1;
                (read_ns, false)
            }
        };
        Ok(Received {
            len: n as usize,
            from,
            at_ns,
            kernel,
        })
    }
}

/// The address `recvmsg` filled in.
fn socket_addr(s: &libc::sockaddr_storage) -> Option<SocketAddr> {
    match libc::c_int::from(s.ss_family) {
        libc::AF_INET => {
            // SAFETY: the family says the storage holds a sockaddr_in.
            let a: libc::sockaddr_in =
                unsafe { std::ptr::read((s as *const libc::sockaddr_storage).cast()) };
            Some(SocketAddr::V4(SocketAddrV4::new(
                u32::from_be(a.sin_addr.s_addr).into(),
                u16::from_be(a.sin_port),
            )))
        }
        libc::AF_INET6 => {
            // SAFETY: the family says the storage holds a sockaddr_in6.
            let a: libc::sockaddr_in6 =
                unsafe { std::ptr::read((s as *const libc::sockaddr_storage).cast()) };
            Some(SocketAddr::V6(SocketAddrV6::new(
                a.sin6_addr.s6_addr.into(),
                u16::from_be(a.sin6_port),
                a.sin6_flowinfo,
                a.sin6_scope_id,
            )))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A datagram sent after a mark and read well after it: the kernel's stamp is between the
    /// send and the read, not the read time.
    #[test]
    fn the_arrival_is_the_kernels_stamp_not_the_read_time() {
        let a = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut b = RxSocket::new(UdpSocket::bind("127.0.0.1:0").unwrap());
        assert!(b.kernel_enabled());
        // The kernel turns its receive stamping on a moment after the first socket asks.
        std::thread::sleep(std::time::Duration::from_millis(50));
        let before = now_ns();
        a.send_to(b"x", b.socket().local_addr().unwrap()).unwrap();
        let sent = now_ns();
        std::thread::sleep(std::time::Duration::from_millis(30));
        let r = b.recv_from(&mut [0u8; 16]).unwrap();
        let read = now_ns();
        assert_eq!((r.len, r.from), (1, a.local_addr().unwrap()));
        assert!(r.kernel, "{r:?}");
        // The bracket of the offset is a few µs wide.
        assert!(
            r.at_ns >= before - 50_000,
            "{} before the send",
            before - r.at_ns
        );
        assert!(
            r.at_ns <= sent + 20_000_000,
            "{} ns after the send",
            r.at_ns - sent
        );
        assert!(read - r.at_ns >= 25_000_000, "{r:?}");
        assert_eq!((b.kernel_timestamps(), b.read_timestamps()), (1, 0));
        b.socket().set_nonblocking(true).unwrap();
        let e = b.recv_from(&mut [0u8; 16]).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::WouldBlock);
    }

    #[test]
    fn ipv6_senders_are_read() {
        let Ok(a) = UdpSocket::bind("[::1]:0") else {
            eprintln!("no IPv6 loopback here: skipped");
            return;
        };
        let mut b = RxSocket::new(UdpSocket::bind("[::1]:0").unwrap());
        a.send_to(b"yz", b.socket().local_addr().unwrap()).unwrap();
        let r = b.recv_from(&mut [0u8; 16]).unwrap();
        assert_eq!((r.len, r.from), (2, a.local_addr().unwrap()));
    }
}
