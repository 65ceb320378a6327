//! Safety interlocks of a real-time test: the `[safety]` table and [`Safety`], which checks every
//! sample's measurement and command against it. Any [`Interlock`] (and Ctrl-C) stops the test the
//! controlled way: the command ramps to `safe_position` ([`crate::ramp::Ramp`]), the test is
//! marked aborted with the reason and time, and the data are kept.
//!
//! ```toml
//! [safety]
//! stroke = 0.12              # |x_p| and |u| limit (m)           — the paper's actuator: ±120 mm
//! force = 25e3               # |f_p| limit (N)                   — and ±25 kN
//! velocity = 1.0             # |ẋ_p| and |u̇| limit, both rates over 4 samples (m/s)
//! tracking_error = 0.02      # |e| = |x_n − x_p| limit (m)
//! link_loss = 10             # consecutive samples without a fresh measurement
//! max_lateness = 0.005       # s: a sample reached this late means the loop lost real time
//! stuck_samples = 100        # a reading bit-identical this long ...
//! stuck_motion = 1e-3        # ... while the command moved this much (m) is stuck
//! spike_displacement = 0.005 # |Δx_p| in one sample (m) that no actuator can do: a spike
//! spike_force = 15e3         # |Δf_p| in one sample (N)
//! safe_position = 0.0        # where a controlled stop takes the command (m)
//! ramp_velocity = 0.05       # its velocity limit (m/s)
//! ramp_acceleration = 10.0   # its acceleration limit (m/s²)
//! settle = 0.2               # s held at the safe position before the session is closed
//! max_offset_displacement = 1e-3  # dry run: |x_p| at rest (m)
//! max_offset_force = 250.0        # dry run: |f_p| at rest (N)
//! ```
//!
//! The defaults suit the paper's test: its built-in motion drives the command and the plate at
//! up to 0.64 m/s, and its force changes by at most 0.63 kN per sample — but a single command
//! held by the rig (a late sample) makes the plate's inertia force jump by about
//! m_p·a·|u̇|·T/T = 114.3 kg × 75 1/s × 0.6 m/s ≈ 5 kN, which is real force, not a faulty sensor;
//! hence a force spike only beyond 15 kN.
//!
//! Checks on a measurement: finite (a NaN or infinite x_p or f_p is a sensor fault), the rig's
//! `INTERLOCK` flag, its stroke and force flags, |x_p| ≤ stroke, |f_p| ≤ force, a jump beyond the
//! spike limits, a reading frozen while the command moves, the measured velocity, and the run of
//! missed measurements. Checks on a command, before it is sent: finite; |u̇| ≤ velocity (both
//! rates over 4 samples: a velocity limit is about the servo-valve's flow, a sustained rate — one
//! sample's step after a held measurement is not one);
//! |e| ≤ tracking_error; and the stroke *with the braking distance*: a command moving outward at
//! u̇ must satisfy |u| + u̇²/(2·ramp_acceleration) + |u̇|·T ≤ stroke, so that a controlled stop
//! begun from the last command sent can always brake within the stroke (the discrete ramp brakes
//! within u̇²/(2a) + u̇T/2) — the interlock trips early enough that the stop never needs a step. Numerical divergence is the engine's [`dss::engine::Stepper`]
//! (with its `Monitor`). Fixed cost, no allocation: an [`Interlock`] carries numbers, its message
//! is formatted once, after the stop.

use std::fmt;

use dss_rig::{Measurement, RigStatus};
use serde::{Deserialize, Serialize};

use crate::RtError;

