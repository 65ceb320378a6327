//! The link protocol (`docs/protocol.md`): one message per UDP datagram, little-endian, a versioned
//! 40-byte header, a payload, and a CRC-32 over both.
//!
//! ```text
//! offset size field
//!      0    4 magic "DSSL"
//!      4    2 version (1)
//!      6    1 kind (Kind)
//!      7    1 flags (0)
//!      8    8 session id (0 in Hello and in the Reject of a Hello)
//!     16    4 sequence number (per sender and session, +1 per datagram)
//!     20    2 payload length n (bytes)
//!     22    2 reserved (0)
//!     24    8 sample index k
//!     32    8 timestamp (ns, the sender's monotonic clock)
//!     40    n payload
//!   40+n    4 CRC-32 (IEEE 802.3 / zlib) of bytes [0, 40+n)
//! ```
//!
//! Encoding writes into a caller's buffer and decoding reads from one: the per-sample messages
//! ([`Kind::Command`], [`Kind::Measurement`]) are encoded and decoded without allocating. The
//! handshake messages ([`Hello`], [`Welcome`], [`Reject`], [`Bye`]) carry channel names and text and
//! allocate; they are exchanged before and after the test only.
//!
//! # Reference
//! CRC-32 as in ISO/IEC 8802-3 (IEEE 802.3) and zlib: polynomial 0x04C11DB7, reflected, initial
//! value and final XOR 0xFFFFFFFF (check value of `"123456789"`: 0xCBF43926).

use std::fmt;

use dss::outcome::{Outcome, OutcomeKind, Sensor};

/// First four bytes of every datagram.
pub const MAGIC: [u8; 4] = *b"DSSL";
/// Protocol version this crate speaks.
pub const VERSION: u16 = 1;
/// Header length (bytes).
pub const HEADER_LEN: usize = 40;
/// CRC length (bytes).
pub const CRC_LEN: usize = 4;
/// Largest datagram either side sends or accepts (bytes); below the 1500-byte Ethernet MTU.
pub const MAX_DATAGRAM: usize = 1400;
/// Largest number of channels in either direction.
pub const MAX_CHANNELS: usize = 16;
/// Longest channel name (bytes of UTF-8).
pub const MAX_NAME: usize = 32;

/// A one-byte code on the wire: a `#[repr(u8)]` enum whose variants are listed once, with their
/// byte, and `from_u8` (the variant of a byte, `None` for any other byte) generated from that list.
macro_rules! wire_code {
    (
        $(#[$meta:meta])*
        pub enum $name:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $byte:literal, )+
        }
    ) => {
        $(#[$meta])*
        #[repr(u8)]
        pub enum $name {
            $( $(#[$vmeta])* $variant = $byte, )+
        }

        impl $name {
            /// The variant of a byte, if any.
            pub fn from_u8(b: u8) -> Option<Self> {
                match b {
                    $( $byte => Some($name::$variant), )+
                    _ => None,
                }
            }
        }
    };
}

/// Channel names (with units) the virtual rig server knows.
pub mod channel {
    /// Actuator displacement command u (m), controller → rig.
    pub const U: &str = "u_m";
    /// Measured displacement x_p (m), rig → controller.
    pub const X_P: &str = "x_p_m";
    /// Measured force f_p (N), rig → controller.
    pub const F_P: &str = "f_p_N";
    /// Rig status flags (`dss_rig::RigStatus` bits as an exact integer in an f64), rig → controller.
    pub const STATUS: &str = "rig_status";
    /// Noise-free x_p of a virtual rig (m), optional.
    pub const X_P_TRUE: &str = "x_p_true_m";
    /// Noise-free f_p of a virtual rig (N), optional.
    pub const F_P_TRUE: &str = "f_p_true_N";
}

wire_code! {
    /// Message kinds.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum Kind {
        /// Controller → rig: open a session ([`Hello`]).
        Hello = 1,
        /// Rig → controller: session accepted, channel map agreed ([`Welcome`]).
        Welcome = 2,
        /// Rig → controller: handshake refused ([`Reject`]).
        Reject = 3,
        /// Controller → rig: start the test; payload u32 attempt number.
        Start = 4,
        /// Rig → controller: started; payload u32 attempt, then the measurement of sample 0.
        Started = 5,
        /// Controller → rig: the command channels of sample k.
        Command = 6,
        /// Rig → controller: the measurement channels of sample k.
        Measurement = 7,
        /// Either way: are you there? (empty payload; the header's timestamp is echoed).
        Heartbeat = 8,
        /// Answer to a heartbeat ([`HeartbeatAck`]).
        HeartbeatAck = 9,
        /// Either way: orderly end of the session ([`Bye`]).
        Bye = 10,
        /// Answer to a Bye (empty payload).
        ByeAck = 11,
    }
}

/// The fixed header of a datagram (the payload length is implied by the payload).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// Message kind.
    pub kind: Kind,
    /// Flags (reserved, 0).
    pub flags: u8,
    /// Session id (0 before a session exists).
    pub session: u64,
    /// Sender's sequence number.
    pub seq: u32,
    /// Sample index k the message refers to.
    pub sample: u64,
    /// Sender's monotonic clock (ns).
    pub timestamp_ns: u64,
}

