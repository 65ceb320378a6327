//! The raw UDP profile: fixed-layout binary datagrams without a header, as Simulink Real-Time
//! (UDP Send/Receive with Byte Pack/Unpack), dSPACE and NI/LabVIEW targets exchange them at the
//! sample rate. The `[link]` table of a test description says what is in them:
//!
//! ```toml
//! [link]
//! protocol = "raw"              # "dss" (default: docs/protocol.md) or "raw"
//! send = ["u_m"]                # what dss sends, in order: the command
//! receive = ["x_p_m", "f_p_N"]  # what dss receives, in order: x_p_m and f_p_N, optionally
//!                               #   rig_status, x_p_true_m, f_p_true_N
//! type = "float64"              # every channel: "float64", "float32" or "int32"
//! byte_order = "little"         # "little" or "big"
//! scale = { }                   # int32 only: SI units per count, by channel (default 1)
//! sequence = true               # a uint32 counter before the channels
//! checksum = "none"             # "none" or "crc32": CRC-32 (IEEE) of the bytes before it, uint32 last
//! local_port = 0                # dss's UDP port (0: any free one); the peer's is --rig's
//! missing = "extrapolate"       # a datagram not in time: "extrapolate" or "hold"
//! clock = "dss"                 # who keeps the clock: "dss" (the target answers each command)
//!                               #   or "target" (it free-runs at T: dss follows its tick)
//! max_drift_ppm = 1000          # "target": the test stops if its clock drifts further
//! ```
//!
//! A datagram is `[counter: uint32] channel₁ … channelₙ [crc: uint32]`, every field in the
//! same byte order, packed without padding (Simulink's Byte Pack with alignment 1). The command
//! of sample k carries counter k; the measurement that answers it — taken at t_{k+1} — carries
//! counter k + 1 (on the target: the received counter plus one). Without a counter, the first
//! datagram to arrive after command k is the measurement of t_{k+1}.
//!
//! # Reference
//! MathWorks, *Simulink Real-Time: UDP Send, UDP Receive, Byte Pack, Byte Unpack* block
//! reference (byte alignment, little-endian targets); dSPACE, *Ethernet UDP blocks* (RTI
//! Ethernet (UDP) Blockset); NI, *LabVIEW UDP Write / Flatten To String* (big-endian by
//! default).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::protocol::channel;
use crate::udp_rig::{ChannelMap, Missing};

/// The protocol of the link to the rig.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Protocol {
    /// dss's own (docs/protocol.md).
    #[default]
    Dss,
    /// Fixed-layout datagrams without a header ([`RawSpec`]).
    Raw,
}

/// The type of every channel in a raw datagram.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ValueType {
    /// IEEE 754 double (8 bytes): Simulink `double`.
    #[default]
    Float64,
    /// IEEE 754 single (4 bytes): Simulink `single`.
    Float32,
    /// Two's-complement 32-bit integer counts (4 bytes) times [`RawSpec::scale`]: Simulink
    /// `int32`.
    Int32,
}

impl ValueType {
    /// Bytes per value.
    pub fn size(self) -> usize {
        match self {
            ValueType::Float64 => 8,
            ValueType::Float32 | ValueType::Int32 => 4,
        }
    }
}

/// Byte order of every field.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ByteOrder {
    /// Least significant byte first (x86, ARM targets; Simulink Real-Time, dSPACE).
    #[default]
    Little,
    /// Most significant byte first (network order; LabVIEW's Flatten To String).
    Big,
}

/// The checksum at the end of a raw datagram.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Checksum {
    /// None.
    #[default]
    None,
    /// CRC-32 (IEEE 802.3, as zlib's `crc32`) of every byte before it, as a uint32.
    Crc32,
}

/// The `[link]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpec {
    /// Which protocol (`dss` by default; the other keys are for `raw`).
    #[serde(default)]
    pub protocol: Protocol,
    /// What dss sends, in order.
    #[serde(default = "d_send")]
    pub send: Vec<String>,
    /// What dss receives, in order.
    #[serde(default = "d_receive")]
    pub receive: Vec<String>,
    /// The type of every channel.
    #[serde(default, rename = "type")]
    pub value_type: ValueType,
    /// Byte order of every field.
    #[serde(default)]
    pub byte_order: ByteOrder,
    /// `int32` only: SI units per count, by channel name (default 1).
    #[serde(default)]
    pub scale: BTreeMap<String, f64>,
    /// A uint32 counter before the channels.
    #[serde(default = "d_true")]
    pub sequence: bool,
    /// The checksum after them.
    #[serde(default)]
    pub checksum: Checksum,
    /// dss's own UDP port (0: any free one).
    #[serde(default)]
    pub local_port: u16,
    /// What stands in for a measurement not in time.
    #[serde(default)]
    pub missing: Missing,
    /// Who keeps the clock: dss (the target answers each command) or the target (it free-runs
    /// at T; dss follows its tick, [`crate::peer_clock`]).
    #[serde(default)]
    pub clock: PeerClockMode,
    /// The largest drift of the target's clock from dss's the test accepts (ppm).
    #[serde(default = "d_max_drift_ppm")]
    pub max_drift_ppm: f64,
}