/// The `[safety]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetySpec {
    /// |x_p| and |u| limit (m).
    #[serde(default = "d_stroke")]
    pub stroke: f64,
    /// |f_p| limit (N).
    #[serde(default = "d_force")]
    pub force: f64,
    /// |ẋ_p| and |u̇| limit (m/s).
    #[serde(default = "d_velocity")]
    pub velocity: f64,
    /// |e| limit (m).
    #[serde(default = "d_tracking")]
    pub tracking_error: f64,
    /// Consecutive missed measurements that count as a lost link.
    #[serde(default = "d_link_loss")]
    pub link_loss: u32,
    /// Lateness (s) of a sample that means the loop has lost real time (the rig held the
    /// commands meanwhile, and the burst that follows would jerk it).
    #[serde(default = "d_max_lateness")]
    pub max_lateness: f64,
    /// Samples a bit-identical reading must last to be stuck.
    #[serde(default = "d_stuck_samples")]
    pub stuck_samples: u32,
    /// Command motion (m) over those samples that a live reading would have followed.
    #[serde(default = "d_stuck_motion")]
    pub stuck_motion: f64,
    /// |Δx_p| in one sample (m) that counts as a spike.
    #[serde(default = "d_spike_x")]
    pub spike_displacement: f64,
    /// |Δf_p| in one sample (N) that counts as a spike.
    #[serde(default = "d_spike_f")]
    pub spike_force: f64,
    /// Where a controlled stop takes the command (m).
    #[serde(default)]
    pub safe_position: f64,
    /// Velocity limit of the controlled stop (m/s).
    #[serde(default = "d_ramp_v")]
    pub ramp_velocity: f64,
    /// Acceleration limit of the controlled stop (m/s²).
    #[serde(default = "d_ramp_a")]
    pub ramp_acceleration: f64,
    /// Time held at the safe position before the session is closed (s).
    #[serde(default = "d_settle")]
    pub settle: f64,
    /// Dry run: largest |x_p| at rest (m).
    #[serde(default = "d_offset_x")]
    pub max_offset_displacement: f64,
    /// Dry run: largest |f_p| at rest (N).
    #[serde(default = "d_offset_f")]
    pub max_offset_force: f64,
}

fn d_stroke() -> f64 {
    0.12
}
fn d_force() -> f64 {
    25e3
}
fn d_velocity() -> f64 {
    1.0
}
fn d_tracking() -> f64 {
    0.02
}
fn d_link_loss() -> u32 {
    10
}
fn d_max_lateness() -> f64 {
    0.005
}
fn d_stuck_samples() -> u32 {
    100
}
fn d_stuck_motion() -> f64 {
    1e-3
}
fn d_spike_x() -> f64 {
    0.005
}
fn d_spike_f() -> f64 {
    15e3
}
fn d_ramp_v() -> f64 {
    0.05
}
fn d_ramp_a() -> f64 {
    10.0
}
fn d_settle() -> f64 {
    0.2
}
fn d_offset_x() -> f64 {
    1e-3
}
fn d_offset_f() -> f64 {
    250.0
}

impl Default for SafetySpec {
    fn default() -> Self {
        Self {
            stroke: d_stroke(),
            force: d_force(),
            velocity: d_velocity(),
            tracking_error: d_tracking(),
            link_loss: d_link_loss(),
            max_lateness: d_max_lateness(),
            stuck_samples: d_stuck_samples(),
            stuck_motion: d_stuck_motion(),
            spike_displacement: d_spike_x(),
            spike_force: d_spike_f(),
            safe_position: 0.0,
            ramp_velocity: d_ramp_v(),
            ramp_acceleration: d_ramp_a(),
            settle: d_settle(),
            max_offset_displacement: d_offset_x(),
            max_offset_force: d_offset_f(),
        }
    }
}

