//! [`RigSpec`]: the serde description of a virtual rig, its validation and the paper's rig.
//!
//! A complete specification in TOML (the paper's rig, [`RigSpec::enokida2016`]):
//!
//! ```toml
//! sample_time = 0.001        # controller sample time T (s)
//! substeps = 10              # internal integration steps per sample
//! delay = 0.006              # pure time delay τ of the command path (s)
//! interpolation = "quadratic" # command interpolation: "quadratic" (default), "linear", "hold"
//! seed = 2016                # sensor-noise seed
//!
//! [transfer]
//! model = "first-order"      # a/(s+a) applied to the delayed command
//! a = 75.0                   # 1/s
//!
//! [specimen]
//! mass = 114.3               # m_p (kg)
//! damping = 354.6            # c_p (N·s/m)
//! stiffness = 158.4e3        # k_p (N/m)
//!
//! [limits]
//! stroke = 0.12              # ± (m)
//! force = 25e3               # ± (N)
//!
//! [sensors.lvdt]
//! range = 0.12               # ± (m)
//! bits = 16
//! noise_std = 5e-6           # (m)
//! offset = 0.0               # (m)
//!
//! [sensors.load_cell]
//! range = 25e3               # ± (N)
//! bits = 16
//! noise_std = 2.5            # (N)
//! offset = 0.0               # (N)
//! ```
//!
//! An optional D/A converter of the command (absent: ideal, the command passes unchanged): the
//! command u is saturated at ±range and quantised where it enters the rig, and a saturated
//! sample raises `COMMAND_SATURATION` (counted and reported, not a stop):
//!
//! ```text
//! [command_converter]
//! range = 0.038              # ± (m)
//! bits = 18                  # 0 (no quantisation) or 2..=32
//! ```
//!
//! `substeps`, `interpolation`, `seed`, `[limits]` and `[sensors]` may be left out (the values
//! above are the defaults), and so may any key of a sensor table: a partial table such as
//! `[sensors.lvdt] range = 0.2` takes that sensor's defaults for the rest. Ideal sensors (no
//! noise, no quantisation): `noise_std = 0.0` and `bits = 0` in both sensor tables.
//!
//! The sensors' ranges must cover the limits: `sensors.lvdt.range ≥ limits.stroke +
//! |sensors.lvdt.offset|` and `sensors.load_cell.range ≥ limits.force + |sensors.load_cell.offset|`,
//! or a reading would clip before the rig reaches its limit and the controller would run on the
//! clipped value. A description that does not is refused, naming the keys, unless
//! `sensors.allow_clipping = true`; either way a clipped reading (`SENSOR_FAULT`) stops a test.
//!
//! A second-order servo-valve stage in cascade with the first-order actuator:
//!
//! ```toml
//! [transfer]
//! model = "first-order"
//! a = 75.0
//! servo_valve = { frequency = 150.0, damping = 0.7 }   # Hz, ratio
//! ```
//!
//! The servo-hydraulic model with control-structure interaction
//! ([`RigSpec::enokida2016_servo_hydraulic`] gives the documented parameter set):
//!
//! ```toml
//! [transfer]
//! model = "servo-hydraulic"
//! gain = 71.67                # K_p, inner-loop proportional gain (1/m)
//! valve = { frequency = 150.0, damping = 0.7 }
//! flow_gain = 1.0e-3          # K_q, flow at full opening (m³/s)
//! leakage = 1.0e-11           # K_ce, flow-pressure coefficient + leakage (m³/(s·Pa))
//! piston_area = 1.19e-3       # A (m²)
//! oil_volume = 3.2e-4         # V_t, both chambers and hoses (m³)
//! bulk_modulus = 1.4e9        # β_e (Pa)
//! piston_mass = 10.0          # m_a (kg)
//! piston_damping = 0.0        # c_a (N·s/m)
//! supply_pressure = 21e6      # p_s (Pa)
//! flow = "linearised"         # or "orifice"
//! ```
//!
//! A hysteretic specimen replaces `stiffness` by a `hysteresis` law (a
//! `dss_structure::HysteresisSpec`, tagged by `model`):
//!
//! ```toml
//! [specimen]
//! mass = 114.3
//! damping = 354.6
//! hysteresis = { model = "trilinear", k0 = 158.4e3, d1 = 0.015, d2 = 0.030, k2_ratio = 0.5, k3_ratio = 0.1 }
//! ```

use crate::RigError;
use dss_structure::{HysteresisSpec, StructureError};
use serde::{Deserialize, Serialize};