/// Who keeps the clock of a raw link (docs/lab-links.md, timing).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PeerClockMode {
    /// dss: the target runs its model once per command and answers at once.
    #[default]
    Dss,
    /// The target free-runs at T on its own clock and answers the latest command at its tick;
    /// dss puts its sample instants half a period before the tick and follows its drift.
    Target,
}

fn d_max_drift_ppm() -> f64 {
    1000.0
}

fn d_send() -> Vec<String> {
    vec![channel::U.to_string()]
}
fn d_receive() -> Vec<String> {
    vec![channel::X_P.to_string(), channel::F_P.to_string()]
}
fn d_true() -> bool {
    true
}

impl Default for RawSpec {
    fn default() -> Self {
        Self {
            protocol: Protocol::Dss,
            send: d_send(),
            receive: d_receive(),
            value_type: ValueType::Float64,
            byte_order: ByteOrder::Little,
            scale: BTreeMap::new(),
            sequence: true,
            checksum: Checksum::None,
            local_port: 0,
            missing: Missing::Extrapolate,
            clock: PeerClockMode::Dss,
            max_drift_ppm: d_max_drift_ppm(),
        }
    }
}

/// The channels a raw measurement may carry.
pub const RECEIVABLE: [&str; 5] = [
    channel::X_P,
    channel::F_P,
    channel::STATUS,
    channel::X_P_TRUE,
    channel::F_P_TRUE,
];

impl RawSpec {
    /// Check the table; the error names the key (`link.…`) and what was expected.
    pub fn validate(&self) -> Result<(), dss_check::Invalid> {
        let k = dss_check::Keys::new("link");
        if self.send != [channel::U] {
            return Err(k.invalid(
                "send",
                format!(
                    "dss sends one command channel: [\"u_m\"], got {:?}",
                    self.send
                ),
            ));
        }
        for (i, name) in self.receive.iter().enumerate() {
            if !RECEIVABLE.contains(&name.as_str()) {
                return Err(k.invalid(
                    "receive",
                    format!(
                        "unknown channel `{name}`: expected {}",
                        RECEIVABLE.join(", ")
                    ),
                ));
            }
            if self.receive[..i].contains(name) {
                return Err(k.invalid("receive", format!("`{name}` is listed twice")));
            }
        }
        for need in [channel::X_P, channel::F_P] {
            if !self.receive.iter().any(|n| n == need) {
                return Err(k.invalid("receive", format!("must contain `{need}`")));
            }
        }
        for (name, v) in &self.scale {
            if !self.receive.contains(name) && !self.send.contains(name) {
                return Err(k.invalid("scale", format!("`{name}` is not a channel of the link")));
            }
            if !(v.is_finite() && *v > 0.0) {
                return Err(k.invalid(
                    "scale",
                    format!("{name}: SI units per count must be finite and positive, got {v}"),
                ));
            }
        }
        if !(self.max_drift_ppm.is_finite() && self.max_drift_ppm > 0.0) {
            return Err(k.invalid(
                "max_drift_ppm",
                format!(
                    "a positive number of ppm (1000 by default), got {}",
                    self.max_drift_ppm
                ),
            ));
        }
        if !self.scale.is_empty() && self.value_type != ValueType::Int32 {
            return Err(k.invalid("scale", "applies to type = \"int32\" only"));
        }
        Ok(())
    }

    /// The layout of the datagrams dss sends (commands).
    pub fn command_layout(&self) -> RawLayout {
        self.layout(&self.send)
    }

    /// The layout of the datagrams dss receives (measurements).
    pub fn measurement_layout(&self) -> RawLayout {
        self.layout(&self.receive)
    }