/// Why a datagram could not be decoded.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// Shorter than a header and a CRC.
    #[error("datagram of {len} bytes is shorter than the {min}-byte minimum")]
    TooShort {
        /// Bytes received.
        len: usize,
        /// Header + CRC.
        min: usize,
    },
    /// Does not start with `DSSL`.
    #[error("bad magic {found:02x?} (expected \"DSSL\")")]
    BadMagic {
        /// The first four bytes.
        found: [u8; 4],
    },
    /// The declared payload length does not match the datagram.
    #[error("payload length {declared} does not match the datagram ({actual} bytes of payload)")]
    Length {
        /// In the header.
        declared: usize,
        /// In the datagram.
        actual: usize,
    },
    /// The CRC does not match: the datagram was corrupted.
    #[error("CRC mismatch: computed {computed:#010x}, datagram says {found:#010x}")]
    Crc {
        /// CRC of the bytes received.
        computed: u32,
        /// CRC in the datagram.
        found: u32,
    },
    /// Another protocol version.
    #[error("protocol version {found} (this side speaks version {VERSION})")]
    Version {
        /// The peer's version.
        found: u16,
    },
    /// Unknown message kind.
    #[error("unknown message kind {0}")]
    Kind(u8),
    /// The payload does not decode as its kind says.
    #[error("malformed {kind:?} payload: {msg}")]
    Payload {
        /// The kind.
        kind: Kind,
        /// What was wrong.
        msg: &'static str,
    },
}

/// Why the encoder refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// The message does not fit in [`MAX_DATAGRAM`] bytes.
    #[error("message of more than {MAX_DATAGRAM} bytes")]
    TooLong,
    /// Too many channels or a name too long.
    #[error("{0}")]
    Invalid(String),
}

/// A little-endian writer over a byte buffer.
struct Writer<'a> {
    buf: &'a mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn put(&mut self, bytes: &[u8]) -> Result<(), EncodeError> {
        let end = self.pos + bytes.len();
        if end + CRC_LEN > self.buf.len().min(MAX_DATAGRAM) {
            return Err(EncodeError::TooLong);
        }
        self.buf[self.pos..end].copy_from_slice(bytes);
        self.pos = end;
        Ok(())
    }
    fn u8(&mut self, v: u8) -> Result<(), EncodeError> {
        self.put(&[v])
    }
    fn u16(&mut self, v: u16) -> Result<(), EncodeError> {
        self.put(&v.to_le_bytes())
    }
    fn u32(&mut self, v: u32) -> Result<(), EncodeError> {
        self.put(&v.to_le_bytes())
    }
    fn u64(&mut self, v: u64) -> Result<(), EncodeError> {
        self.put(&v.to_le_bytes())
    }
    fn f64(&mut self, v: f64) -> Result<(), EncodeError> {
        self.put(&v.to_le_bytes())
    }
    fn name(&mut self, s: &str) -> Result<(), EncodeError> {
        if s.is_empty() || s.len() > MAX_NAME {
            return Err(EncodeError::Invalid(format!(
                "channel name `{s}` must have 1 to {MAX_NAME} bytes"
            )));
        }
        self.u8(s.len() as u8)?;
        self.put(s.as_bytes())
    }
    /// A channel count (u8), then the names.
    fn names(&mut self, names: &[String]) -> Result<(), EncodeError> {
        self.u8(names.len() as u8)?;
        for n in names {
            self.name(n)?;
        }
        Ok(())
    }
    fn text(&mut self, s: &str) -> Result<(), EncodeError> {
        // Text is informational: truncate (at a char boundary) to what fits.
        let room = self
            .buf
            .len()
            .min(MAX_DATAGRAM)
            .saturating_sub(self.pos + 2 + CRC_LEN);
        let mut end = s.len().min(room).min(u16::MAX as usize);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        self.u16(end as u16)?;
        self.put(&s.as_bytes()[..end])
    }
}

/// A little-endian reader over a payload.
struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    kind: Kind,
}