/// Description of a [`VirtualRig`](crate::VirtualRig). All quantities in SI units.
/// Unknown keys are rejected.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigSpec {
    /// Controller sample time T (s): the rig is stepped once per T. May be left out where an
    /// enclosing description supplies it (a `dss` test description's top-level `sample_time`);
    /// left out and not supplied, it is NaN and [`RigSpec::validate`] rejects it.
    #[serde(default = "unset_sample_time")]
    pub sample_time: f64,
    /// Number of internal integration steps per sample (1…1000; default 10).
    #[serde(default = "default_substeps")]
    pub substeps: usize,
    /// Pure time delay τ of the command path (s), any value ≥ the interpolator's own delay
    /// (T for `quadratic`, T/2 for `linear`, 0 for `hold`). Not limited to multiples of T.
    pub delay: f64,
    /// How the delayed, zero-order-held command is interpolated before it drives the transfer
    /// system (default `quadratic`; see the crate documentation).
    #[serde(default)]
    pub interpolation: Interpolation,
    /// The transfer system (actuator with its inner loop).
    pub transfer: TransferSpec,
    /// The physical substructure (specimen).
    pub specimen: SpecimenSpec,
    /// Stroke and force limits (default: the paper's ±120 mm, ±25 kN).
    #[serde(default)]
    pub limits: LimitsSpec,
    /// LVDT and load cell (default: 16-bit, small noise; see [`SensorsSpec`]).
    #[serde(default)]
    pub sensors: SensorsSpec,
    /// The D/A converter of the command (`[rig.command_converter]`): u is saturated at ±range
    /// and quantised where it enters the rig, before the hold, delay and interpolation. Absent
    /// (the default): an ideal converter, the command passes unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command_converter: Option<CommandConverterSpec>,
    /// Seed of the sensor noise (ChaCha8 streams); the same seed gives the same noise.
    #[serde(default = "default_seed")]
    pub seed: u64,
}

/// Interpolation of the delayed, zero-order-held command before the transfer system.
///
/// The interpolators are moving averages of width T (one or two in cascade) of the held command:
/// exactly linear phase, so their delay is subtracted from τ and the command path keeps the pure
/// delay τ; their magnitude is sinc(ωT/2) (`linear`) or sinc²(ωT/2) (`quadratic`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// No interpolation: the staircase command drives the transfer system. With a first-order
    /// transfer system the plate velocity jumps at every step and the sampled inertia force
    /// contains −m_p·a·ẋ_p (a negative damping); kept to demonstrate that artefact.
    Hold,
    /// Linear interpolation between successive commands (one moving average of width T; own
    /// delay T/2): continuous velocity, acceleration with bounded jumps.
    Linear,
    /// Uniform quadratic B-spline through the commands (two moving averages of width T; own
    /// delay T): continuous velocity and acceleration. The default.
    #[default]
    Quadratic,
}

impl Interpolation {
    /// The interpolator's own (exact, linear-phase) delay, subtracted from τ (s).
    pub fn delay(self, sample_time: f64) -> f64 {
        match self {
            Interpolation::Hold => 0.0,
            Interpolation::Linear => 0.5 * sample_time,
            Interpolation::Quadratic => sample_time,
        }
    }

    /// Jet weights (rows: w, ẇ, ẅ; columns: u\[i−2\], u\[i−1\], u\[i\]) of the interpolated
    /// command at position θ ∈ [0, 1] of a knot interval of length `t`:
    ///
    /// - hold: w = u\[i\];
    /// - linear: w = (1 − θ) u\[i−1\] + θ u\[i\], ẇ = (u\[i\] − u\[i−1\])/T;
    /// - quadratic: w = (1 − θ)²/2 u\[i−2\] + (1/2 + θ − θ²) u\[i−1\] + θ²/2 u\[i\],
    ///   ẇ = (−(1 − θ) u\[i−2\] + (1 − 2θ) u\[i−1\] + θ u\[i\])/T, ẅ = (u\[i−2\] − 2u\[i−1\] + u\[i\])/T².
    pub fn jet_weights(self, t: f64, theta: f64) -> [[f64; 3]; 3] {
        match self {
            Interpolation::Hold => [[0.0, 0.0, 1.0], [0.0; 3], [0.0; 3]],
            Interpolation::Linear => [
                [0.0, 1.0 - theta, theta],
                [0.0, -1.0 / t, 1.0 / t],
                [0.0; 3],
            ],
            Interpolation::Quadratic => {
                let om = 1.0 - theta;
                [
                    [
                        0.5 * om * om,
                        0.5 + theta - theta * theta,
                        0.5 * theta * theta,
                    ],
                    [-om / t, (1.0 - 2.0 * theta) / t, theta / t],
                    [1.0 / (t * t), -2.0 / (t * t), 1.0 / (t * t)],
                ]
            }
        }
    }

    /// Degree of the interpolating polynomial between knots (0, 1 or 2).
    pub fn degree(self) -> usize {
        match self {
            Interpolation::Hold => 0,
            Interpolation::Linear => 1,
            Interpolation::Quadratic => 2,
        }
    }

    /// Name as written in the specification.
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Hold => "hold",
            Interpolation::Linear => "linear",
            Interpolation::Quadratic => "quadratic",
        }
    }
}

/// The transfer system: the inner-loop-controlled actuator between the (delayed, interpolated)
/// command and the plate displacement x_p. Tagged by `model`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case")]
pub enum TransferSpec {
    /// `first-order`: x_p = a/(s+a) · w, optionally followed by a second-order servo-valve stage.
    /// The specimen does not act back on the motion.
    FirstOrder(FirstOrderSpec),
    /// `servo-hydraulic`: servo-valve, oil column, piston and inner displacement loop, loaded by
    /// the specimen (control-structure interaction).
    ServoHydraulic(ServoHydraulicSpec),
    /// `silva2020`: the RTHS benchmark's servo-hydraulic form (servo-valve a1β0/(s²+β1 s+β2),
    /// actuator 1/(s+a3), control–structure interaction a2·s, gain), loaded by the specimen.
    Silva2020(crate::Silva2020Spec),
    /// `linear`: any linear actuator, as transfer functions or a state space, loaded by the
    /// specimen: from the command and the specimen's displacement to the force on the specimen
    /// (`output = "force"`, the default), or from the command and the specimen's force to the
    /// actuator's displacement (`output = "displacement"`).
    Linear(crate::LinearSpec),
}