    fn layout(&self, names: &[String]) -> RawLayout {
        let mut scale = [1.0; MAX_RAW];
        for (i, n) in names.iter().take(MAX_RAW).enumerate() {
            scale[i] = self.scale.get(n).copied().unwrap_or(1.0);
        }
        RawLayout {
            n: names.len().min(MAX_RAW),
            value_type: self.value_type,
            byte_order: self.byte_order,
            sequence: self.sequence,
            checksum: self.checksum,
            scale,
        }
    }

    /// Where each measurement channel is.
    pub fn channel_map(&self) -> ChannelMap {
        let find = |n: &str| self.receive.iter().position(|x| x == n);
        ChannelMap {
            n: self.receive.len(),
            x_p: find(channel::X_P).unwrap_or(0),
            f_p: find(channel::F_P).unwrap_or(0),
            // Without a status channel the status is OK: index n reads the extra 0 slot.
            status: find(channel::STATUS).unwrap_or(self.receive.len()),
            x_p_true: find(channel::X_P_TRUE),
            f_p_true: find(channel::F_P_TRUE),
        }
    }
}

/// At most this many channels in a raw datagram.
pub const MAX_RAW: usize = 16;

/// Why a raw datagram was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RawError {
    /// Not the layout's length (bytes received, expected).
    Length(usize, usize),
    /// The checksum does not match.
    Checksum,
}

/// One direction's datagram layout (allocation-free encode and decode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawLayout {
    /// Channels.
    pub n: usize,
    /// Their type.
    pub value_type: ValueType,
    /// Byte order.
    pub byte_order: ByteOrder,
    /// A uint32 counter first.
    pub sequence: bool,
    /// A checksum last.
    pub checksum: Checksum,
    /// SI units per count (int32).
    pub scale: [f64; MAX_RAW],
}

impl RawLayout {
    /// The datagram's length in bytes.
    pub fn len(&self) -> usize {
        4 * usize::from(self.sequence)
            + self.n * self.value_type.size()
            + 4 * usize::from(self.checksum == Checksum::Crc32)
    }

