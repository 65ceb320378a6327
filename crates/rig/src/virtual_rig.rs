//! [`VirtualRig`]: the simulated lab hardware behind the [`Rig`] seam.

use crate::command::{CommandPath, apply};
use crate::linear_plant::{Kinematics, LinearModel, LinearPlant};
use crate::sensors::{Converter, Sensor};
use crate::servo_hydraulic::{NonlinearCsi, Params};
use crate::servo_valve::ServoValve;
use crate::specimen::Specimen;
use crate::{
    FlowModel, Interpolation, Measurement, Rig, RigError, RigSpec, RigStatus, RigTruth,
    TransferSpec, first_order, servo_hydraulic,
};
use num_complex::Complex64;

/// The transfer system, chosen at construction by the model and its linearity. One per rig, kept
/// inline (no indirection in `step`), hence the size difference between variants is accepted.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
enum Plant {
    /// a/(s+a), exact.
    FirstOrder(LinearPlant<1>),
    /// a/(s+a) + servo-valve stage, exact.
    Cascade(LinearPlant<3>),
    /// Servo-hydraulic, linearised flow and linear specimen, exact.
    Csi(LinearPlant<5>, Params),
    /// Servo-hydraulic with the orifice law or a hysteretic specimen, RK4.
    CsiRk4(NonlinearCsi),
    /// A five-state linear model with the specimen inside (`silva2020`), exact.
    Linear5(LinearPlant<5>),
    /// A general linear model with the specimen inside (`linear`), exact.
    General(GeneralPlant),
}

/// The general linear model's plant by its number of states (actuator states + 2 for the force
/// form, the actuator's states for the displacement form).
#[derive(Clone, Debug)]
enum GeneralPlant {
    N1(LinearPlant<1>),
    N2(LinearPlant<2>),
    N3(LinearPlant<3>),
    N4(LinearPlant<4>),
    N5(LinearPlant<5>),
    N6(LinearPlant<6>),
    N7(LinearPlant<7>),
    N8(LinearPlant<8>),
}

/// Calls `$body` with `$p` bound to the general plant's `LinearPlant<N>`.
macro_rules! with_general {
    ($g:expr, $p:ident => $body:expr) => {
        match $g {
            GeneralPlant::N1($p) => $body,
            GeneralPlant::N2($p) => $body,
            GeneralPlant::N3($p) => $body,
            GeneralPlant::N4($p) => $body,
            GeneralPlant::N5($p) => $body,
            GeneralPlant::N6($p) => $body,
            GeneralPlant::N7($p) => $body,
            GeneralPlant::N8($p) => $body,
        }
    };
}

impl GeneralPlant {
    fn new(
        model: &LinearModel,
        command: &CommandPath,
        m_p: f64,
        c_p: f64,
    ) -> Result<Self, RigError> {
        let n = model.a().nrows();
        Ok(match n {
            1 => GeneralPlant::N1(LinearPlant::new(model, command, m_p, c_p)),
            2 => GeneralPlant::N2(LinearPlant::new(model, command, m_p, c_p)),
            3 => GeneralPlant::N3(LinearPlant::new(model, command, m_p, c_p)),
            4 => GeneralPlant::N4(LinearPlant::new(model, command, m_p, c_p)),
            5 => GeneralPlant::N5(LinearPlant::new(model, command, m_p, c_p)),
            6 => GeneralPlant::N6(LinearPlant::new(model, command, m_p, c_p)),
            7 => GeneralPlant::N7(LinearPlant::new(model, command, m_p, c_p)),
            8 => GeneralPlant::N8(LinearPlant::new(model, command, m_p, c_p)),
            _ => {
                return Err(RigError::invalid(
                    "rig.transfer",
                    format!(
                        "the linear model with the specimen has {n} states; expected 1 to 8 \
                         (1 to {} actuator states for output = \"force\", 1 to {} for \
                         \"displacement\")",
                        crate::linear::MAX_ACTUATOR_STATES,
                        crate::linear::MAX_DISPLACEMENT_ACTUATOR_STATES
                    ),
                ));
            }
        })
    }
}