impl TransferSpec {
    /// The transfer system's continuous linear model for a linear specimen of mass `mass` (kg),
    /// damping `damping` (N·s/m) and stiffness `stiffness` (N/m): `ż = A z + B [w, ẇ, ẅ]ᵀ`,
    /// `y = C z + D [w, ẇ, ẅ]ᵀ`, with `w` the interpolated delayed command (the columns of `B`
    /// for `ẇ` and `ẅ` are zero) and the output rows `[x_p, ẋ_p, ẍ_p, f_actuator, valve]` (zero
    /// rows where the model has no such quantity). The virtual rig integrates exactly this model
    /// (linearised flow for the servo-hydraulic one); analyses linearise the rig with it. The
    /// servo-hydraulic and silva2020 models depend on the specimen (control–structure
    /// interaction).
    ///
    /// # Errors
    /// [`RigError::InvalidSpec`] when the parameters give a non-finite model.
    pub fn state_space(
        &self,
        mass: f64,
        damping: f64,
        stiffness: f64,
    ) -> Result<dss_lti::Ss<dss_lti::Continuous>, RigError> {
        let m = match self {
            TransferSpec::FirstOrder(f) => crate::first_order::model(
                f.a,
                f.servo_valve
                    .as_ref()
                    .map(crate::servo_valve::ServoValve::from),
            ),
            TransferSpec::ServoHydraulic(s) => crate::servo_hydraulic::linear_model(
                &crate::servo_hydraulic::Params::new(s, mass, damping),
                stiffness,
            ),
            TransferSpec::Silva2020(p) => crate::silva2020::model(p, mass, damping, stiffness),
            TransferSpec::Linear(l) => crate::linear::model(l, mass, damping, stiffness),
        }?;
        Ok(m.ss)
    }
}

/// First-order transfer system x_p/w = a/(s+a) (the paper's identified actuator model).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FirstOrderSpec {
    /// Bandwidth a of the first-order model (1/s); the paper identifies 75.
    pub a: f64,
    /// Optional second-order servo-valve stage in cascade.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo_valve: Option<ServoValveSpec>,
}

/// A second-order stage ω_v²/(s² + 2ζ_v ω_v s + ω_v²).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoValveSpec {
    /// Natural frequency f_v = ω_v/2π (Hz).
    pub frequency: f64,
    /// Damping ratio ζ_v (> 0).
    pub damping: f64,
}

/// Flow law of the servo-valve in the servo-hydraulic model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FlowModel {
    /// Q = K_q x_v − K_ce p_L: linear, integrated exactly when the specimen is linear.
    #[default]
    Linearised,
    /// Q = K_q x_v √(1 − sgn(x_v) p_L/p_s) − K_ce p_L with the spool command saturated at full
    /// opening: the turbulent-orifice law of a critically centred four-way valve; the load
    /// pressure cannot exceed the supply pressure. Integrated with RK4.
    Orifice,
}

/// Servo-hydraulic actuator with an inner proportional displacement loop, loaded by the specimen
/// (control-structure interaction). The equations are in the crate documentation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoHydraulicSpec {
    /// Inner-loop proportional gain K_p (1/m): spool opening (fraction of full opening) per metre
    /// of displacement error.
    pub gain: f64,
    /// Servo-valve spool dynamics (second order).
    pub valve: ServoValveSpec,
    /// Flow gain K_q (m³/s): load flow at full spool opening and zero load pressure.
    pub flow_gain: f64,
    /// Total flow-pressure coefficient K_ce = K_c + C_l (m³/(s·Pa)): valve flow-pressure
    /// coefficient plus piston leakage (and any bypass orifice).
    pub leakage: f64,
    /// Piston area A (m²).
    pub piston_area: f64,
    /// Total oil volume V_t of both chambers and hoses (m³).
    pub oil_volume: f64,
    /// Effective bulk modulus β_e of the oil column (Pa).
    pub bulk_modulus: f64,
    /// Moving mass of the actuator on the piston side of the load cell m_a (kg).
    pub piston_mass: f64,
    /// Viscous friction of the piston seals c_a (N·s/m).
    pub piston_damping: f64,
    /// Supply pressure p_s (Pa): sets the force capacity A·p_s and the orifice law.
    pub supply_pressure: f64,
    /// Flow law (default `linearised`).
    #[serde(default)]
    pub flow: FlowModel,
}

/// The physical substructure: plate mass, bearing damping and a restoring force, either a linear
/// spring (`stiffness`) or a hysteresis law (`hysteresis`). Exactly one of the two.
///
/// ```toml
/// [specimen]
/// mass = 114.3
/// damping = 354.6
/// hysteresis = { model = "bilinear", k0 = 158.4e3, dy = 0.02, k2_ratio = 0.3 }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecimenSpec {
    /// Mass m_p moving with the plate, between the load cell and the bearing (kg).
    pub mass: f64,
    /// Viscous damping c_p (N·s/m).
    pub damping: f64,
    /// Linear stiffness k_p (N/m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// A hysteresis law for the restoring force (`dss_structure::HysteresisSpec`, tagged by
    /// `model`: linear, bilinear, trilinear, takeda, bouc-wen).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hysteresis: Option<HysteresisSpec>,
}