    /// Whether the datagram is empty (never: at least one channel).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn put_u32(&self, out: &mut [u8], v: u32) {
        out.copy_from_slice(&match self.byte_order {
            ByteOrder::Little => v.to_le_bytes(),
            ByteOrder::Big => v.to_be_bytes(),
        });
    }

    fn get_u32(&self, b: &[u8]) -> u32 {
        let a = [b[0], b[1], b[2], b[3]];
        match self.byte_order {
            ByteOrder::Little => u32::from_le_bytes(a),
            ByteOrder::Big => u32::from_be_bytes(a),
        }
    }

    /// Encode `values` (SI units; `n` of them) with `counter` into `out`; the length written.
    /// An int32 channel is rounded to the nearest count and saturates at the type's range.
    pub fn encode(&self, counter: u32, values: &[f64], out: &mut [u8]) -> usize {
        let mut at = 0;
        if self.sequence {
            self.put_u32(&mut out[..4], counter);
            at = 4;
        }
        let size = self.value_type.size();
        for (i, &v) in values.iter().take(self.n).enumerate() {
            let o = &mut out[at..at + size];
            match (self.value_type, self.byte_order) {
                (ValueType::Float64, ByteOrder::Little) => o.copy_from_slice(&v.to_le_bytes()),
                (ValueType::Float64, ByteOrder::Big) => o.copy_from_slice(&v.to_be_bytes()),
                (ValueType::Float32, ByteOrder::Little) => {
                    o.copy_from_slice(&(v as f32).to_le_bytes());
                }
                (ValueType::Float32, ByteOrder::Big) => {
                    o.copy_from_slice(&(v as f32).to_be_bytes());
                }
                (ValueType::Int32, _) => {
                    let c = (v / self.scale[i]).round() as i32;
                    self.put_u32(o, c as u32);
                }
            }
            at += size;
        }
        if self.checksum == Checksum::Crc32 {
            let crc = crc32fast::hash(&out[..at]);
            self.put_u32(&mut out[at..at + 4], crc);
            at += 4;
        }
        at
    }

    /// Decode a datagram into `values` (SI units); its counter (0 without one).
    pub fn decode(&self, bytes: &[u8], values: &mut [f64]) -> Result<u32, RawError> {
        if bytes.len() != self.len() {
            return Err(RawError::Length(bytes.len(), self.len()));
        }
        let body = self.len() - 4 * usize::from(self.checksum == Checksum::Crc32);
        if self.checksum == Checksum::Crc32
            && self.get_u32(&bytes[body..]) != crc32fast::hash(&bytes[..body])
        {
            return Err(RawError::Checksum);
        }
        let mut at = 0;
        let mut counter = 0;
        if self.sequence {
            counter = self.get_u32(bytes);
            at = 4;
        }
        let size = self.value_type.size();
        for (i, v) in values.iter_mut().take(self.n).enumerate() {
            let b = &bytes[at..at + size];
            *v = match (self.value_type, self.byte_order) {
                (ValueType::Float64, ByteOrder::Little) => {
                    f64::from_le_bytes(b.try_into().unwrap_or([0; 8]))
                }
                (ValueType::Float64, ByteOrder::Big) => {
                    f64::from_be_bytes(b.try_into().unwrap_or([0; 8]))
                }
                (ValueType::Float32, ByteOrder::Little) => {
                    f64::from(f32::from_le_bytes(b.try_into().unwrap_or([0; 4])))
                }
                (ValueType::Float32, ByteOrder::Big) => {
                    f64::from(f32::from_be_bytes(b.try_into().unwrap_or([0; 4])))
                }
                (ValueType::Int32, _) => f64::from(self.get_u32(b) as i32) * self.scale[i],
            };
            at += size;
        }
        Ok(counter)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A float64 little-endian datagram with counter and CRC, written out byte by byte: the
    /// layout of a Simulink Byte Pack block ([uint32, double, double], alignment 1) followed by
    /// zlib's crc32 of the 20 bytes.
    #[test]
    fn the_layout_is_the_documented_one_byte_for_byte() {
        let spec = RawSpec {
            protocol: Protocol::Raw,
            checksum: Checksum::Crc32,
            ..RawSpec::default()
        };
        let l = spec.measurement_layout();
        assert_eq!(l.len(), 4 + 16 + 4);
        let mut b = [0u8; 64];
        let n = l.encode(7, &[1.0, -2.5], &mut b);
        assert_eq!(n, 24);
        assert_eq!(&b[..4], &[7, 0, 0, 0]);
        assert_eq!(&b[4..12], &[0, 0, 0, 0, 0, 0, 0xf0, 0x3f]); // 1.0
        assert_eq!(&b[12..20], &[0, 0, 0, 0, 0, 0, 0x04, 0xc0]); // -2.5
        // python3 -c "import zlib,struct; print(hex(zlib.crc32(struct.pack('<Idd',7,1.0,-2.5))))"
        assert_eq!(
            u32::from_le_bytes([b[20], b[21], b[22], b[23]]),
            0xf05d_b930
        );
        let mut v = [0.0; 2];
        assert_eq!(l.decode(&b[..n], &mut v), Ok(7));
        assert_eq!(v, [1.0, -2.5]);
        b[5] ^= 1;
        assert_eq!(l.decode(&b[..n], &mut v), Err(RawError::Checksum));
        assert_eq!(l.decode(&b[..n - 1], &mut v), Err(RawError::Length(23, 24)));
    }

    #[test]
    fn big_endian_int32_counts_with_a_scale() {
        let mut spec = RawSpec {
            protocol: Protocol::Raw,
            value_type: ValueType::Int32,
            byte_order: ByteOrder::Big,
            sequence: false,
            ..RawSpec::default()
        };
        spec.scale.insert("x_p_m".into(), 1e-6);
        spec.scale.insert("f_p_N".into(), 0.1);
        spec.validate().unwrap();
        let l = spec.measurement_layout();
        let mut b = [0u8; 16];
        let n = l.encode(0, &[-0.001_234, 250.0], &mut b);
        assert_eq!(&b[..n], &[0xff, 0xff, 0xfb, 0x2e, 0, 0, 0x09, 0xc4]);
        let mut v = [0.0; 2];
        l.decode(&b[..n], &mut v).unwrap();
        assert!((v[0] + 0.001_234).abs() < 1e-12 && (v[1] - 250.0).abs() < 1e-12);
    }

    #[test]
    fn errors_name_the_key() {
        let bad = RawSpec {
            receive: vec!["x_p_m".into(), "speed".into()],
            ..RawSpec::default()
        };
        let e = bad.validate().unwrap_err();
        assert_eq!(e.key, "link.receive");
        assert!(e.reason.contains("speed"), "{}", e.reason);
        let bad = RawSpec {
            receive: vec!["x_p_m".into()],
            ..RawSpec::default()
        };
        assert!(bad.validate().unwrap_err().reason.contains("f_p_N"));
        let mut bad = RawSpec::default();
        bad.scale.insert("x_p_m".into(), 1e-6);
        assert!(bad.validate().unwrap_err().reason.contains("int32"));
    }
}
