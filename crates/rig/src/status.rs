//! [`RigStatus`]: the bit flags a rig reports with every measurement.

use std::fmt;
use std::ops::{BitOr, BitOrAssign};

/// Bit flags describing the rig's condition during one sample, reported with every
/// [`Measurement`](crate::Measurement). `RigStatus::OK` (all bits clear) means nothing to report.
///
/// The flags are *latched over the sample*: a flag is set if the condition held at any internal
/// sub-step of the sample interval that led to the measurement, not only at the sample instant.
///
/// | flag | bit | set by | meaning |
/// |---|---|---|---|
/// | [`STROKE_LIMIT`](Self::STROKE_LIMIT) | 0 | virtual and real rigs | the piston reached an end stop (x_p at ± the stroke limit); the motion is saturated there |
/// | [`FORCE_LIMIT`](Self::FORCE_LIMIT) | 1 | virtual and real rigs | the actuator force exceeded its rating (beyond ± the force limit) |
/// | [`SENSOR_FAULT`](Self::SENSOR_FAULT) | 2 | virtual and real rigs | a sensor reading is invalid: the signal was outside its converter's range and was clipped |
/// | [`INTERLOCK`](Self::INTERLOCK) | 3 | real rigs | the hydraulic safety interlock has tripped (hydraulics off or in a safe hold) |
/// | [`VALVE_SATURATION`](Self::VALVE_SATURATION) | 4 | servo-hydraulic model, real rigs | the servo-valve is fully open: the actuator is flow (velocity) limited and no longer follows the inner-loop law |
/// | [`DEADLINE_MISS`](Self::DEADLINE_MISS) | 5 | real-time rigs | a real-time deadline was missed: the command of this sample was applied late or the previous one was held |
/// | [`LINK_FAULT`](Self::LINK_FAULT) | 6 | remote rigs | a packet was lost, late or corrupted on the link to the rig; the measurement may be stale |
/// | [`COMMAND_SATURATION`](Self::COMMAND_SATURATION) | 7 | virtual rig with `[rig.command_converter]` | the command u of the sample was beyond the D/A converter's range and was saturated there (reported and counted, not a stop) |
///
/// Bits 8–31 are free for future use; [`fmt::Display`] prints unknown bits as `BIT<n>`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct RigStatus(pub u32);

impl RigStatus {
    /// Nothing to report.
    pub const OK: RigStatus = RigStatus(0);
    /// The piston reached an end stop (x_p at ± the stroke limit); the stroke is saturated there.
    pub const STROKE_LIMIT: RigStatus = RigStatus(1 << 0);
    /// The actuator force exceeded its rating (beyond ± the force limit).
    pub const FORCE_LIMIT: RigStatus = RigStatus(1 << 1);
    /// A sensor signal was outside its converter's range; the reading was clipped.
    pub const SENSOR_FAULT: RigStatus = RigStatus(1 << 2);
    /// The hydraulic safety interlock has tripped (set by real rigs only).
    pub const INTERLOCK: RigStatus = RigStatus(1 << 3);
    /// The servo-valve is fully open: the actuator is flow (velocity) limited.
    pub const VALVE_SATURATION: RigStatus = RigStatus(1 << 4);
    /// A real-time deadline was missed (set by real-time rigs only).
    pub const DEADLINE_MISS: RigStatus = RigStatus(1 << 5);
    /// A packet was lost, late or corrupted on the link to a remote rig.
    pub const LINK_FAULT: RigStatus = RigStatus(1 << 6);
    /// The command was beyond the D/A converter's range and was saturated there.
    pub const COMMAND_SATURATION: RigStatus = RigStatus(1 << 7);

    /// The named flags, in bit order, for printing and parsing.
    pub const NAMED: [(RigStatus, &'static str); 8] = [
        (Self::STROKE_LIMIT, "STROKE_LIMIT"),
        (Self::FORCE_LIMIT, "FORCE_LIMIT"),
        (Self::SENSOR_FAULT, "SENSOR_FAULT"),
        (Self::INTERLOCK, "INTERLOCK"),
        (Self::VALVE_SATURATION, "VALVE_SATURATION"),
        (Self::DEADLINE_MISS, "DEADLINE_MISS"),
        (Self::LINK_FAULT, "LINK_FAULT"),
        (Self::COMMAND_SATURATION, "COMMAND_SATURATION"),
    ];

    /// True when no flag is set.
    #[inline]
    pub const fn is_ok(self) -> bool {
        self.0 == 0
    }

    /// True when every flag of `other` is set in `self`.
    #[inline]
    pub const fn contains(self, other: RigStatus) -> bool {
        self.0 & other.0 == other.0
    }

    /// True when at least one flag of `other` is set in `self`.
    #[inline]
    pub const fn intersects(self, other: RigStatus) -> bool {
        self.0 & other.0 != 0
    }

    /// Sets the flags of `other`.
    #[inline]
    pub fn insert(&mut self, other: RigStatus) {
        self.0 |= other.0;
    }

    /// Clears the flags of `other`.
    #[inline]
    pub fn remove(&mut self, other: RigStatus) {
        self.0 &= !other.0;
    }

    /// Sets the flags of `other` when `condition` holds.
    #[inline]
    pub fn set_if(&mut self, other: RigStatus, condition: bool) {
        if condition {
            self.insert(other);
        }
    }
}

impl BitOr for RigStatus {
    type Output = RigStatus;
    #[inline]
    fn bitor(self, rhs: RigStatus) -> RigStatus {
        RigStatus(self.0 | rhs.0)
    }
}

impl BitOrAssign for RigStatus {
    #[inline]
    fn bitor_assign(&mut self, rhs: RigStatus) {
        self.0 |= rhs.0;
    }
}

impl fmt::Display for RigStatus {
    /// `OK`, or the set flags joined by `|` (e.g. `STROKE_LIMIT|FORCE_LIMIT`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_ok() {
            return f.write_str("OK");
        }
        let mut first = true;
        for bit in 0..32 {
            let flag = RigStatus(1 << bit);
            if !self.contains(flag) {
                continue;
            }
            if !first {
                f.write_str("|")?;
            }
            first = false;
            match Self::NAMED.iter().find(|(s, _)| *s == flag) {
                Some((_, name)) => f.write_str(name)?,
                None => write!(f, "BIT{bit}")?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_are_distinct_bits() {
        let mut all = 0u32;
        for (flag, _) in RigStatus::NAMED {
            assert_eq!(flag.0.count_ones(), 1);
            assert_eq!(all & flag.0, 0);
            all |= flag.0;
        }
    }

    #[test]
    fn display_and_set_operations() {
        assert_eq!(RigStatus::OK.to_string(), "OK");
        let mut s = RigStatus::OK;
        s.insert(RigStatus::FORCE_LIMIT);
        s |= RigStatus::STROKE_LIMIT;
        assert!(s.contains(RigStatus::STROKE_LIMIT | RigStatus::FORCE_LIMIT));
        assert!(!s.contains(RigStatus::SENSOR_FAULT));
        assert_eq!(s.to_string(), "STROKE_LIMIT|FORCE_LIMIT");
        s.remove(RigStatus::STROKE_LIMIT);
        assert_eq!(s, RigStatus::FORCE_LIMIT);
        assert_eq!(RigStatus(1 << 9).to_string(), "BIT9");
    }
}