impl SafetySpec {
    /// Check every value; errors name the key.
    pub fn validate(&self, origin: &str) -> Result<(), RtError> {
        for (key, v) in [
            ("stroke", self.stroke),
            ("force", self.force),
            ("velocity", self.velocity),
            ("tracking_error", self.tracking_error),
            ("stuck_motion", self.stuck_motion),
            ("max_lateness", self.max_lateness),
            ("spike_displacement", self.spike_displacement),
            ("spike_force", self.spike_force),
            ("ramp_velocity", self.ramp_velocity),
            ("ramp_acceleration", self.ramp_acceleration),
            ("max_offset_displacement", self.max_offset_displacement),
            ("max_offset_force", self.max_offset_force),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(RtError::config(
                    origin,
                    format!("safety.{key}"),
                    format!("must be a positive number (SI units), got {v}"),
                ));
            }
        }
        if !(self.settle.is_finite() && self.settle >= 0.0) {
            return Err(RtError::config(
                origin,
                "safety.settle",
                format!("must be a time ≥ 0 in seconds, got {}", self.settle),
            ));
        }
        if self.link_loss == 0 {
            return Err(RtError::config(
                origin,
                "safety.link_loss",
                "must be at least 1 sample",
            ));
        }
        if self.stuck_samples < 2 {
            return Err(RtError::config(
                origin,
                "safety.stuck_samples",
                "must be at least 2 samples",
            ));
        }
        if !(self.safe_position.is_finite() && self.safe_position.abs() < self.stroke) {
            return Err(RtError::config(
                origin,
                "safety.safe_position",
                format!(
                    "must lie within the stroke (±{} m), got {}",
                    self.stroke, self.safe_position
                ),
            ));
        }
        Ok(())
    }
}

/// A sensor channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sensor {
    /// The displacement transducer (x_p).
    Displacement,
    /// The load cell (f_p).
    Force,
}

impl fmt::Display for Sensor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Sensor::Displacement => "displacement (x_p)",
            Sensor::Force => "force (f_p)",
        })
    }
}

/// Why a test was stopped by a safety interlock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interlock {
    /// Ctrl-C or SIGTERM.
    Interrupted,
    /// |x_p| beyond the stroke limit.
    Stroke {
        /// Measured x_p (m).
        x_p: f64,
        /// The limit (m).
        limit: f64,
    },
    /// The command could not be stopped within the stroke limit (it was not sent).
    CommandStroke {
        /// The command (m).
        u: f64,
        /// Its rate (m/s).
        v: f64,
        /// Where braking at the ramp's acceleration would take it (m).
        reach: f64,
        /// The limit (m).
        limit: f64,
    },
    /// |f_p| beyond the force limit.
    Force {
        /// Measured f_p (N).
        f_p: f64,
        /// The limit (N).
        limit: f64,
    },
    /// Measured |ẋ_p| beyond the velocity limit.
    Velocity {
        /// Estimated velocity (m/s).
        v: f64,
        /// The limit (m/s).
        limit: f64,
    },
    /// Command rate |u̇| beyond the velocity limit (the command was not sent).
    CommandVelocity {
        /// Command rate (m/s).
        v: f64,
        /// The limit (m/s).
        limit: f64,
    },
    /// |e| beyond the tracking-error limit.
    TrackingError {
        /// e = x_n − x_p (m).
        e: f64,
        /// The limit (m).
        limit: f64,
    },
    /// The loop reached a sample this late: it lost real time.
    Overrun {
        /// Lateness (s).
        lateness: f64,
        /// The limit (s).
        limit: f64,
    },
    /// No fresh measurement for this many consecutive samples.
    LinkLoss {
        /// Consecutive missed samples.
        samples: u32,
    },
    /// A reading is NaN or infinite.
    SensorNonFinite {
        /// Which.
        sensor: Sensor,
    },
    /// A reading is frozen while the command moves.
    SensorStuck {
        /// Which.
        sensor: Sensor,
        /// Samples it has been frozen.
        samples: u32,
        /// How far the command moved meanwhile (m).
        motion: f64,
    },
    /// A reading jumped further in one sample than the limit.
    SensorSpike {
        /// Which.
        sensor: Sensor,
        /// The jump (m or N).
        jump: f64,
        /// The limit.
        limit: f64,
    },
    /// The rig reports its hydraulic interlock (or its watchdog) tripped.
    RigInterlock,
    /// The rig reports its stroke or force limit.
    RigLimit {
        /// The status flags.
        status: RigStatus,
    },
    /// The rig ended the session.
    RigClosed,
    /// The command could not be sent.
    SendFailed,
    /// The log could not be written (disk full, I/O error): the test stops rather than run on
    /// unrecorded.
    LogFailed,
    /// A free-running peer's clock drifts from dss's beyond `link.max_drift_ppm`
    /// ([`crate::peer_clock`]): its sample time is not the description's.
    ClockDrift {
        /// The drift measured (ppm; positive: the peer's period is longer).
        ppm: f64,
        /// The bound (ppm).
        limit: f64,
    },
}