impl<'a> Reader<'a> {
    fn err(&self, msg: &'static str) -> DecodeError {
        DecodeError::Payload {
            kind: self.kind,
            msg,
        }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        if self.pos + n > self.buf.len() {
            return Err(self.err("truncated"));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.take(1)?[0])
    }
    fn u16(&mut self) -> Result<u16, DecodeError> {
        let b = self.take(2)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&mut self) -> Result<u32, DecodeError> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&mut self) -> Result<u64, DecodeError> {
        let b = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
    fn f64(&mut self) -> Result<f64, DecodeError> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn name(&mut self) -> Result<String, DecodeError> {
        let n = self.u8()? as usize;
        if n == 0 || n > MAX_NAME {
            return Err(self.err("channel name length out of range"));
        }
        let b = self.take(n)?;
        String::from_utf8(b.to_vec()).map_err(|_| self.err("channel name is not UTF-8"))
    }
    /// A channel count (u8, at most [`MAX_CHANNELS`], else `too_many`), then the names.
    fn names(&mut self, too_many: &'static str) -> Result<Vec<String>, DecodeError> {
        let n = self.channel_count(too_many)?;
        (0..n).map(|_| self.name()).collect()
    }
    /// A channel count (u8), at most [`MAX_CHANNELS`] (else `too_many`).
    fn channel_count(&mut self, too_many: &'static str) -> Result<usize, DecodeError> {
        let n = self.u8()? as usize;
        if n > MAX_CHANNELS {
            return Err(self.err(too_many));
        }
        Ok(n)
    }
    fn text(&mut self) -> Result<String, DecodeError> {
        let n = self.u16()? as usize;
        let b = self.take(n)?;
        Ok(String::from_utf8_lossy(b).into_owned())
    }
    fn end(&self) -> Result<(), DecodeError> {
        if self.pos == self.buf.len() {
            Ok(())
        } else {
            Err(self.err("trailing bytes"))
        }
    }
}