impl SpecimenSpec {
    /// The paper's identified specimen: m_p = 114.3 kg, c_p = 354.6 N·s/m, k_p = 158.4 kN/m.
    pub fn enokida2016() -> Self {
        SpecimenSpec {
            mass: 114.3,
            damping: 354.6,
            stiffness: Some(158.4e3),
            hysteresis: None,
        }
    }

    /// A linear specimen.
    pub fn linear(mass: f64, damping: f64, stiffness: f64) -> Self {
        SpecimenSpec {
            mass,
            damping,
            stiffness: Some(stiffness),
            hysteresis: None,
        }
    }

    /// A hysteretic specimen.
    pub fn hysteretic(mass: f64, damping: f64, law: HysteresisSpec) -> Self {
        SpecimenSpec {
            mass,
            damping,
            stiffness: None,
            hysteresis: Some(law),
        }
    }

    /// The restoring-force law as a hysteresis description (a linear spring becomes
    /// `HysteresisSpec::Linear`), e.g. to model the physical substructure numerically.
    /// `None` when the spec gives neither a stiffness nor a law (it does not validate).
    pub fn restoring_law(&self) -> Option<HysteresisSpec> {
        match (&self.stiffness, &self.hysteresis) {
            (Some(k), None) => Some(HysteresisSpec::Linear { k: *k }),
            (None, Some(h)) => Some(h.clone()),
            _ => None,
        }
    }

    /// Initial (small-amplitude) stiffness k_p (N/m): the spring, or the law's initial stiffness.
    pub fn initial_stiffness(&self) -> f64 {
        match (&self.stiffness, &self.hysteresis) {
            (Some(k), _) => *k,
            (None, Some(h)) => h.initial_stiffness(),
            (None, None) => f64::NAN,
        }
    }
}

/// Stroke and force limits of the actuator.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// Stroke limit ± (m): end stops, x_p saturates there and `STROKE_LIMIT` is raised.
    pub stroke: f64,
    /// Force rating ± (N): `FORCE_LIMIT` is raised beyond it.
    pub force: f64,
}

impl Default for LimitsSpec {
    /// The paper's actuator: ±120 mm, ±25 kN.
    fn default() -> Self {
        LimitsSpec {
            stroke: 0.12,
            force: 25e3,
        }
    }
}

/// The two sensors, sampled at the controller rate. Every key may be left out, also inside a
/// sensor's table: the missing ones take that sensor's defaults ([`SensorSpec::default_lvdt`],
/// [`SensorSpec::default_load_cell`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsSpec {
    /// Displacement transducer on the actuator rod (m).
    #[serde(
        default = "SensorSpec::default_lvdt",
        deserialize_with = "partial_lvdt"
    )]
    pub lvdt: SensorSpec,
    /// Load cell on the actuator rod (N).
    #[serde(
        default = "SensorSpec::default_load_cell",
        deserialize_with = "partial_load_cell"
    )]
    pub load_cell: SensorSpec,
    /// Accept sensor ranges that do not cover `limits.stroke` and `limits.force` (default
    /// false: such a description is refused). A clipped reading still stops the test.
    #[serde(default)]
    pub allow_clipping: bool,
}

impl Default for SensorsSpec {
    fn default() -> Self {
        SensorsSpec {
            lvdt: SensorSpec::default_lvdt(),
            load_cell: SensorSpec::default_load_cell(),
            allow_clipping: false,
        }
    }
}

/// A sensor table as written: the keys left out take the sensor's defaults.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PartialSensor {
    range: Option<f64>,
    bits: Option<u32>,
    noise_std: Option<f64>,
    offset: Option<f64>,
}

impl PartialSensor {
    fn over(self, d: SensorSpec) -> SensorSpec {
        SensorSpec {
            range: self.range.unwrap_or(d.range),
            bits: self.bits.unwrap_or(d.bits),
            noise_std: self.noise_std.unwrap_or(d.noise_std),
            offset: self.offset.unwrap_or(d.offset),
        }
    }
}

fn partial_lvdt<'de, D: serde::Deserializer<'de>>(d: D) -> Result<SensorSpec, D::Error> {
    PartialSensor::deserialize(d).map(|p| p.over(SensorSpec::default_lvdt()))
}

fn partial_load_cell<'de, D: serde::Deserializer<'de>>(d: D) -> Result<SensorSpec, D::Error> {
    PartialSensor::deserialize(d).map(|p| p.over(SensorSpec::default_load_cell()))
}

impl SensorsSpec {
    /// Ideal sensors: no noise, no offset, no quantisation; ranges as the defaults (used only to
    /// flag `SENSOR_FAULT`).
    pub fn ideal() -> Self {
        SensorsSpec {
            lvdt: SensorSpec::ideal(0.12),
            load_cell: SensorSpec::ideal(25e3),
            allow_clipping: false,
        }
    }
}