/// A simulated rig: command path (hold, delay, interpolation), transfer system, specimen,
/// sensors and limits, built from a [`RigSpec`]. See the crate documentation for the models.
///
/// ```
/// use dss_rig::{Rig, RigSpec, VirtualRig};
/// let mut rig = VirtualRig::new(&RigSpec::enokida2016())?;
/// let m0 = rig.start()?;
/// assert!(m0.status.is_ok());
/// let mut m = m0;
/// for _ in 0..2000 {
///     m = rig.step(0.01)?; // hold a 10 mm command for 2 s
/// }
/// assert!((m.x_p - 0.01).abs() < 2e-5);                  // settled (LVDT noise 5 µm)
/// assert!((m.f_p - 158.4e3 * 0.01).abs() < 15.0);         // k_p·x (load-cell noise 2.5 N)
/// # Ok::<(), dss_rig::RigError>(())
/// ```
///
/// A clone is an independent rig in the same state (history, hysteresis, noise streams).
#[derive(Clone, Debug)]
pub struct VirtualRig {
    spec: RigSpec,
    command: CommandPath,
    plant: Plant,
    /// Continuous (linearised) model of the transfer system, for frequency responses.
    model: LinearModel,
    specimen: Specimen,
    lvdt: Sensor,
    load_cell: Sensor,
    /// The command's D/A converter (`None`: ideal).
    dac: Option<Converter>,
    /// Samples whose command the D/A converter saturated since `start`.
    saturated_commands: u64,
    stroke: f64,
    force_limit: f64,
    /// Piston area A for the load pressure (1 for the first-order models, unused).
    piston_area: f64,
    sample: u64,
    running: bool,
    truth: RigTruth,
}

impl VirtualRig {
    /// Builds a rig from a specification (validated here).
    ///
    /// # Errors
    /// [`RigError::InvalidSpec`] naming the first non-physical value.
    pub fn new(spec: &RigSpec) -> Result<Self, RigError> {
        spec.validate()?;
        let command = CommandPath::new(
            spec.interpolation,
            spec.sample_time,
            spec.substeps,
            spec.delay,
        );
        let specimen = Specimen::new(&spec.specimen)?;
        let (m_p, c_p) = (specimen.mass, specimen.damping);
        let (plant, model) = match &spec.transfer {
            TransferSpec::FirstOrder(f) => {
                let sv = f.servo_valve.as_ref().map(ServoValve::from);
                let model = first_order::model(f.a, sv)?;
                let plant = match sv {
                    None => Plant::FirstOrder(LinearPlant::new(&model, &command, m_p, c_p)),
                    Some(_) => Plant::Cascade(LinearPlant::new(&model, &command, m_p, c_p)),
                };
                (plant, model)
            }
            TransferSpec::ServoHydraulic(s) => {
                let p = Params::new(s, specimen.mass, specimen.damping);
                let model = servo_hydraulic::linear_model(&p, specimen.initial_stiffness())?;
                let plant = match (s.flow, specimen.linear_stiffness()) {
                    (FlowModel::Linearised, Some(_)) => {
                        Plant::Csi(LinearPlant::new(&model, &command, m_p, c_p), p)
                    }
                    _ => Plant::CsiRk4(NonlinearCsi::new(p)),
                };
                (plant, model)
            }
            TransferSpec::Silva2020(p) => {
                let model = crate::silva2020::model(p, m_p, c_p, specimen.initial_stiffness())?;
                let plant = Plant::Linear5(LinearPlant::new(&model, &command, m_p, c_p));
                (plant, model)
            }
            TransferSpec::Linear(l) => {
                let model = crate::linear::model(l, m_p, c_p, specimen.initial_stiffness())?;
                let plant = Plant::General(GeneralPlant::new(&model, &command, m_p, c_p)?);
                (plant, model)
            }
        };
        Ok(VirtualRig {
            spec: spec.clone(),
            command,
            plant,
            model,
            specimen,
            lvdt: Sensor::new(spec.sensors.lvdt, spec.seed, 1),
            load_cell: Sensor::new(spec.sensors.load_cell, spec.seed, 2),
            dac: spec
                .command_converter
                .map(|c| Converter::new(c.range, c.bits)),
            saturated_commands: 0,
            stroke: spec.limits.stroke,
            force_limit: spec.limits.force,
            piston_area: match &spec.transfer {
                TransferSpec::ServoHydraulic(s) => s.piston_area,
                TransferSpec::FirstOrder(_)
                | TransferSpec::Silva2020(_)
                | TransferSpec::Linear(_) => 1.0,
            },
            sample: 0,
            running: false,
            truth: RigTruth::default(),
        })
    }

    /// The specification the rig was built from.
    pub fn spec(&self) -> &RigSpec {
        &self.spec
    }

    /// Index k of the latest measurement (0 after `start`).
    pub fn sample_index(&self) -> u64 {
        self.sample
    }

    /// Samples since `start` whose command the D/A converter (`[rig.command_converter]`)
    /// saturated (0 without one). Each raised [`RigStatus::COMMAND_SATURATION`] on its
    /// measurement.
    pub fn saturated_commands(&self) -> u64 {
        self.saturated_commands
    }

    /// Time t_k of the latest measurement (s).
    pub fn time(&self) -> f64 {
        self.sample as f64 * self.spec.sample_time
    }