/// Encode a datagram into `buf`: header, the payload written by `payload`, CRC. Returns its length.
fn encode_with(
    buf: &mut [u8],
    h: &Header,
    payload: impl FnOnce(&mut Writer<'_>) -> Result<(), EncodeError>,
) -> Result<usize, EncodeError> {
    if buf.len() < HEADER_LEN + CRC_LEN {
        return Err(EncodeError::TooLong);
    }
    let mut w = Writer { buf, pos: 0 };
    w.put(&MAGIC)?;
    w.u16(VERSION)?;
    w.u8(h.kind as u8)?;
    w.u8(h.flags)?;
    w.u64(h.session)?;
    w.u32(h.seq)?;
    w.u16(0)?; // payload length, filled below
    w.u16(0)?;
    w.u64(h.sample)?;
    w.u64(h.timestamp_ns)?;
    payload(&mut w)?;
    let n = w.pos - HEADER_LEN;
    let buf = w.buf;
    buf[20..22].copy_from_slice(&(n as u16).to_le_bytes());
    let end = HEADER_LEN + n;
    let crc = crc32fast::hash(&buf[..end]);
    buf[end..end + CRC_LEN].copy_from_slice(&crc.to_le_bytes());
    Ok(end + CRC_LEN)
}

/// Decode the payload of a `kind` message with `read`, which must consume all of it.
fn decode_with<'a, T>(
    payload: &'a [u8],
    kind: Kind,
    read: impl FnOnce(&mut Reader<'a>) -> Result<T, DecodeError>,
) -> Result<T, DecodeError> {
    let mut r = Reader {
        buf: payload,
        pos: 0,
        kind,
    };
    let message = read(&mut r)?;
    r.end()?;
    Ok(message)
}

/// Encode a message whose payload is a list of f64 values ([`Kind::Command`],
/// [`Kind::Measurement`]); allocation-free.
pub fn encode_values(buf: &mut [u8], h: &Header, values: &[f64]) -> Result<usize, EncodeError> {
    if values.len() > MAX_CHANNELS {
        return Err(EncodeError::Invalid(format!(
            "{} channels (at most {MAX_CHANNELS})",
            values.len()
        )));
    }
    encode_with(buf, h, |w| {
        for &v in values {
            w.f64(v)?;
        }
        Ok(())
    })
}

/// Encode a message with an empty payload ([`Kind::Heartbeat`], [`Kind::ByeAck`]).
pub fn encode_empty(buf: &mut [u8], h: &Header) -> Result<usize, EncodeError> {
    encode_with(buf, h, |_| Ok(()))
}

/// Encode [`Kind::Start`] (`attempt`) or [`Kind::Started`] (`attempt`, then the measurement of
/// sample 0).
pub fn encode_start(
    buf: &mut [u8],
    h: &Header,
    attempt: u32,
    values: &[f64],
) -> Result<usize, EncodeError> {
    encode_with(buf, h, |w| {
        w.u32(attempt)?;
        for &v in values {
            w.f64(v)?;
        }
        Ok(())
    })
}

/// Decode a [`Kind::Start`] / [`Kind::Started`] payload: the attempt number and the values that
/// follow it (written into `out`, whose length must match).
pub fn decode_start(kind: Kind, payload: &[u8], out: &mut [f64]) -> Result<u32, DecodeError> {
    if payload.len() < 4 {
        return Err(DecodeError::Payload {
            kind,
            msg: "truncated",
        });
    }
    let attempt = u32::from_le_bytes([payload[0], payload[1], payload[2], payload[3]]);
    decode_values(kind, &payload[4..], out)?;
    Ok(attempt)
}

/// Decode an f64 payload into `out` (whose length is the agreed channel count); allocation-free.
pub fn decode_values(kind: Kind, payload: &[u8], out: &mut [f64]) -> Result<(), DecodeError> {
    if payload.len() != 8 * out.len() {
        return Err(DecodeError::Payload {
            kind,
            msg: "payload length does not match the agreed channel count",
        });
    }
    for (o, c) in out.iter_mut().zip(payload.chunks_exact(8)) {
        let mut a = [0u8; 8];
        a.copy_from_slice(c);
        *o = f64::from_le_bytes(a);
    }
    Ok(())
}

/// Check a datagram and split it into its header and payload. Checks, in order: length, magic,
/// declared payload length, CRC, version, kind.
pub fn decode(datagram: &[u8]) -> Result<(Header, &[u8]), DecodeError> {
    let len = datagram.len();
    if len < HEADER_LEN + CRC_LEN {
        return Err(DecodeError::TooShort {
            len,
            min: HEADER_LEN + CRC_LEN,
        });
    }
    let mut magic = [0u8; 4];
    magic.copy_from_slice(&datagram[..4]);
    if magic != MAGIC {
        return Err(DecodeError::BadMagic { found: magic });
    }
    let declared = u16::from_le_bytes([datagram[20], datagram[21]]) as usize;
    let actual = len - HEADER_LEN - CRC_LEN;
    if declared != actual {
        return Err(DecodeError::Length { declared, actual });
    }
    let end = HEADER_LEN + declared;
    let computed = crc32fast::hash(&datagram[..end]);
    let found = u32::from_le_bytes([
        datagram[end],
        datagram[end + 1],
        datagram[end + 2],
        datagram[end + 3],
    ]);
    if computed != found {
        return Err(DecodeError::Crc { computed, found });
    }
    let version = u16::from_le_bytes([datagram[4], datagram[5]]);
    if version != VERSION {
        return Err(DecodeError::Version { found: version });
    }
    let kind = Kind::from_u8(datagram[6]).ok_or(DecodeError::Kind(datagram[6]))?;
    let u64_at = |o: usize| {
        let mut a = [0u8; 8];
        a.copy_from_slice(&datagram[o..o + 8]);
        u64::from_le_bytes(a)
    };
    let header = Header {
        kind,
        flags: datagram[7],
        session: u64_at(8),
        seq: u32::from_le_bytes([datagram[16], datagram[17], datagram[18], datagram[19]]),
        sample: u64_at(24),
        timestamp_ns: u64_at(32),
    };
    Ok((header, &datagram[HEADER_LEN..end]))
}

/// A measurement channel asked for in a [`Hello`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelRequest {
    /// Name with unit, e.g. `x_p_m`.
    pub name: String,
    /// The controller cannot run without it (the rig rejects the handshake if it has none);
    /// optional channels are sent only if the rig has them.
    pub required: bool,
}

/// Controller → rig: open a session.
#[derive(Clone, Debug, PartialEq)]
pub struct Hello {
    /// The controller's sample time T (s); the rig rejects another.
    pub sample_time: f64,
    /// Command channels the controller will send, in payload order.
    pub commands: Vec<String>,
    /// Measurement channels it asks for.
    pub measurements: Vec<ChannelRequest>,
    /// Informational: who is calling.
    pub client: String,
}

impl Hello {
    /// Encode into `buf`.
    pub fn encode(&self, buf: &mut [u8], h: &Header) -> Result<usize, EncodeError> {
        check_count(self.commands.len())?;
        check_count(self.measurements.len())?;
        encode_with(buf, h, |w| {
            w.f64(self.sample_time)?;
            w.names(&self.commands)?;
            w.u8(self.measurements.len() as u8)?;
            for m in &self.measurements {
                w.u8(u8::from(m.required))?;
                w.name(&m.name)?;
            }
            w.text(&self.client)
        })
    }