/// The D/A converter of the command: u_applied = quantise(clip(u)), the sensors' converter
/// model without offset and noise. A command beyond ±range is saturated there and the sample
/// raises [`RigStatus::COMMAND_SATURATION`](crate::RigStatus::COMMAND_SATURATION): reported and
/// counted (`command_saturated_fraction` in the summaries), not a stop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandConverterSpec {
    /// Converter range ± (m).
    pub range: f64,
    /// Resolution in bits (2…32), or 0 for no quantisation (saturation only). The quantisation
    /// step is 2·range/2^bits.
    pub bits: u32,
}

impl CommandConverterSpec {
    fn validate(&self, prefix: &str) -> Result<(), RigError> {
        positive(&format!("{prefix}.range"), self.range)?;
        bits(&format!("{prefix}.bits"), self.bits)
    }
}

/// A converter's `bits`: 0 (no quantisation) or 2..=32 (one bit has no mid-tread zero code).
fn bits(key: &str, bits: u32) -> Result<(), RigError> {
    if bits == 1 || bits > 32 {
        return Err(RigError::invalid(
            key,
            format!("must be 0 (no quantisation) or 2..=32 (got {bits})"),
        ));
    }
    Ok(())
}

/// One sensor: reading = quantise(clip(true value + offset + N(0, noise_std²))).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Converter range ± (m or N). Readings beyond it are clipped and raise `SENSOR_FAULT`.
    pub range: f64,
    /// Converter resolution in bits (2…32), or 0 for no quantisation. The quantisation step is
    /// 2·range/2^bits.
    pub bits: u32,
    /// Standard deviation of the additive white Gaussian noise (m or N); 0 turns noise off.
    pub noise_std: f64,
    /// Constant offset added to the true value (m or N).
    pub offset: f64,
}

impl SensorSpec {
    /// Default LVDT: 16 bits over ±120 mm (step 3.66 µm), 5 µm rms noise, no offset. Assumed
    /// typical values for an LVDT with its conditioner (≈ 0.004 % of full scale rms), not from
    /// the paper.
    pub fn default_lvdt() -> Self {
        SensorSpec {
            range: 0.12,
            bits: 16,
            noise_std: 5e-6,
            offset: 0.0,
        }
    }

    /// Default load cell: 16 bits over ±25 kN (step 0.76 N), 2.5 N rms noise (0.01 % of full
    /// scale), no offset. Assumed typical values, not from the paper.
    pub fn default_load_cell() -> Self {
        SensorSpec {
            range: 25e3,
            bits: 16,
            noise_std: 2.5,
            offset: 0.0,
        }
    }

    /// An ideal sensor of the given range: no noise, offset or quantisation.
    pub fn ideal(range: f64) -> Self {
        SensorSpec {
            range,
            bits: 0,
            noise_std: 0.0,
            offset: 0.0,
        }
    }

    /// Quantisation step 2·range/2^bits, or `None` without quantisation.
    pub fn step(&self) -> Option<f64> {
        (self.bits > 0).then(|| 2.0 * self.range / 2f64.powi(self.bits as i32))
    }
}

fn unset_sample_time() -> f64 {
    f64::NAN
}

fn default_substeps() -> usize {
    10
}

fn default_seed() -> u64 {
    2016
}

impl RigSpec {
    /// The rig of Enokida, Stoten & Kajiwara (2016), section 2.2:
    ///
    /// | value | origin |
    /// |---|---|
    /// | T = 1 ms | "operating with a sampling interval of 1.0 ms" (dSPACE 1104) |
    /// | τ = 6 ms | identified pure time delay of the transfer system |
    /// | a = 75 1/s | identified first-order transfer system a/(s+a) |
    /// | m_p = 114.3 kg | identified (the plate alone weighs 115 kg) |
    /// | c_p = 354.6 N·s/m | identified |
    /// | k_p = 158.4 kN/m | identified (ω_p = 5.91·2π rad/s, ζ_p = 0.0415) |
    /// | ±120 mm, ±25 kN | the servo-hydraulic actuator's stroke and force rating |
    ///
    /// Not from the paper: 10 sub-steps, the `quadratic` command interpolation, and the sensor
    /// defaults ([`SensorSpec::default_lvdt`], [`SensorSpec::default_load_cell`]).
    ///
    /// # Reference
    /// R. Enokida, D. Stoten, K. Kajiwara (2016), "Application of the nonlinear substructuring
    /// control method to nonlinear 2-degree-of-freedom systems", J. Phys.: Conf. Ser. 744, 012039.
    pub fn enokida2016() -> Self {
        RigSpec {
            sample_time: 1e-3,
            substeps: default_substeps(),
            delay: 6e-3,
            interpolation: Interpolation::Quadratic,
            transfer: TransferSpec::FirstOrder(FirstOrderSpec {
                a: 75.0,
                servo_valve: None,
            }),
            specimen: SpecimenSpec::enokida2016(),
            limits: LimitsSpec::default(),
            sensors: SensorsSpec::default(),
            command_converter: None,
            seed: default_seed(),
        }
    }

    /// The paper's rig with the servo-hydraulic (control-structure interaction) transfer system
    /// of [`ServoHydraulicSpec::enokida2016`] in place of a/(s+a), and the pure delay reduced by
    /// that model's own equivalent delay so that the total stays ≈ 6 ms.
    pub fn enokida2016_servo_hydraulic() -> Self {
        RigSpec {
            delay: 6e-3 - ServoHydraulicSpec::ENOKIDA2016_EQUIVALENT_DELAY,
            transfer: TransferSpec::ServoHydraulic(ServoHydraulicSpec::enokida2016()),
            ..RigSpec::enokida2016()
        }
    }

