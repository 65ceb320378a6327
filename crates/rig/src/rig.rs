//! The [`Rig`] seam: command in, measured displacement and force out, once per sample.

use crate::{RigError, RigStatus};

/// One sample's measurement, as the controller sees it (after the sensors: noise, offset,
/// quantisation, clipping).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement {
    /// Measured displacement x_p of the physical substructure (m), from the LVDT on the actuator
    /// rod, relative to the rig's fixed frame.
    pub x_p: f64,
    /// Measured force f_p (N), from the load cell on the actuator rod: the force the actuator
    /// applies to the physical substructure, plate inertia included
    /// (f_p = m_p ẍ_p + c_p ẋ_p + f_k(x_p)).
    pub f_p: f64,
    /// Condition flags latched over the sample (see [`RigStatus`]).
    pub status: RigStatus,
}

/// Noise-free internal state of a virtual rig at a sample instant: what a simulation can record
/// beside the [`Measurement`]. Real rigs have none ([`Rig::truth`] returns `None`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RigTruth {
    /// Time t_k = k·T of the sample (s).
    pub t: f64,
    /// True displacement x_p (m).
    pub x_p: f64,
    /// True velocity ẋ_p (m/s).
    pub v_p: f64,
    /// True acceleration ẍ_p (m/s²).
    pub a_p: f64,
    /// True load-cell force f_p = m_p ẍ_p + c_p ẋ_p + f_k (N).
    pub f_p: f64,
    /// Restoring force f_k(x_p) of the specimen (spring or hysteresis law) (N).
    pub f_k: f64,
    /// Command u\[k−1\] held over the sample interval that ended at this instant, as the rig
    /// applied it: after the D/A converter when the rig has one (`[rig.command_converter]`:
    /// saturated and quantised), else as given (m).
    pub u: f64,
    /// Delayed command u_zoh(t − τ) entering the actuator at this instant (left limit) (m).
    pub u_delayed: f64,
    /// Interpolated delayed command w(t) that drives the transfer system (m); see the crate
    /// documentation on command interpolation.
    pub u_interpolated: f64,
    /// Force the actuator develops (N): f_p for the first-order transfer system; piston area ×
    /// load pressure for the servo-hydraulic model (includes the piston's own inertia and
    /// friction forces).
    pub f_actuator: f64,
    /// Load pressure p_L across the piston (Pa); 0 for the first-order transfer system.
    pub p_load: f64,
    /// Servo-valve spool opening (fraction of full opening, −1…1 in the valid range); 0 for the
    /// first-order transfer system.
    pub valve: f64,
}

/// A rig: the lab's hardware (actuator + physical substructure + sensors) behind one interface,
/// stepped once per controller sample. The engine drives it as
///
/// ```text
/// let m0 = rig.start()?;          // measurement at sample 0
/// for k in 0.. {
///     let u_k = controller(...);  // uses measurement k
///     let m = rig.step(u_k)?;     // u_k held over [t_k, t_{k+1}), measurement at t_{k+1}
/// }
/// rig.stop()?;
/// ```
///
/// A [`VirtualRig`](crate::VirtualRig) simulates the hardware; a real rig (`dss-rt`) forwards the
/// command over UDP. The engine does not know which one it drives.
pub trait Rig: Send {
    /// Controller sample time T (s).
    fn sample_time(&self) -> f64;

    /// Brings the rig to rest at its initial state and returns the measurement at sample 0.
    fn start(&mut self) -> Result<Measurement, RigError>;

    /// Holds the command `u` (m, actuator displacement command) over one sample (zero-order
    /// hold) and returns the measurement taken at the next sample instant.
    ///
    /// # Errors
    /// [`RigError::NonFiniteCommand`] for a NaN or infinite `u` (the rig state is left
    /// unchanged), [`RigError::NotStarted`] before [`start`](Rig::start) or after
    /// [`stop`](Rig::stop).
    fn step(&mut self, u: f64) -> Result<Measurement, RigError>;

    /// Orderly stop (a virtual rig just stops; a real one ramps down — not this crate's business).
    fn stop(&mut self) -> Result<(), RigError> {
        Ok(())
    }

    /// Noise-free internal state of a virtual rig (None for a real rig): what a simulation can
    /// record beside the measurement.
    fn truth(&self) -> Option<RigTruth> {
        None
    }
}