impl Interlock {
    /// A short stable name for files (`summary.json`'s `interlock`).
    pub fn code(&self) -> &'static str {
        match self {
            Interlock::Interrupted => "interrupted",
            Interlock::Stroke { .. } => "stroke",
            Interlock::CommandStroke { .. } => "command_stroke",
            Interlock::Force { .. } => "force",
            Interlock::Velocity { .. } => "velocity",
            Interlock::CommandVelocity { .. } => "command_velocity",
            Interlock::TrackingError { .. } => "tracking_error",
            Interlock::LinkLoss { .. } => "link_loss",
            Interlock::Overrun { .. } => "overrun",
            Interlock::SensorNonFinite { .. } => "sensor_non_finite",
            Interlock::SensorStuck { .. } => "sensor_stuck",
            Interlock::SensorSpike { .. } => "sensor_spike",
            Interlock::RigInterlock => "rig_interlock",
            Interlock::RigLimit { .. } => "rig_limit",
            Interlock::RigClosed => "rig_closed",
            Interlock::SendFailed => "send_failed",
            Interlock::LogFailed => "log_failed",
            Interlock::ClockDrift { .. } => "clock_drift",
        }
    }

    /// A number per interlock for the time series (`interlock` column; 0 = none).
    pub fn number(&self) -> u32 {
        match self {
            Interlock::Interrupted => 1,
            Interlock::Stroke { .. } => 2,
            Interlock::CommandStroke { .. } => 3,
            Interlock::Force { .. } => 4,
            Interlock::Velocity { .. } => 5,
            Interlock::CommandVelocity { .. } => 6,
            Interlock::TrackingError { .. } => 7,
            Interlock::LinkLoss { .. } => 8,
            Interlock::SensorNonFinite { .. } => 9,
            Interlock::SensorStuck { .. } => 10,
            Interlock::SensorSpike { .. } => 11,
            Interlock::RigInterlock => 12,
            Interlock::RigLimit { .. } => 13,
            Interlock::RigClosed => 14,
            Interlock::SendFailed => 15,
            Interlock::Overrun { .. } => 16,
            Interlock::LogFailed => 17,
            Interlock::ClockDrift { .. } => 18,
        }
    }
}