    /// The same rig with ideal sensors (no noise, offset or quantisation).
    pub fn with_ideal_sensors(mut self) -> Self {
        self.sensors = SensorsSpec::ideal();
        self
    }

    /// Parses a TOML document (the keys of this struct at top level) and validates it.
    ///
    /// # Errors
    /// [`RigError::Parse`] for syntax errors, unknown keys or wrong types;
    /// [`RigError::InvalidSpec`] for non-physical values.
    pub fn from_toml_str(text: &str) -> Result<Self, RigError> {
        let spec: RigSpec = toml::from_str(text).map_err(|e| RigError::Parse(e.to_string()))?;
        spec.validate()?;
        Ok(spec)
    }

    /// Serialises the specification to TOML.
    ///
    /// # Errors
    /// [`RigError::Parse`] if a value cannot be represented in TOML.
    pub fn to_toml_string(&self) -> Result<String, RigError> {
        toml::to_string(self).map_err(|e| RigError::Parse(e.to_string()))
    }

    /// Checks that every value is physical and supported. Keys in the errors are prefixed with
    /// `rig.` (the table of the test description that holds this specification).
    ///
    /// # Errors
    /// The first [`RigError::InvalidSpec`] found, naming its key.
    pub fn validate(&self) -> Result<(), RigError> {
        positive("rig.sample_time", self.sample_time)?;
        dss_check::int_in_range("rig.substeps", self.substeps, 1, 1000)?;
        finite("rig.delay", self.delay)?;
        let own = self.interpolation.delay(self.sample_time);
        if self.delay < own - 1e-12 * self.sample_time {
            return Err(RigError::invalid(
                "rig.delay",
                format!(
                    "must be ≥ {own} s, the own delay of interpolation \"{}\" which is part of \
                     the command path's pure delay (got {}); choose interpolation \"linear\" \
                     (own delay T/2) or \"hold\" (0) for shorter delays",
                    self.interpolation.name(),
                    self.delay
                ),
            ));
        }
        if self.delay > 10.0 {
            return Err(RigError::invalid(
                "rig.delay",
                format!("must be ≤ 10 s (got {})", self.delay),
            ));
        }
        if self.delay / self.sample_time > 1e6 {
            return Err(RigError::invalid(
                "rig.delay",
                format!(
                    "must be ≤ 10⁶ samples (got {} s at T = {} s)",
                    self.delay, self.sample_time
                ),
            ));
        }
        match &self.transfer {
            TransferSpec::FirstOrder(f) => f.validate("rig.transfer")?,
            TransferSpec::ServoHydraulic(s) => s.validate("rig.transfer")?,
            TransferSpec::Silva2020(p) => {
                p.validate("rig.transfer")?;
                if self.specimen.stiffness.is_none() {
                    return Err(RigError::invalid(
                        "rig.specimen.hysteresis",
                        "the transfer model \"silva2020\" is linear: give the specimen a linear \
                         `stiffness` (k_e), not a hysteresis law",
                    ));
                }
            }
            TransferSpec::Linear(l) => {
                l.actuator("rig.transfer")?;
                if self.specimen.stiffness.is_none() {
                    return Err(RigError::invalid(
                        "rig.specimen.hysteresis",
                        "the transfer model \"linear\" is linear: give the specimen a linear \
                         `stiffness`, not a hysteresis law",
                    ));
                }
            }
        }
        self.specimen.validate("rig.specimen")?;
        positive("rig.limits.stroke", self.limits.stroke)?;
        positive("rig.limits.force", self.limits.force)?;
        self.sensors.lvdt.validate("rig.sensors.lvdt")?;
        self.sensors.load_cell.validate("rig.sensors.load_cell")?;
        if let Some(c) = &self.command_converter {
            c.validate("rig.command_converter")?;
        }
        self.check_sensor_ranges()
    }

