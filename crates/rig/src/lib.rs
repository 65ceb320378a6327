//! # dss-rig — the `Rig` seam and the virtual rig
//!
//! In a real-time dynamic substructuring (DSS) test a part of the structure is tested for real in
//! the lab, coupled at 1 kHz through a servo-hydraulic actuator to a simulation of the rest. This
//! crate is the lab side of that loop, behind one small trait, [`Rig`]: once per controller sample
//! the engine hands it the actuator command `u` and gets back the measured displacement and force
//! of the physical substructure ([`Measurement`]) with condition flags ([`RigStatus`]). It knows
//! nothing of controllers or numerical substructures. A real rig (reached over UDP, in `dss-rt`)
//! implements the same trait; [`VirtualRig`] simulates the paper's hardware, built from a serde
//! description, [`RigSpec`] ([`RigSpec::enokida2016`] is the rig of the reference paper).
//!
//! ```
//! use dss_rig::{Rig, RigSpec, VirtualRig};
//! let mut rig = VirtualRig::new(&RigSpec::enokida2016())?;
//! let mut m = rig.start()?;                  // measurement at t_0
//! for k in 0..1000 {
//!     let u = 0.01 * (k as f64 * 1e-3 * 2.0 * std::f64::consts::PI).sin(); // controller output
//!     m = rig.step(u)?;                      // u held over [t_k, t_k+1), measurement at t_k+1
//!     assert!(m.status.is_ok());
//! }
//! let truth = rig.truth().unwrap();          // noise-free state, for the record
//! assert!((m.x_p - truth.x_p).abs() < 3e-5); // LVDT noise 5 µm rms
//! # Ok::<(), dss_rig::RigError>(())
//! ```
//!
//! ## The virtual rig
//!
//! ```text
//! u[k] ─► zero-order hold ─► delay τ ─► interpolation ─► transfer system ─► x_p, ẋ_p, ẍ_p ─► specimen ─► f_p
//!                                                         ▲   (models with CSI only)            │
//!                                                         └──────────── f_k(x_p), m_p, c_p ◄────┘
//!                                               sensors: x_p ─► LVDT,  f_p ─► load cell ─► Measurement
//! ```
//!
//! * **Command path**: u\[k\] is held over [t_k, t_{k+1}) and delayed by τ — any τ ≥ 0, not only
//!   multiples of T: the rig keeps a history of commands (a ring buffer sized at construction)
//!   and evaluates the delayed signal at its internal step times; a command step that falls
//!   inside an internal step splits it in two, so the integration stays exact.
//! * **Transfer system** (`[transfer]`, one file each):
//!   1. `first-order`: x_p = a/(s+a) applied to the delayed command — the paper's identified
//!      model (a = 75 1/s, τ = 6 ms); the plate follows kinematically and the specimen does not
//!      act back;
//!   2. the same with a second-order **servo-valve stage** ω_v²/(s² + 2ζ_vω_v s + ω_v²) in
//!      cascade (`servo_valve = { frequency, damping }`);
//!   3. `servo-hydraulic`: a servo-hydraulic actuator with **control-structure interaction**
//!      (below), whose response depends on the specimen;
//!   4. `silva2020`: the RTHS benchmark's servo-hydraulic form with control–structure
//!      interaction (servo-valve a1β0/(s²+β1 s+β2), actuator 1/(s+a3), CSI a2·s, gain; see
//!      [`Silva2020Spec`]), loaded by a linear specimen;
//!   5. `linear`: any linear actuator given as transfer functions or a state space ([`LinearSpec`]),
//!      loaded by a linear specimen: from the command and the specimen's displacement to the
//!      force on the specimen (`output = "force"`, the default), or from the command and the
//!      specimen's force to the actuator's displacement (`output = "displacement"`, with the
//!      properness condition of the loop in the module `linear_displacement`).
//! * **Specimen** (`[specimen]`): plate mass m_p, dashpot c_p, and a linear spring k_p or a
//!   `dss_structure` hysteresis law; the load cell and LVDT sit on the actuator rod, rigidly
//!   connected to the plate, so f_p = m_p ẍ_p + c_p ẋ_p + f_k(x_p), plate inertia included.
//! * **Sensors** (`[sensors]`): offset, seeded Gaussian noise (ChaCha8, one stream per sensor),
//!   clipping to the converter range and quantisation, sampled at the controller rate. Defaults:
//!   16 bits over ±120 mm (3.7 µm) with 5 µm rms noise, 16 bits over ±25 kN (0.76 N) with 2.5 N
//!   rms noise; `noise_std = 0`, `bits = 0` make them ideal ([`RigSpec::with_ideal_sensors`]).
//! * **Command D/A converter** (`[command_converter]`, optional): `range` (m) and `bits`; the
//!   command is saturated at ±range and quantised with the sensors' converter model where it
//!   enters the rig, before the hold, delay and interpolation. A saturated command raises
//!   [`RigStatus::COMMAND_SATURATION`] and is counted ([`VirtualRig::saturated_commands`]): it is
//!   reported, not a stop. Absent: an ideal converter, the command passes unchanged.
//! * **Limits** (`[limits]`, default ±120 mm, ±25 kN): the stroke saturates physically at the end
//!   stops ([`RigStatus::STROKE_LIMIT`]); the force rating is reported
//!   ([`RigStatus::FORCE_LIMIT`]); a clipped sensor raises [`RigStatus::SENSOR_FAULT`]; a fully
//!   open servo-valve [`RigStatus::VALVE_SATURATION`]. Never a panic. A NaN or infinite command
//!   is a [`RigError::NonFiniteCommand`] and leaves the rig unchanged.
//!
//! ## Continuous plate acceleration: the command interpolation
//!
//! The load cell measures the plate's inertia force m_p ẍ_p, so the rig must produce a physical
//! acceleration at every sample. A first-order actuator ẋ = a(u_d − x) driven by the held
//! (staircase) command does not: its velocity jumps by a·Δu at every command step, the
//! acceleration is a train of impulses, and between the jumps it is −a·ẋ_p. Sampled at the
//! command instants, the measured force then contains −m_p·a·ẋ_p ≈ −8.6 kN·s/m·ẋ_p — a
//! **negative damping** 24 times the bearing's c_p = 354.6 N·s/m that wrecks the loop (work per
//! cycle π(c_p − m_p a)ρωX² < 0, with ρ = aT/(e^{aT} − 1) = 0.963 the ratio of the sampled
//! end-of-interval velocity to the interval's mean velocity). Real actuators have continuous
//! acceleration (piston, oil column, valve), but *how* the smoothing is done matters: the
//! staircase ripple repeats at the sample rate, and whatever part of it survives in ẍ_p is
//! sampled at the same phase every sample and aliases to a force proportional to the velocity.
//! Equivalent damping of the sampled inertia force (`scripts/rig_fixtures.py --report`, paper's
//! rig, total delay 6 ms kept):
//!
//! | realisation of a/(s+a)·e^{−sτ} | artefact (N·s/m) |
//! |---|---|
//! | held command, bare a/(s+a) | −8255 |
//! | critically damped smoother ω_s²/(s+ω_s)², ω_s = 2000 rad/s, delay reduced by 2/ω_s | −2353 |
//! | the same, ω_s = 4000 rad/s | +1186 |
//! | the same, ω_s = 10 000 rad/s | +14 575 |
//! | **quadratic B-spline interpolation (default)** | +0.007 at 0.5 Hz |
//!
//! The construction used here smooths the delayed staircase with **moving averages of width T**
//! before the transfer system: w = B(s)^p e^{−sτ′} u_zoh, B(s) = (1 − e^{−sT})/(sT), p = 2 by
//! default (`interpolation = "quadratic"`: w is the uniform quadratic B-spline through the
//! commands, C¹, so ẍ_p = a(ẇ − ẋ_p) is continuous), p = 1 for `linear` (continuous velocity,
//! bounded acceleration jumps), p = 0 for `hold` (the artefact above, kept to demonstrate it).
//! Why it works and what it costs:
//!
//! * B(s) vanishes at every multiple of the sample rate, exactly where the staircase's images
//!   are: the ripple that would alias onto the velocity is cancelled, not merely attenuated. The
//!   physical picture is an inner-loop controller that interpolates its outer-loop command, as
//!   commercial controllers do.
//! * A moving average is exactly linear-phase with delay T/2, so the interpolator's delay
//!   (T for `quadratic`) is subtracted from τ: the command path keeps the pure delay τ exactly
//!   (τ ≥ T is required, validated). Its gain is sinc^p(ωT/2): −0.13 % at 20 Hz, −0.8 % at
//!   50 Hz for p = 2.
//! * What remains: the sampled acceleration lags the sampled displacement by aT²/12 = 6.25 µs,
//!   an apparent extra damping m_p ω² a T²/12 — +1.0 N·s/m at the specimen's 5.9 Hz (0.3 % of
//!   c_p), +2.8 N·s/m at 10 Hz. The tests check the energy balance W = π c_p ω X² per cycle to
//!   0.5 %, and recover m_p, c_p and k_p from the measured force.
//!
//! The sampled response u\[k\] → x_p\[k\] is the zero-order-hold discretisation of
//! a/(s+a)·e^{−sτ}·sinc²(ωT/2); against the ZOH discretisation of the ideal a/(s+a)·e^{−sτ}
//! (python-control fixtures) its error is −6.6·10⁻⁶ / +0.002° at 1 Hz, −1.6·10⁻⁴ / +0.011° at
//! 5 Hz, −6.6·10⁻⁴ / +0.023° at 10 Hz, −2.6·10⁻³ / +0.045° at 20 Hz and −1.6 % / +0.11° at
//! 50 Hz (magnitude / phase). Fitting the ideal model to it over 0.5–20 Hz gives a = 74.85 1/s,
//! τ = 5.982 ms (over 0.5–50 Hz: 74.65 1/s, 5.981 ms). From white-noise data (≤ 100 Hz) through
//! the noisy sensors, least squares on x\[k+1\] = φ x\[k\] + Σ_{j<4} b_j u\[k−d−j\] — the rig's exact
//! sampled structure — gives a = 75.003 1/s and τ = 6.000 ms (test
//! `white_noise_identification_recovers_a_and_tau`); the two-tap structure of a bare
//! held a/(s+a), fitted by equation error over the full band, is biased (a ≈ 71 1/s) by the
//! interpolator's departure above 50 Hz: band-limit such fits or give them enough taps.
//!
//! Note the convention: τ is the delay of the continuous command path *after* the hold. An
//! identification that fits a continuous a/(s+a)e^{−sτ} directly to u\[k\] → x_p\[k\] without
//! modelling the hold finds τ + T/2.
//!
//! ## Integration
//!
//! Each sample is integrated on `substeps` internal steps (default 10), split further at a command
//! knot when τ is not a multiple of T/substeps. On every piece the interpolated command is one
//! polynomial, so linear parts use **exact discretisation** with precomputed matrix exponentials
//! (nalgebra; Van Loan's block matrix for the polynomial input): the sampled response of a
//! linear rig does not depend on the number of sub-steps. The servo-hydraulic model with the
//! orifice law or a hysteretic specimen is integrated with classical RK4 on each piece, the
//! hysteresis evaluated as trial states inside the stages and committed once per piece. With a
//! hysteretic specimen on the first-order transfer system the motion stays exact and the law is
//! committed once per piece along it. End stops clamp the displacement (and the outward
//! velocity) at the end of a piece.
//!
//! Cost of one `step` (criterion, `cargo bench -p dss-rig --bench step`, 2-core development
//! machine): ≈ 85 ns for the paper's rig with 10 sub-steps and noisy sensors (≈ 60 ns with ideal
//! sensors), ≈ 160 ns with the trilinear specimen, ≈ 110 ns with the servo-valve stage, ≈ 290 ns
//! for the exact servo-hydraulic model, 0.7–0.9 µs with RK4. No allocation, no lock, fixed cost
//! per sample.
//!
//! ## Servo-hydraulic model with control-structure interaction
//!
//! State [x_v, ẋ_v, p_L, x_p, ẋ_p] (spool opening, its rate, load pressure, piston):
//!
//! ```text
//! inner loop     i    = K_p (w − x_p)                                   (spool command, fraction of full opening)
//! servo-valve    ẍ_v  = ω_v² (sat(i) − x_v) − 2 ζ_v ω_v ẋ_v
//! valve flow     Q    = K_q x_v − K_ce p_L                              ("linearised")
//!                Q    = K_q x_v √(1 − sgn(x_v) p_L/p_s) − K_ce p_L       ("orifice", |i| ≤ 1)
//! oil column     ṗ_L  = (4 β_e/V_t) (Q − A ẋ_p)
//! piston + plate (m_a + m_p) ẍ_p = A p_L − (c_a + c_p) ẋ_p − f_k(x_p)
//! load cell      f_p  = A p_L − m_a ẍ_p − c_a ẋ_p = m_p ẍ_p + c_p ẋ_p + f_k(x_p)
//! ```
//!
//! The piston velocity feeds back into the flow balance and the specimen loads the oil column,
//! so the actuator's response depends on the specimen (Dyke et al. 1995; the RTHS benchmark plant
//! of Silva et al. 2020 is of this family). Static gain: x_p/w = 1/(1 + K_ce k_p/(A K_p K_q)).
//! The parameter set [`ServoHydraulicSpec::enokida2016`] (a ±25 kN, 21 MPa actuator with a
//! 150 Hz valve, documented there) gives, loaded by the paper's specimen, a response fitted over
//! 0.2–20 Hz by a/(s+a)·e^{−sθ} with a = 75.0 1/s and θ = 2.64 ms (fit residual 4 % / 1.1°;
//! [`RigSpec::enokida2016_servo_hydraulic`] therefore uses τ = 6 − 2.64 ms). What the specimen
//! does to it:
//!
//! | specimen stiffness | fitted a (1/s) | θ (ms) | static gain | −3 dB bandwidth |
//! |---|---|---|---|---|
//! | 0.1 k_p | 74.2 | 2.65 | 0.998 | 11.7 Hz |
//! | k_p = 158.4 kN/m | 75.0 | 2.64 | 0.982 | 11.8 Hz |
//! | 10 k_p | 82.3 | 2.57 | 0.843 | 13.1 Hz |
//!
//! (python-control, `scripts/rig_fixtures.py --report`; the tests check the rig against them).
//!
//! # Reference
//! R. Enokida, D. Stoten, K. Kajiwara (2016), "Application of the nonlinear substructuring
//! control method to nonlinear 2-degree-of-freedom systems", J. Phys.: Conf. Ser. 744, 012039
//! (the rig: §2.2). S. J. Dyke, B. F. Spencer Jr., P. Quast, M. K. Sain (1995), "Role of
//! control-structure interaction in protective system design", J. Eng. Mech. 121(2), 322–338.
//! C. E. Silva, D. Gomez, A. Maghareh, S. J. Dyke, B. F. Spencer Jr. (2020), "Benchmark control
//! problem for real-time hybrid simulation", Mech. Syst. Signal Process. 135, 106381.
//! H. E. Merritt (1967), *Hydraulic Control Systems*, Wiley. C. Van Loan (1978), "Computing
//! integrals involving the matrix exponential", IEEE Trans. Autom. Control 23(3), 395–404.

mod command;
mod discretise;
mod error;
mod first_order;
mod linear;
mod linear_displacement;
mod linear_plant;
mod rig;
mod sensors;
mod servo_hydraulic;
mod servo_valve;
mod silva2020;
mod spec;
mod specimen;
mod status;
mod virtual_rig;

pub use error::RigError;
pub use linear::{LinearOutput, LinearSpec};
pub use rig::{Measurement, Rig, RigTruth};
pub use silva2020::Silva2020Spec;
pub use spec::{
    CommandConverterSpec, FirstOrderSpec, FlowModel, Interpolation, LimitsSpec, RigSpec,
    SensorSpec, SensorsSpec, ServoHydraulicSpec, ServoValveSpec, SpecimenSpec, TransferSpec,
};
pub use status::RigStatus;
pub use virtual_rig::VirtualRig;