    /// Continuous-time frequency response of the transfer system alone, from the interpolated
    /// delayed command w to x_p, at `frequency` (Hz). Linearised: a hysteretic specimen counts
    /// with its initial stiffness, the orifice law with its null-point flow gain.
    pub fn transfer_frequency_response(&self, frequency: f64) -> Complex64 {
        self.model
            .frequency_response(2.0 * std::f64::consts::PI * frequency)
    }

    /// Continuous-time frequency response from the held command u_zoh to x_p at `frequency`
    /// (Hz): interpolator × pure delay τ′ × transfer system, i.e. the transfer system times
    /// e^{−jωτ} times the interpolator's real gain sinc^p(ωT/2). The zero-order hold itself is
    /// not included: the response of the sampled x_p\[k\] to u\[k\] is this one discretised with a
    /// zero-order hold (≈ this × e^{−jωT/2} sinc(ωT/2) well below the Nyquist frequency).
    pub fn frequency_response(&self, frequency: f64) -> Complex64 {
        let omega = 2.0 * std::f64::consts::PI * frequency;
        let t = self.spec.sample_time;
        let s = Complex64::new(0.0, omega);
        let box_t = if omega == 0.0 {
            Complex64::new(1.0, 0.0)
        } else {
            (Complex64::new(1.0, 0.0) - (-s * t).exp()) / (s * t)
        };
        let interp = match self.command.interpolation() {
            Interpolation::Hold => Complex64::new(1.0, 0.0),
            Interpolation::Linear => box_t,
            Interpolation::Quadratic => box_t * box_t,
        };
        let delay = (-s * self.command.effective_delay()).exp();
        self.model.frequency_response(omega) * interp * delay
    }

    fn measure(&mut self, x: f64, f: f64, mut status: RigStatus) -> Measurement {
        let (x_m, fx) = self.lvdt.read(x);
        let (f_m, ff) = self.load_cell.read(f);
        status.set_if(RigStatus::SENSOR_FAULT, fx || ff);
        Measurement {
            x_p: x_m,
            f_p: f_m,
            status,
        }
    }
}

impl Rig for VirtualRig {
    fn sample_time(&self) -> f64 {
        self.spec.sample_time
    }

    fn start(&mut self) -> Result<Measurement, RigError> {
        self.command.reset(0.0);
        match &mut self.plant {
            Plant::FirstOrder(p) => p.reset(),
            Plant::Cascade(p) => p.reset(),
            Plant::Csi(p, _) => p.reset(),
            Plant::CsiRk4(p) => p.reset(),
            Plant::Linear5(p) => p.reset(),
            Plant::General(g) => with_general!(g, p => p.reset()),
        }
        self.specimen.reset();
        self.lvdt.reset();
        self.load_cell.reset();
        self.sample = 0;
        self.saturated_commands = 0;
        self.running = true;
        let f_k = self.specimen.commit(0.0);
        self.truth = RigTruth {
            f_k,
            f_p: f_k,
            f_actuator: f_k,
            ..RigTruth::default()
        };
        Ok(self.measure(0.0, f_k, RigStatus::OK))
    }

    fn step(&mut self, u: f64) -> Result<Measurement, RigError> {
        if !self.running {
            return Err(RigError::NotStarted);
        }
        if !u.is_finite() {
            return Err(RigError::NonFiniteCommand {
                sample: self.sample,
                value: u,
            });
        }
        // The D/A converter, where the command enters the rig: saturated and quantised.
        let (u, saturated) = match &self.dac {
            None => (u, false),
            Some(c) => c.convert(u),
        };
        self.saturated_commands += u64::from(saturated);
        self.command.push(u);
        let limits = Limits {
            stroke: self.stroke,
            force: self.force_limit,
        };
        let end = match &mut self.plant {
            Plant::FirstOrder(p) => {
                linear_sample(p, &self.command, &mut self.specimen, limits, None)
            }
            Plant::Cascade(p) => linear_sample(p, &self.command, &mut self.specimen, limits, None),
            Plant::Csi(p, params) => {
                linear_sample(p, &self.command, &mut self.specimen, limits, Some(params))
            }
            Plant::CsiRk4(p) => rk4_sample(p, &self.command, &mut self.specimen, limits),
            Plant::Linear5(p) => linear_sample(p, &self.command, &mut self.specimen, limits, None),
            Plant::General(g) => with_general!(g, p => {
                linear_sample(p, &self.command, &mut self.specimen, limits, None)
            }),
        };
        self.sample += 1;
        let kin = end.kin;
        self.truth = RigTruth {
            t: self.sample as f64 * self.spec.sample_time,
            x_p: kin.x,
            v_p: kin.v,
            a_p: kin.a,
            f_p: end.f_p,
            f_k: end.f_k,
            u,
            u_delayed: self.command.delayed_at_end(),
            u_interpolated: kin.w,
            f_actuator: end.f_actuator,
            p_load: if self.model.has_force {
                kin.f_actuator / self.piston_area
            } else {
                0.0
            },
            valve: kin.valve,
        };
        let mut status = end.status;
        status.set_if(RigStatus::COMMAND_SATURATION, saturated);
        Ok(self.measure(kin.x, end.f_p, status))
    }