    /// The sensors' ranges cover the limits (with their offsets), unless
    /// `sensors.allow_clipping`.
    fn check_sensor_ranges(&self) -> Result<(), RigError> {
        if self.sensors.allow_clipping {
            return Ok(());
        }
        let cases = [
            (
                "lvdt",
                "LVDT",
                &self.sensors.lvdt,
                "rig.limits.stroke",
                self.limits.stroke,
                "m",
                "the end stop",
            ),
            (
                "load_cell",
                "load cell",
                &self.sensors.load_cell,
                "rig.limits.force",
                self.limits.force,
                "N",
                "the force rating",
            ),
        ];
        for (key, name, sensor, limit_key, limit, unit, what) in cases {
            let needed = limit + sensor.offset.abs();
            if sensor.range < needed {
                return Err(RigError::invalid(
                    format!("rig.sensors.{key}.range"),
                    format!(
                        "±{} {unit} does not cover {limit_key} = ±{limit} {unit}{}: the {name} \
                         would clip before {what} and the controller would run on a clipped \
                         reading; give rig.sensors.{key}.range ≥ {needed} {unit}, or set \
                         rig.sensors.allow_clipping = true (a clipped reading then stops the \
                         test as a sensor fault)",
                        sensor.range,
                        if sensor.offset != 0.0 {
                            format!(" with the offset {} {unit}", sensor.offset)
                        } else {
                            String::new()
                        }
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl FirstOrderSpec {
    fn validate(&self, prefix: &str) -> Result<(), RigError> {
        positive(&format!("{prefix}.a"), self.a)?;
        if let Some(v) = &self.servo_valve {
            v.validate(&format!("{prefix}.servo_valve"))?;
        }
        Ok(())
    }
}

impl ServoValveSpec {
    fn validate(&self, prefix: &str) -> Result<(), RigError> {
        positive(&format!("{prefix}.frequency"), self.frequency)?;
        positive(&format!("{prefix}.damping"), self.damping)?;
        Ok(())
    }

    /// Natural circular frequency ω_v = 2π f_v (rad/s).
    pub fn omega(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.frequency
    }
}

impl ServoHydraulicSpec {
    /// Equivalent pure delay (s) of [`ServoHydraulicSpec::enokida2016`] loaded by the paper's
    /// specimen, from the fit of a/(s+a)·e^{−sθ} to its response over 0.2–20 Hz
    /// (`scripts/rig_fixtures.py`).
    pub const ENOKIDA2016_EQUIVALENT_DELAY: f64 = 2.64e-3;

    /// A servo-hydraulic parameter set whose response, loaded by the paper's specimen, is close
    /// to a/(s+a) with a ≈ 75 1/s (fitted values in the crate documentation):
    ///
    /// | parameter | value | why |
    /// |---|---|---|
    /// | A | 1.19·10⁻³ m² | 25 kN at 21 MPa: the paper's ±25 kN actuator |
    /// | p_s | 21 MPa | usual supply pressure (3000 psi) |
    /// | V_t | 3.2·10⁻⁴ m³ | swept volume of a ±120 mm stroke (2.86·10⁻⁴ m³) + hoses and manifold |
    /// | β_e | 1.4 GPa | effective bulk modulus of mineral oil with steel lines |
    /// | m_a | 10 kg | piston, rod, load cell and swivel |
    /// | c_a | 0 | seal friction neglected |
    /// | K_q | 1.0·10⁻³ m³/s | 60 L/min valve: 0.84 m/s maximum piston velocity |
    /// | K_ce | 1.0·10⁻¹¹ m³/(s·Pa) | flow-pressure coefficient with a small bypass: damps the oil column |
    /// | f_v, ζ_v | 150 Hz, 0.7 | a high-response two-stage servo-valve |
    /// | K_p | 71.67 1/m | tuned so that the fitted a is 75 1/s with the paper's specimen |
    pub fn enokida2016() -> Self {
        ServoHydraulicSpec {
            gain: 71.67,
            valve: ServoValveSpec {
                frequency: 150.0,
                damping: 0.7,
            },
            flow_gain: 1.0e-3,
            leakage: 1.0e-11,
            piston_area: 1.19e-3,
            oil_volume: 3.2e-4,
            bulk_modulus: 1.4e9,
            piston_mass: 10.0,
            piston_damping: 0.0,
            supply_pressure: 21e6,
            flow: FlowModel::Linearised,
        }
    }

    fn validate(&self, prefix: &str) -> Result<(), RigError> {
        positive(&format!("{prefix}.gain"), self.gain)?;
        self.valve.validate(&format!("{prefix}.valve"))?;
        positive(&format!("{prefix}.flow_gain"), self.flow_gain)?;
        non_negative(&format!("{prefix}.leakage"), self.leakage)?;
        positive(&format!("{prefix}.piston_area"), self.piston_area)?;
        positive(&format!("{prefix}.oil_volume"), self.oil_volume)?;
        positive(&format!("{prefix}.bulk_modulus"), self.bulk_modulus)?;
        non_negative(&format!("{prefix}.piston_mass"), self.piston_mass)?;
        non_negative(&format!("{prefix}.piston_damping"), self.piston_damping)?;
        positive(&format!("{prefix}.supply_pressure"), self.supply_pressure)?;
        Ok(())
    }
}

impl SpecimenSpec {
    fn validate(&self, prefix: &str) -> Result<(), RigError> {
        positive(&format!("{prefix}.mass"), self.mass)?;
        non_negative(&format!("{prefix}.damping"), self.damping)?;
        match (&self.stiffness, &self.hysteresis) {
            (Some(k), None) => non_negative(&format!("{prefix}.stiffness"), *k),
            (None, Some(h)) => h
                .validate()
                .map_err(|e| structure_error(&format!("{prefix}.hysteresis"), e)),
            (Some(_), Some(_)) => Err(RigError::invalid(
                format!("{prefix}.hysteresis"),
                "give either a linear `stiffness` or a `hysteresis` law, not both",
            )),
            (None, None) => Err(RigError::invalid(
                format!("{prefix}.stiffness"),
                "missing: give a linear `stiffness` (N/m) or a `hysteresis` law",
            )),
        }
    }
}

impl SensorSpec {
    fn validate(&self, prefix: &str) -> Result<(), RigError> {
        positive(&format!("{prefix}.range"), self.range)?;
        bits(&format!("{prefix}.bits"), self.bits)?;
        non_negative(&format!("{prefix}.noise_std"), self.noise_std)?;
        finite(&format!("{prefix}.offset"), self.offset)?;
        Ok(())
    }
}

/// A hysteresis-law error, with its field under `prefix`.
pub(crate) fn structure_error(prefix: &str, e: StructureError) -> RigError {
    match e {
        StructureError::InvalidField { field, reason } => {
            RigError::invalid(format!("{prefix}.{field}"), reason)
        }
        other => RigError::invalid(prefix, other.to_string()),
    }
}

fn finite(key: &str, v: f64) -> Result<(), RigError> {
    dss_check::finite(key, v)?;
    Ok(())
}

fn positive(key: &str, v: f64) -> Result<(), RigError> {
    dss_check::positive(key, v)?;
    Ok(())
}

fn non_negative(key: &str, v: f64) -> Result<(), RigError> {
    dss_check::non_negative(key, v)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The TOML examples of this module's documentation, read from the source: the first is the
    /// paper's rig, the others are tables that replace the paper rig's tables.
    #[test]
    fn documented_toml_examples_parse() {
        let src = include_str!("spec.rs");
        let mut blocks = vec![];
        let mut current: Option<String> = None;
        for line in src.lines() {
            let Some(body) = line.strip_prefix("//!") else {
                continue;
            };
            let body = body.strip_prefix(' ').unwrap_or(body);
            match (&mut current, body.trim()) {
                (None, "```toml") => current = Some(String::new()),
                (Some(_), "```") => blocks.push(current.take().unwrap_or_default()),
                (Some(text), _) => {
                    text.push_str(body);
                    text.push('\n');
                }
                _ => {}
            }
        }
        assert_eq!(blocks.len(), 4, "{blocks:?}");
        assert_eq!(
            RigSpec::from_toml_str(&blocks[0]).unwrap(),
            RigSpec::enokida2016()
        );
        let base: toml::Table = toml::from_str(&blocks[0]).unwrap();
        let mut specs = vec![];
        for b in &blocks[1..] {
            let part: toml::Table = toml::from_str(b).unwrap();
            let mut t = base.clone();
            for (k, v) in part {
                t.insert(k, v);
            }
            let spec: RigSpec = t.try_into().unwrap();
            spec.validate().unwrap();
            specs.push(spec);
        }
        let TransferSpec::FirstOrder(f) = &specs[0].transfer else {
            panic!("first-order with servo-valve");
        };
        assert_eq!(f.servo_valve.map(|v| v.frequency), Some(150.0));
        assert_eq!(
            specs[1].transfer,
            RigSpec::enokida2016_servo_hydraulic().transfer
        );
        assert_eq!(
            specs[2].specimen.hysteresis,
            Some(HysteresisSpec::enokida2016())
        );
    }

    /// The paper's rig with `extra` TOML appended.
    fn paper_with(extra: &str) -> Result<RigSpec, RigError> {
        let text = format!(
            "sample_time = 0.001\ndelay = 0.006\n{extra}\n[transfer]\nmodel = \"first-order\"\na = 75.0\n\
             [specimen]\nmass = 114.3\ndamping = 354.6\nstiffness = 158.4e3\n"
        );
        RigSpec::from_toml_str(&text)
    }

    #[test]
    fn partial_sensor_tables_take_each_sensors_defaults() {
        let spec = paper_with(
            "limits = { stroke = 0.2, force = 25e3 }\n\
             sensors = { lvdt = { range = 0.25 }, load_cell = { noise_std = 0.0 } }",
        )
        .unwrap();
        let lvdt = SensorSpec::default_lvdt();
        let cell = SensorSpec::default_load_cell();
        assert_eq!(
            spec.sensors.lvdt,
            SensorSpec {
                range: 0.25,
                ..lvdt
            }
        );
        assert_eq!(
            spec.sensors.load_cell,
            SensorSpec {
                noise_std: 0.0,
                ..cell
            }
        );
        assert!(!spec.sensors.allow_clipping);
        // An empty table, or none, is the defaults.
        let spec = paper_with("sensors = { lvdt = {} }").unwrap();
        assert_eq!(spec.sensors, SensorsSpec::default());
        // Unknown keys are still refused.
        let e = paper_with("sensors = { lvdt = { rnage = 0.2 } }").unwrap_err();
        assert!(e.to_string().contains("rnage"), "{e}");
    }

    #[test]
    fn sensor_ranges_must_cover_the_limits_unless_clipping_is_allowed() {
        let e = paper_with("limits = { stroke = 0.2, force = 25e3 }").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("rig.sensors.lvdt.range")
                && msg.contains("rig.limits.stroke")
                && msg.contains("allow_clipping"),
            "{msg}"
        );
        let e = paper_with("limits = { stroke = 0.12, force = 30e3 }").unwrap_err();
        assert!(
            e.to_string().contains("rig.sensors.load_cell.range")
                && e.to_string().contains("rig.limits.force"),
            "{e}"
        );
        // The offset counts: 0.12 m of range with 2 mm of offset clips before a 0.12 m stroke.
        let e = paper_with("sensors = { lvdt = { offset = 0.002 } }").unwrap_err();
        assert!(e.to_string().contains("offset"), "{e}");
        paper_with("sensors = { lvdt = { offset = 0.002, range = 0.125 } }").unwrap();
        // Allowed explicitly.
        let spec = paper_with(
            "limits = { stroke = 0.2, force = 25e3 }\nsensors = { allow_clipping = true }",
        )
        .unwrap();
        assert!(spec.sensors.allow_clipping);
        assert_eq!(spec.sensors.lvdt.range, 0.12);
    }
}