impl fmt::Display for Interlock {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Interlock::Interrupted => write!(f, "interrupted by the operator (Ctrl-C / SIGTERM)"),
            Interlock::Stroke { x_p, limit } => write!(
                f,
                "stroke limit: |x_p| = {:.2} mm exceeds safety.stroke = {:.1} mm",
                1e3 * x_p.abs(),
                1e3 * limit
            ),
            Interlock::CommandStroke { u, v, reach, limit } => write!(
                f,
                "stroke limit: the command u = {:.2} mm moving at {:.3} m/s would need {:.2} mm to brake (safety.ramp_acceleration), beyond safety.stroke = {:.1} mm (not sent)",
                1e3 * u,
                v,
                1e3 * reach.abs(),
                1e3 * limit
            ),
            Interlock::Force { f_p, limit } => write!(
                f,
                "force limit: |f_p| = {:.3} kN exceeds safety.force = {:.3} kN",
                1e-3 * f_p.abs(),
                1e-3 * limit
            ),
            Interlock::Velocity { v, limit } => write!(
                f,
                "velocity limit: |ẋ_p| = {:.3} m/s exceeds safety.velocity = {limit} m/s",
                v.abs()
            ),
            Interlock::CommandVelocity { v, limit } => write!(
                f,
                "velocity limit: the command moves at {:.3} m/s, beyond safety.velocity = {limit} m/s (not sent)",
                v.abs()
            ),
            Interlock::TrackingError { e, limit } => write!(
                f,
                "tracking error: |e| = {:.2} mm exceeds safety.tracking_error = {:.1} mm",
                1e3 * e.abs(),
                1e3 * limit
            ),
            Interlock::Overrun { lateness, limit } => write!(
                f,
                "real time lost: the loop reached a sample {:.2} ms late (safety.max_lateness = {:.2} ms)",
                1e3 * lateness,
                1e3 * limit
            ),
            Interlock::LinkLoss { samples } => write!(
                f,
                "link lost: no measurement from the rig for {samples} consecutive samples (safety.link_loss)"
            ),
            Interlock::SensorNonFinite { sensor } => {
                write!(f, "sensor fault: the {sensor} reading is not a number")
            }
            Interlock::SensorStuck {
                sensor,
                samples,
                motion,
            } => write!(
                f,
                "sensor fault: the {sensor} reading has not changed for {samples} samples while the command moved {:.2} mm (safety.stuck_samples, safety.stuck_motion)",
                1e3 * motion
            ),
            Interlock::SensorSpike {
                sensor,
                jump,
                limit,
            } => write!(
                f,
                "sensor fault: the {sensor} reading jumped by {jump:.4e} in one sample (limit {limit:.4e}: safety.spike_displacement / spike_force)"
            ),
            Interlock::RigInterlock => {
                write!(f, "the rig reports its interlock tripped (INTERLOCK)")
            }
            Interlock::RigLimit { status } => {
                write!(f, "the rig reports a limit ({status})")
            }
            Interlock::RigClosed => write!(f, "the rig ended the session"),
            Interlock::SendFailed => write!(f, "the command could not be sent to the rig"),
            Interlock::LogFailed => write!(
                f,
                "the log could not be written (see log.error in summary.json): the test was stopped rather than run on unrecorded"
            ),
            Interlock::ClockDrift { ppm, limit } => write!(
                f,
                "clock drift: the target's clock runs {ppm:+.0} ppm off dss's, beyond link.max_drift_ppm = {limit:.0} ppm (its sample time is not the description's; or the target answers each command at once rather than free-running: link.clock = \"dss\")"
            ),
        }
    }
}

/// Stuck-reading detector of one channel.
#[derive(Clone, Copy, Debug)]
struct Stuck {
    bits: u64,
    run: u32,
    u_min: f64,
    u_max: f64,
}

impl Stuck {
    fn new() -> Self {
        Self {
            bits: u64::MAX,
            run: 0,
            u_min: f64::INFINITY,
            u_max: f64::NEG_INFINITY,
        }
    }

    /// Feed a reading with the command in force; returns (run, motion) when it is stuck.
    fn feed(&mut self, v: f64, u: f64, samples: u32, motion: f64) -> Option<(u32, f64)> {
        let bits = v.to_bits();
        if bits != self.bits {
            self.bits = bits;
            self.run = 1;
            self.u_min = u;
            self.u_max = u;
            return None;
        }
        self.run = self.run.saturating_add(1);
        self.u_min = self.u_min.min(u);
        self.u_max = self.u_max.max(u);
        let moved = self.u_max - self.u_min;
        (self.run >= samples && moved > motion).then_some((self.run, moved))
    }
}

const VEL_SPAN: usize = 4;

/// The per-sample safety checks of one test.
#[derive(Clone, Debug)]
pub struct Safety {
    spec: SafetySpec,
    ts: f64,
    prev: Option<(f64, f64)>,
    xs: [f64; VEL_SPAN + 1],
    n_xs: usize,
    stuck_x: Stuck,
    stuck_f: Stuck,
    last_u: Option<f64>,
    /// The last VEL_SPAN commands sent, oldest first.
    us: [f64; VEL_SPAN],
    n_us: usize,
}