    /// Decode a payload.
    pub fn decode(payload: &[u8]) -> Result<Self, DecodeError> {
        decode_with(payload, Kind::Hello, |r| {
            let sample_time = r.f64()?;
            let commands = r.names("too many command channels")?;
            let nm = r.channel_count("too many measurement channels")?;
            let mut measurements = Vec::with_capacity(nm);
            for _ in 0..nm {
                let flags = r.u8()?;
                if flags > 1 {
                    return Err(r.err("unknown channel flag"));
                }
                measurements.push(ChannelRequest {
                    required: flags == 1,
                    name: r.name()?,
                });
            }
            Ok(Hello {
                sample_time,
                commands,
                measurements,
                client: r.text()?,
            })
        })
    }
}

fn check_count(n: usize) -> Result<(), EncodeError> {
    if n > MAX_CHANNELS {
        Err(EncodeError::Invalid(format!(
            "{n} channels (at most {MAX_CHANNELS})"
        )))
    } else {
        Ok(())
    }
}

/// Rig → controller: the session is open; what the rig will read and send.
#[derive(Clone, Debug, PartialEq)]
pub struct Welcome {
    /// The rig's sample time T (s).
    pub sample_time: f64,
    /// When, after the instant t_k of a sample, the rig applies command k and takes the
    /// measurement it answers with (fraction of T, in (0, 1)): command k must reach it before
    /// t_k + tick_phase·T.
    pub tick_phase: f64,
    /// The rig's stroke limit (± m).
    pub stroke: f64,
    /// The rig's force rating (± N).
    pub force: f64,
    /// Samples without a command after which the rig trips and ramps itself to rest.
    pub watchdog_samples: u32,
    /// Command channels the rig reads, in payload order.
    pub commands: Vec<String>,
    /// Measurement channels the rig sends, in payload order.
    pub measurements: Vec<String>,
    /// The measurement at rest, before the test (one value per measurement channel): the initial
    /// offsets.
    pub rest: Vec<f64>,
    /// Informational: what the rig is.
    pub description: String,
}

impl Welcome {
    /// Encode into `buf`.
    pub fn encode(&self, buf: &mut [u8], h: &Header) -> Result<usize, EncodeError> {
        check_count(self.commands.len())?;
        check_count(self.measurements.len())?;
        if self.rest.len() != self.measurements.len() {
            return Err(EncodeError::Invalid(
                "one rest value per measurement channel".to_string(),
            ));
        }
        encode_with(buf, h, |w| {
            w.f64(self.sample_time)?;
            w.f64(self.tick_phase)?;
            w.f64(self.stroke)?;
            w.f64(self.force)?;
            w.u32(self.watchdog_samples)?;
            w.names(&self.commands)?;
            w.names(&self.measurements)?;
            for &v in &self.rest {
                w.f64(v)?;
            }
            w.text(&self.description)
        })
    }

    /// Decode a payload.
    pub fn decode(payload: &[u8]) -> Result<Self, DecodeError> {
        decode_with(payload, Kind::Welcome, |r| {
            let sample_time = r.f64()?;
            let tick_phase = r.f64()?;
            let stroke = r.f64()?;
            let force = r.f64()?;
            let watchdog_samples = r.u32()?;
            let commands = r.names("too many command channels")?;
            let measurements = r.names("too many measurement channels")?;
            let rest = (0..measurements.len())
                .map(|_| r.f64())
                .collect::<Result<Vec<_>, _>>()?;
            Ok(Welcome {
                sample_time,
                tick_phase,
                stroke,
                force,
                watchdog_samples,
                commands,
                measurements,
                rest,
                description: r.text()?,
            })
        })
    }
}

wire_code! {
    /// Why the rig refused a handshake.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum RejectCode {
        /// Another protocol version (the Reject is sent in version 1 framing).
        Version = 1,
        /// The sample times differ.
        SampleTime = 2,
        /// A required measurement channel or a command channel is unknown to the rig.
        Channel = 3,
        /// The rig is in a session with another controller.
        Busy = 4,
        /// The Hello did not decode.
        Malformed = 5,
    }
}

impl fmt::Display for RejectCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RejectCode::Version => "protocol version",
            RejectCode::SampleTime => "sample time",
            RejectCode::Channel => "channel map",
            RejectCode::Busy => "busy",
            RejectCode::Malformed => "malformed hello",
        })
    }
}