    fn stop(&mut self) -> Result<(), RigError> {
        self.running = false;
        Ok(())
    }

    fn truth(&self) -> Option<RigTruth> {
        Some(self.truth)
    }
}

/// Stroke and force limits.
#[derive(Clone, Copy, Debug)]
struct Limits {
    stroke: f64,
    force: f64,
}

/// The state at the end of a sample.
struct SampleEnd {
    kin: Kinematics,
    f_k: f64,
    f_p: f64,
    f_actuator: f64,
    status: RigStatus,
}

/// One sample of an exactly discretised plant: per piece, advance, end stops, restoring force
/// (committed), load-cell and actuator forces for the flags; full outputs at the end.
#[inline]
fn linear_sample<const N: usize>(
    p: &mut LinearPlant<N>,
    command: &CommandPath,
    specimen: &mut Specimen,
    limits: Limits,
    csi: Option<&Params>,
) -> SampleEnd {
    let mut status = RigStatus::OK;
    let pieces = command.pieces();
    let last = pieces.len() - 1;
    let mut taps = [0.0; 3];
    // The pieces of a sample mostly share one knot interval (all of them where the delay is on
    // the sub-step grid): its taps are read once.
    let mut lag = usize::MAX;
    let mut pinned = false;
    let mut f_k = 0.0;
    for (idx, piece) in pieces.iter().enumerate() {
        if piece.lag != lag {
            lag = piece.lag;
            taps = command.taps(lag);
        }
        p.advance(idx, &taps);
        pinned = p.clamp(limits.stroke);
        let (x, f_dyn) = if pinned {
            let k = p.outputs(idx, &taps, true);
            (k.x, specimen.mass * k.a + specimen.damping * k.v)
        } else {
            (p.x(), p.inertia_damping(idx, &taps))
        };
        f_k = specimen.commit(x);
        let f_p = f_dyn + f_k;
        let f_act = match csi {
            None => f_p,
            Some(params) => {
                let (valve, w) = p.valve_and_command(idx, &taps);
                status.set_if(
                    RigStatus::VALVE_SATURATION,
                    params.valve_saturated(valve, w, x),
                );
                p.actuator_force(idx, &taps)
            }
        };
        status.set_if(RigStatus::STROKE_LIMIT, pinned);
        status.set_if(RigStatus::FORCE_LIMIT, f_act.abs() > limits.force);
    }
    let kin = p.outputs(last, &taps, pinned);
    let f_p = specimen.force(kin.v, kin.a, f_k);
    let f_actuator = if csi.is_some() { kin.f_actuator } else { f_p };
    SampleEnd {
        kin,
        f_k,
        f_p,
        f_actuator,
        status,
    }
}

/// One sample of the RK4-integrated servo-hydraulic model.
fn rk4_sample(
    p: &mut NonlinearCsi,
    command: &CommandPath,
    specimen: &mut Specimen,
    limits: Limits,
) -> SampleEnd {
    let mut status = RigStatus::OK;
    let lengths = command.lengths();
    let mut kin = Kinematics::default();
    let mut f_k = 0.0;
    let mut f_p = 0.0;
    for (idx, piece) in command.pieces().iter().enumerate() {
        let taps = command.taps(piece.lag);
        let (w0, w1) = command.weights(idx);
        let jet0 = apply(w0, &taps);
        let jet1 = apply(w1, &taps);
        p.advance(lengths[piece.length as usize], &jet0, specimen);
        let pinned = p.clamp(limits.stroke);
        f_k = specimen.commit(p.position());
        kin = p.outputs(&jet1, f_k, pinned);
        f_p = specimen.force(kin.v, kin.a, f_k);
        status.set_if(
            RigStatus::VALVE_SATURATION,
            p.params().valve_saturated(kin.valve, kin.w, kin.x),
        );
        status.set_if(RigStatus::STROKE_LIMIT, pinned);
        status.set_if(RigStatus::FORCE_LIMIT, kin.f_actuator.abs() > limits.force);
    }
    SampleEnd {
        kin,
        f_k,
        f_p,
        f_actuator: kin.f_actuator,
        status,
    }
}