impl Safety {
    /// Checks with the limits of `spec` at sample time `ts`.
    pub fn new(spec: &SafetySpec, ts: f64) -> Self {
        Self {
            spec: spec.clone(),
            ts,
            prev: None,
            xs: [0.0; VEL_SPAN + 1],
            n_xs: 0,
            stuck_x: Stuck::new(),
            stuck_f: Stuck::new(),
            last_u: None,
            us: [0.0; VEL_SPAN],
            n_us: 0,
        }
    }

    /// The limits.
    pub fn spec(&self) -> &SafetySpec {
        &self.spec
    }

    /// Check how late the loop reached a sample (s).
    pub fn check_lateness(&self, lateness: f64) -> Option<Interlock> {
        (lateness > self.spec.max_lateness).then_some(Interlock::Overrun {
            lateness,
            limit: self.spec.max_lateness,
        })
    }

    /// Check the measurement of a sample (`fresh`: it arrived in time; `missed`: consecutive
    /// samples without a fresh one).
    pub fn check_measurement(
        &mut self,
        m: &Measurement,
        fresh: bool,
        missed: u32,
    ) -> Option<Interlock> {
        let s = &self.spec;
        if missed >= s.link_loss {
            return Some(Interlock::LinkLoss { samples: missed });
        }
        if !m.x_p.is_finite() {
            return Some(Interlock::SensorNonFinite {
                sensor: Sensor::Displacement,
            });
        }
        if !m.f_p.is_finite() {
            return Some(Interlock::SensorNonFinite {
                sensor: Sensor::Force,
            });
        }
        if m.status.contains(RigStatus::INTERLOCK) {
            return Some(Interlock::RigInterlock);
        }
        if m.status
            .intersects(RigStatus::STROKE_LIMIT | RigStatus::FORCE_LIMIT)
        {
            return Some(Interlock::RigLimit { status: m.status });
        }
        if !fresh {
            return None; // a held measurement says nothing new
        }
        if let Some((x0, f0)) = self.prev {
            let (dx, df) = ((m.x_p - x0).abs(), (m.f_p - f0).abs());
            if dx > s.spike_displacement {
                return Some(Interlock::SensorSpike {
                    sensor: Sensor::Displacement,
                    jump: dx,
                    limit: s.spike_displacement,
                });
            }
            if df > s.spike_force {
                return Some(Interlock::SensorSpike {
                    sensor: Sensor::Force,
                    jump: df,
                    limit: s.spike_force,
                });
            }
        }
        self.prev = Some((m.x_p, m.f_p));
        if m.x_p.abs() > s.stroke {
            return Some(Interlock::Stroke {
                x_p: m.x_p,
                limit: s.stroke,
            });
        }
        if m.f_p.abs() > s.force {
            return Some(Interlock::Force {
                f_p: m.f_p,
                limit: s.force,
            });
        }
        let u = self.last_u.unwrap_or(0.0);
        if let Some((run, motion)) = self.stuck_x.feed(m.x_p, u, s.stuck_samples, s.stuck_motion) {
            return Some(Interlock::SensorStuck {
                sensor: Sensor::Displacement,
                samples: run,
                motion,
            });
        }
        if let Some((run, motion)) = self.stuck_f.feed(m.f_p, u, s.stuck_samples, s.stuck_motion) {
            return Some(Interlock::SensorStuck {
                sensor: Sensor::Force,
                samples: run,
                motion,
            });
        }
        // Velocity over VEL_SPAN samples (fresh ones).
        self.xs.copy_within(1.., 0);
        self.xs[VEL_SPAN] = m.x_p;
        self.n_xs = (self.n_xs + 1).min(VEL_SPAN + 1);
        if self.n_xs == VEL_SPAN + 1 {
            let v = (self.xs[VEL_SPAN] - self.xs[0]) / (VEL_SPAN as f64 * self.ts);
            if v.abs() > s.velocity {
                return Some(Interlock::Velocity {
                    v,
                    limit: s.velocity,
                });
            }
        }
        None
    }