/// Rig → controller: the handshake is refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Reject {
    /// Why.
    pub code: RejectCode,
    /// Explanation.
    pub message: String,
}

impl Reject {
    /// Encode into `buf`.
    pub fn encode(&self, buf: &mut [u8], h: &Header) -> Result<usize, EncodeError> {
        encode_with(buf, h, |w| {
            w.u8(self.code as u8)?;
            w.text(&self.message)
        })
    }

    /// Decode a payload.
    pub fn decode(payload: &[u8]) -> Result<Self, DecodeError> {
        decode_with(payload, Kind::Reject, |r| {
            let code = RejectCode::from_u8(r.u8()?).ok_or_else(|| r.err("unknown reject code"))?;
            Ok(Reject {
                code,
                message: r.text()?,
            })
        })
    }
}

/// Answer to a heartbeat: the heartbeat's timestamp and sequence number, echoed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeartbeatAck {
    /// The heartbeat's timestamp (ns, the heartbeat sender's clock).
    pub echo_timestamp_ns: u64,
    /// The heartbeat's sequence number.
    pub echo_seq: u32,
}

impl HeartbeatAck {
    /// Encode into `buf` (allocation-free).
    pub fn encode(&self, buf: &mut [u8], h: &Header) -> Result<usize, EncodeError> {
        encode_with(buf, h, |w| {
            w.u64(self.echo_timestamp_ns)?;
            w.u32(self.echo_seq)
        })
    }

    /// Decode a payload (allocation-free).
    pub fn decode(payload: &[u8]) -> Result<Self, DecodeError> {
        decode_with(payload, Kind::HeartbeatAck, |r| {
            Ok(HeartbeatAck {
                echo_timestamp_ns: r.u64()?,
                echo_seq: r.u32()?,
            })
        })
    }
}

wire_code! {
    /// Why a session ends.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum ByeReason {
        /// The test ran to its end.
        Completed = 0,
        /// The test was stopped by an interlock, a fault or an operator.
        Aborted = 1,
        /// The test diverged and was stopped.
        Unstable = 2,
        /// A dry run ended.
        DryRun = 3,
        /// The rig's watchdog tripped (rig → controller).
        Watchdog = 4,
        /// The sender is shutting down.
        Shutdown = 5,
    }
}

/// Either way: orderly end of the session.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Bye {
    /// Why.
    pub reason: ByeReason,
    /// Explanation.
    pub message: String,
}

impl Bye {
    /// Encode into `buf`.
    pub fn encode(&self, buf: &mut [u8], h: &Header) -> Result<usize, EncodeError> {
        encode_with(buf, h, |w| {
            w.u8(self.reason as u8)?;
            w.text(&self.message)
        })
    }

    /// Decode a payload.
    pub fn decode(payload: &[u8]) -> Result<Self, DecodeError> {
        decode_with(payload, Kind::Bye, |r| {
            let reason = ByeReason::from_u8(r.u8()?).ok_or_else(|| r.err("unknown bye reason"))?;
            Ok(Bye {
                reason,
                message: r.text()?,
            })
        })
    }
}

impl ByeReason {
    /// The reason code for a test that ended as `kind`: completed, unstable (diverged,
    /// tracking lost) or aborted (everything else; the Bye's text says which).
    pub fn of(kind: &OutcomeKind) -> Self {
        match kind {
            OutcomeKind::Completed => ByeReason::Completed,
            OutcomeKind::Diverged(_) | OutcomeKind::TrackingLost => ByeReason::Unstable,
            _ => ByeReason::Aborted,
        }
    }
}

impl Bye {
    /// The Bye that tells the peer how the test ended: the reason code of the outcome's kind
    /// ([`ByeReason::of`]) and the typed outcome in the text, read back by [`outcome`](Self::outcome):
    ///
    /// ```text
    /// [KIND/CAUSE/SENSOR at AT_S s] REASON      e.g. [aborted/link/- at 2.315 s] link lost: …
    /// ```
    ///
    /// (`-` for a cause or sensor the kind does not have; names as in `summary.json`'s `outcome`).
    pub fn of_outcome(o: &Outcome) -> Self {
        let sensor = o.kind.sensor().map(|s| match s {
            Sensor::Displacement => "displacement",
            Sensor::Force => "force",
        });
        Bye {
            reason: ByeReason::of(&o.kind),
            message: format!(
                "[{}/{}/{} at {} s] {}",
                o.kind.name(),
                o.kind.cause().unwrap_or("-"),
                sensor.unwrap_or("-"),
                o.at_s,
                o.reason
            ),
        }
    }