    /// Check a command before it is sent (`e` = x_n − x_p of the sample); remembers it when it
    /// passes.
    pub fn check_command(&mut self, u: f64, e: f64) -> Option<Interlock> {
        let s = &self.spec;
        let v = self.last_u.map_or(0.0, |u0| (u - u0) / self.ts);
        let outward = if u * v > 0.0 { v.abs() } else { 0.0 };
        let reach = u.abs() + outward * outward / (2.0 * s.ramp_acceleration) + outward * self.ts;
        if !(reach <= s.stroke) {
            return Some(Interlock::CommandStroke {
                u,
                v,
                reach,
                limit: s.stroke,
            });
        }
        // The rate over VEL_SPAN samples (fewer at the start).
        let n = self.n_us.min(VEL_SPAN);
        if n > 0 {
            let u0 = self.us[VEL_SPAN - n];
            let v_span = (u - u0) / (n as f64 * self.ts);
            if v_span.abs() > s.velocity {
                return Some(Interlock::CommandVelocity {
                    v: v_span,
                    limit: s.velocity,
                });
            }
        }
        if e.abs() > s.tracking_error {
            return Some(Interlock::TrackingError {
                e,
                limit: s.tracking_error,
            });
        }
        self.last_u = Some(u);
        self.us.copy_within(1.., 0);
        self.us[VEL_SPAN - 1] = u;
        self.n_us = (self.n_us + 1).min(VEL_SPAN);
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(x: f64, f: f64) -> Measurement {
        Measurement {
            x_p: x,
            f_p: f,
            status: RigStatus::OK,
        }
    }

    #[test]
    fn each_limit_trips_with_its_reason() {
        let spec = SafetySpec::default();
        let ts = 1e-3;
        let cases: [(Measurement, &str); 6] = [
            (m(f64::NAN, 0.0), "sensor_non_finite"),
            (m(0.0, f64::INFINITY), "sensor_non_finite"),
            (m(0.121, 0.0), "stroke"),
            (m(0.0, -25_001.0), "force"),
            (
                Measurement {
                    status: RigStatus::INTERLOCK,
                    ..m(0.0, 0.0)
                },
                "rig_interlock",
            ),
            (
                Measurement {
                    status: RigStatus::FORCE_LIMIT,
                    ..m(0.0, 0.0)
                },
                "rig_limit",
            ),
        ];
        for (meas, code) in cases {
            let mut s = Safety::new(&spec, ts);
            let i = s.check_measurement(&meas, true, 0).expect(code);
            assert_eq!(i.code(), code, "{i}");
            assert!(!i.to_string().is_empty());
        }
        let mut s = Safety::new(&spec, ts);
        assert_eq!(
            s.check_measurement(&m(0.0, 0.0), false, 10).unwrap().code(),
            "link_loss"
        );
        assert!(s.check_lateness(0.004).is_none());
        assert_eq!(s.check_lateness(0.0051).unwrap().code(), "overrun");
        let mut s = Safety::new(&spec, ts);
        assert!(s.check_measurement(&m(0.0, 0.0), true, 0).is_none());
        assert_eq!(
            s.check_measurement(&m(0.006, 0.0), true, 0).unwrap().code(),
            "sensor_spike"
        );
        let mut s = Safety::new(&spec, ts);
        assert!(s.check_command(0.01, 0.0).is_none());
        assert_eq!(
            s.check_command(0.0111, 0.0).unwrap().code(),
            "command_velocity"
        );
        assert_eq!(
            s.check_command(0.0101, 0.021).unwrap().code(),
            "tracking_error"
        );
        assert_eq!(s.check_command(0.2, 0.0).unwrap().code(), "command_stroke");
        // The rate is taken over four samples: a 1.5 mm step after three samples at rest is
        // 0.375 m/s, within 1 m/s; 1.5 mm every sample is 1.5 m/s and trips once four are in.
        let mut s = Safety::new(&spec, ts);
        for _ in 0..4 {
            assert!(s.check_command(0.0, 0.0).is_none());
        }
        assert!(s.check_command(0.0015, 0.0).is_none());
        assert!(s.check_command(0.0030, 0.0).is_none());
        let i = s.check_command(0.0045, 0.0).unwrap();
        assert!(
            matches!(i, Interlock::CommandVelocity { v, .. } if (v - 1.125).abs() < 1e-9),
            "{i:?}"
        );
        // At 0.5 m/s outward, braking at 10 m/s² takes 12.5 mm (+ 0.5 mm for the sample): the
        // interlock trips 13 mm before the stroke.
        let mut s = Safety::new(&spec, ts);
        let mut tripped = None;
        for k in 0..1000 {
            let u = 0.5 * k as f64 * ts;
            if let Some(i) = s.check_command(u, 0.0) {
                tripped = Some((u, i));
                break;
            }
        }
        let (u, i) = tripped.unwrap();
        assert_eq!(i.code(), "command_stroke");
        assert!((u - (0.12 - 0.013)).abs() < 0.6e-3, "tripped at u = {u}");
    }

    #[test]
    fn a_frozen_reading_is_stuck_only_while_the_command_moves() {
        let spec = SafetySpec::default();
        let ts = 1e-3;
        let mut s = Safety::new(&spec, ts);
        // At rest: identical readings for a long time are fine.
        for _ in 0..500 {
            assert!(s.check_command(0.0, 0.0).is_none());
            assert!(s.check_measurement(&m(0.0, 0.0), true, 0).is_none());
        }
        // The command ramps at 20 mm/s; x_p follows, f_p freezes.
        let mut tripped = None;
        for k in 0..500 {
            let u = 0.02 * k as f64 * ts;
            assert!(s.check_command(u, 0.0).is_none());
            if let Some(i) = s.check_measurement(&m(u, 123.0), true, 0) {
                tripped = Some((k, i));
                break;
            }
        }
        let (k, i) = tripped.expect("stuck force detected");
        assert_eq!(i.code(), "sensor_stuck");
        assert!(
            matches!(
                i,
                Interlock::SensorStuck {
                    sensor: Sensor::Force,
                    ..
                }
            ),
            "{i}"
        );
        // 1 mm of command motion at 20 mm/s takes 50 samples; the run must also reach 100.
        assert!((99..=101).contains(&k), "k = {k}");
    }

    #[test]
    fn velocity_is_estimated_over_four_samples() {
        let spec = SafetySpec {
            velocity: 0.3,
            ..SafetySpec::default()
        };
        let ts = 1e-3;
        let mut s = Safety::new(&spec, ts);
        let mut hit = None;
        for k in 0..50 {
            let x = 0.4 * k as f64 * ts; // 0.4 m/s
            if let Some(i) = s.check_measurement(&m(x, 10.0 * k as f64), true, 0) {
                hit = Some((k, i));
                break;
            }
        }
        let (k, i) = hit.unwrap();
        assert_eq!(k, 4);
        assert!(matches!(i, Interlock::Velocity { v, .. } if (v - 0.4).abs() < 1e-9));
    }

    #[test]
    fn validation_names_the_key() {
        let bad = SafetySpec {
            ramp_velocity: 0.0,
            ..SafetySpec::default()
        };
        let e = bad.validate("t.toml").unwrap_err().to_string();
        assert!(e.contains("safety.ramp_velocity"), "{e}");
        let bad = SafetySpec {
            safe_position: 0.2,
            ..SafetySpec::default()
        };
        assert!(bad.validate("t.toml").is_err());
    }
}