    /// The typed outcome a Bye of [`of_outcome`](Self::of_outcome) carries; `None` for a Bye
    /// that tells none (a dry run's, a shutdown, a peer that does not say).
    pub fn outcome(&self) -> Option<Outcome> {
        let rest = self.message.strip_prefix('[')?;
        let (tag, reason) = match rest.split_once("] ") {
            Some(x) => x,
            None => (rest.strip_suffix(']')?, ""),
        };
        let mut words = tag.split(' ');
        let names = words.next()?;
        let (Some("at"), Some(at), Some("s"), None) =
            (words.next(), words.next(), words.next(), words.next())
        else {
            return None;
        };
        let at_s: f64 = at.parse().ok()?;
        let mut n = names.split('/');
        let (kind, cause, sensor) = (
            n.next()?,
            n.next().filter(|x| *x != "-"),
            n.next().filter(|x| *x != "-"),
        );
        if n.next().is_some() {
            return None;
        }
        let kind = OutcomeKind::from_names(kind, cause, sensor)?;
        Some(Outcome::stopped(kind, at_s, reason))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(kind: Kind) -> Header {
        Header {
            kind,
            flags: 0,
            session: 0x0123_4567_89ab_cdef,
            seq: 7,
            sample: 42,
            timestamp_ns: 1_000_000_007,
        }
    }

    #[test]
    fn crc_is_the_ieee_crc32() {
        assert_eq!(crc32fast::hash(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn values_round_trip_with_the_documented_layout() {
        let mut buf = [0u8; MAX_DATAGRAM];
        let h = header(Kind::Measurement);
        let n = encode_values(&mut buf, &h, &[1.5, -2.25, f64::NAN]).unwrap();
        assert_eq!(n, HEADER_LEN + 24 + CRC_LEN);
        assert_eq!(&buf[..4], b"DSSL");
        assert_eq!(&buf[4..6], &[1, 0]);
        assert_eq!(buf[6], 7);
        assert_eq!(&buf[8..16], &0x0123_4567_89ab_cdef_u64.to_le_bytes());
        assert_eq!(&buf[16..20], &[7, 0, 0, 0]);
        assert_eq!(&buf[20..22], &[24, 0]);
        assert_eq!(&buf[24..32], &42u64.to_le_bytes());
        assert_eq!(&buf[40..48], &1.5f64.to_le_bytes());
        let (h2, p) = decode(&buf[..n]).unwrap();
        assert_eq!(h2, h);
        let mut out = [0.0; 3];
        decode_values(h2.kind, p, &mut out).unwrap();
        assert_eq!(out[..2], [1.5, -2.25]);
        assert!(out[2].is_nan());
        let mut two = [0.0; 2];
        assert!(decode_values(h2.kind, p, &mut two).is_err());
    }

    #[test]
    fn every_single_bit_flip_is_detected() {
        let mut buf = [0u8; MAX_DATAGRAM];
        let n = encode_values(&mut buf, &header(Kind::Command), &[0.012_345]).unwrap();
        for bit in 0..8 * n {
            let mut b = buf;
            b[bit / 8] ^= 1 << (bit % 8);
            assert!(decode(&b[..n]).is_err(), "bit {bit} flipped went unnoticed");
        }
    }

    #[test]
    fn handshake_messages_round_trip() {
        let mut buf = [0u8; MAX_DATAGRAM];
        let hello = Hello {
            sample_time: 1e-3,
            commands: vec![channel::U.into()],
            measurements: vec![
                ChannelRequest {
                    name: channel::X_P.into(),
                    required: true,
                },
                ChannelRequest {
                    name: channel::X_P_TRUE.into(),
                    required: false,
                },
            ],
            client: "dss run".into(),
        };
        let n = hello.encode(&mut buf, &header(Kind::Hello)).unwrap();
        let (h, p) = decode(&buf[..n]).unwrap();
        assert_eq!(h.kind, Kind::Hello);
        assert_eq!(Hello::decode(p).unwrap(), hello);

        let welcome = Welcome {
            sample_time: 1e-3,
            tick_phase: 0.5,
            stroke: 0.12,
            force: 25e3,
            watchdog_samples: 50,
            commands: vec![channel::U.into()],
            measurements: vec![channel::X_P.into(), channel::F_P.into()],
            rest: vec![1e-5, -2.0],
            description: "virtual rig — first-order".into(),
        };
        let n = welcome.encode(&mut buf, &header(Kind::Welcome)).unwrap();
        let (_, p) = decode(&buf[..n]).unwrap();
        assert_eq!(Welcome::decode(p).unwrap(), welcome);

        let reject = Reject {
            code: RejectCode::Channel,
            message: "no channel `x`".into(),
        };
        let n = reject.encode(&mut buf, &header(Kind::Reject)).unwrap();
        let (_, p) = decode(&buf[..n]).unwrap();
        assert_eq!(Reject::decode(p).unwrap(), reject);

        let bye = Bye {
            reason: ByeReason::Aborted,
            message: "Ctrl-C".into(),
        };
        let n = bye.encode(&mut buf, &header(Kind::Bye)).unwrap();
        let (_, p) = decode(&buf[..n]).unwrap();
        assert_eq!(Bye::decode(p).unwrap(), bye);
        assert_eq!(bye.outcome(), None, "a Bye without a typed outcome");

        // The typed outcome goes over the wire and comes back as it was.
        use dss::outcome::{AbortCause, SensorFault};
        for o in [
            Outcome::completed(12.5),
            Outcome::stopped(
                OutcomeKind::Aborted(AbortCause::Link),
                2.315,
                "link lost: 10 measurements missed [sic] in a row",
            ),
            Outcome::stopped(
                OutcomeKind::SensorFault {
                    fault: SensorFault::Stuck,
                    sensor: Some(Sensor::Force),
                },
                0.25,
                "",
            ),
            Outcome::stopped(OutcomeKind::TrackingLost, 7.0, "tracking lost"),
        ] {
            let bye = Bye::of_outcome(&o);
            let n = bye.encode(&mut buf, &header(Kind::Bye)).unwrap();
            let (_, p) = decode(&buf[..n]).unwrap();
            let back = Bye::decode(p).unwrap();
            assert_eq!(back.reason, ByeReason::of(&o.kind));
            assert_eq!(back.outcome(), Some(o.clone()), "{}", back.message);
        }
        assert_eq!(
            Bye::of_outcome(&Outcome::stopped(
                OutcomeKind::Diverged(dss::outcome::DivergenceCause::NonFinite),
                1.0,
                "x"
            ))
            .reason,
            ByeReason::Unstable
        );
        for garbled in [
            "[aborted/link/- at x s] y",
            "[aborted/bogus/- at 1 s] y",
            "aborted",
        ] {
            let b = Bye {
                reason: ByeReason::Aborted,
                message: garbled.into(),
            };
            assert_eq!(b.outcome(), None, "{garbled}");
        }

        let ack = HeartbeatAck {
            echo_timestamp_ns: 99,
            echo_seq: 3,
        };
        let n = ack.encode(&mut buf, &header(Kind::HeartbeatAck)).unwrap();
        let (_, p) = decode(&buf[..n]).unwrap();
        assert_eq!(HeartbeatAck::decode(p).unwrap(), ack);

        let n = encode_start(&mut buf, &header(Kind::Started), 3, &[0.5, 1.0]).unwrap();
        let (h, p) = decode(&buf[..n]).unwrap();
        let mut v = [0.0; 2];
        assert_eq!(decode_start(h.kind, p, &mut v).unwrap(), 3);
        assert_eq!(v, [0.5, 1.0]);
    }

    #[test]
    fn malformed_datagrams_say_what_is_wrong() {
        assert!(matches!(
            decode(&[0u8; 10]),
            Err(DecodeError::TooShort { len: 10, .. })
        ));
        let mut buf = [0u8; MAX_DATAGRAM];
        let n = encode_values(&mut buf, &header(Kind::Command), &[1.0]).unwrap();
        let mut b = buf;
        b[0] = b'X';
        assert!(matches!(decode(&b[..n]), Err(DecodeError::BadMagic { .. })));
        assert!(matches!(
            decode(&buf[..n - 1]),
            Err(DecodeError::Length { .. })
        ));
        // A well-formed datagram of another version (CRC recomputed).
        let mut b = buf;
        b[4] = 2;
        let crc = crc32fast::hash(&b[..n - 4]);
        b[n - 4..n].copy_from_slice(&crc.to_le_bytes());
        assert_eq!(
            decode(&b[..n]).unwrap_err(),
            DecodeError::Version { found: 2 }
        );
        let mut b = buf;
        b[6] = 99;
        let crc = crc32fast::hash(&b[..n - 4]);
        b[n - 4..n].copy_from_slice(&crc.to_le_bytes());
        assert_eq!(decode(&b[..n]).unwrap_err(), DecodeError::Kind(99));
        // Names too long are refused by the encoder.
        let hello = Hello {
            sample_time: 1e-3,
            commands: vec!["x".repeat(40)],
            measurements: vec![],
            client: String::new(),
        };
        assert!(hello.encode(&mut buf, &header(Kind::Hello)).is_err());
    }
}
