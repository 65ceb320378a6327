//! Offline simulation of a shear building under a ground motion (and an optional interface
//! force), with any integrator; [`Response`] histories and their energy balance.

use crate::building::ShearBuildingSpec;
use crate::error::StructureError;
use crate::integrators::newmark::simulate_newmark;
use crate::integrators::{IntegratorSpec, NewmarkOptions, Operators, check_dt, simulate_explicit};
use crate::model::ShearBuilding;
use crate::numerical::StructureSpec;

/// How to integrate an offline simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SimulationMethod {
    /// One of the real-time explicit schemes, stepped exactly as in the loop.
    Explicit(IntegratorSpec),
    /// Implicit Newmark (average acceleration) with Newton–Raphson iterations.
    ImplicitNewmark(NewmarkOptions),
}

impl From<IntegratorSpec> for SimulationMethod {
    fn from(s: IntegratorSpec) -> Self {
        SimulationMethod::Explicit(s)
    }
}

impl From<NewmarkOptions> for SimulationMethod {
    fn from(o: NewmarkOptions) -> Self {
        SimulationMethod::ImplicitNewmark(o)
    }
}

/// Response histories, one row per sample `k` (time `k·dt`), sample 0 being the initial state.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// Time step (s).
    pub dt: f64,
    /// Displacements `x[k][j]` (m), relative to the ground.
    pub x: Vec<Vec<f64>>,
    /// Velocities `v[k][j]` (m/s).
    pub v: Vec<Vec<f64>>,
    /// Accelerations `a[k][j]` (m/s²), relative.
    pub a: Vec<Vec<f64>>,
    /// Element deformations `drift[k][l]` (m), order: base, storeys, ground links.
    pub drift: Vec<Vec<f64>>,
    /// Element forces, hysteretic + viscous (N).
    pub storey_force: Vec<Vec<f64>>,
    /// Hysteretic part of the element forces (N).
    pub hysteretic_force: Vec<Vec<f64>>,
    /// Newton iterations per step (implicit Newmark; zeros for explicit schemes).
    pub iterations: Vec<usize>,
}

impl Response {
    pub(crate) fn with_capacity(dt: f64, steps: usize) -> Self {
        Response {
            dt,
            x: Vec::with_capacity(steps),
            v: Vec::with_capacity(steps),
            a: Vec::with_capacity(steps),
            drift: Vec::with_capacity(steps),
            storey_force: Vec::with_capacity(steps),
            hysteretic_force: Vec::with_capacity(steps),
            iterations: Vec::with_capacity(steps),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Time of sample `k` (s).
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }

    fn column(rows: &[Vec<f64>], j: usize) -> Vec<f64> {
        rows.iter().map(|r| r[j]).collect()
    }

    /// Displacement history of DOF `j`. Panics if `j` is out of range.
    pub fn displacement(&self, j: usize) -> Vec<f64> {
        Self::column(&self.x, j)
    }

    /// Velocity history of DOF `j`.
    pub fn velocity(&self, j: usize) -> Vec<f64> {
        Self::column(&self.v, j)
    }

    /// Acceleration history of DOF `j`.
    pub fn acceleration(&self, j: usize) -> Vec<f64> {
        Self::column(&self.a, j)
    }

    /// Deformation history of element `l`.
    pub fn storey_drift(&self, l: usize) -> Vec<f64> {
        Self::column(&self.drift, l)
    }

    /// Force history (hysteretic + viscous) of element `l`.
    pub fn storey_force_history(&self, l: usize) -> Vec<f64> {
        Self::column(&self.storey_force, l)
    }
}

pub(crate) fn check_inputs(
    n_steps: usize,
    ground_acc: &[f64],
    interface_force: Option<&[f64]>,
) -> Result<(), StructureError> {
    if let Some(f) = interface_force
        && f.len() != n_steps
    {
        return Err(StructureError::LengthMismatch {
            what: "interface_force",
            expected: n_steps,
            got: f.len(),
        });
    }
    for (what, s) in [
        ("ground_acc", ground_acc),
        ("interface_force", interface_force.unwrap_or(&[])),
    ] {
        if let Some((index, &value)) = s.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StructureError::NonFiniteInput { what, index, value });
        }
    }
    Ok(())
}

/// Simulate `spec` from rest under the ground acceleration `ground_acc[k]` (m/s², at `t = k·dt`)
/// and, optionally, an external force on the interface DOF `interface_force[k]` (N).
/// The response has one sample per input sample.
pub fn simulate<S: StructureSpec + ?Sized>(
    spec: &S,
    method: impl Into<SimulationMethod>,
    dt: f64,
    ground_acc: &[f64],
    interface_force: Option<&[f64]>,
) -> Result<Response, StructureError> {
    simulate_partial(spec, method, dt, ground_acc, interface_force)?.into_result()
}

/// As [`simulate`], from initial displacements `x0` (m) and velocities `v0` (m/s); the laws are
/// loaded monotonically to `x0` first.
pub fn simulate_from<S: StructureSpec + ?Sized>(
    spec: &S,
    method: impl Into<SimulationMethod>,
    dt: f64,
    ground_acc: &[f64],
    interface_force: Option<&[f64]>,
    x0: &[f64],
    v0: &[f64],
) -> Result<Response, StructureError> {
    simulate_partial_from(spec, method, dt, ground_acc, interface_force, x0, v0)?.into_result()
}

/// A simulation that may have stopped before the end of its input.
#[derive(Debug, Clone, PartialEq)]
pub struct PartialResponse {
    /// Every sample up to the last one computed (all of them when `failure` is `None`).
    pub response: Response,
    /// Why the simulation stopped early ([`StructureError::NoConvergence`] or
    /// [`StructureError::Diverged`], at the sample after the last one in `response`).
    pub failure: Option<StructureError>,
}

impl PartialResponse {
    /// The whole response, or the failure that stopped it.
    pub fn into_result(self) -> Result<Response, StructureError> {
        match self.failure {
            None => Ok(self.response),
            Some(e) => Err(e),
        }
    }
}

/// As [`simulate`], but a failure during the integration (no convergence, divergence) keeps the
/// samples computed up to it; bad inputs are still an error.
pub fn simulate_partial<S: StructureSpec + ?Sized>(
    spec: &S,
    method: impl Into<SimulationMethod>,
    dt: f64,
    ground_acc: &[f64],
    interface_force: Option<&[f64]>,
) -> Result<PartialResponse, StructureError> {
    let n = spec.dofs();
    simulate_partial_from(
        spec,
        method,
        dt,
        ground_acc,
        interface_force,
        &vec![0.0; n],
        &vec![0.0; n],
    )
}

/// As [`simulate_from`], keeping the samples computed before a failure (see [`simulate_partial`]).
pub fn simulate_partial_from<S: StructureSpec + ?Sized>(
    spec: &S,
    method: impl Into<SimulationMethod>,
    dt: f64,
    ground_acc: &[f64],
    interface_force: Option<&[f64]>,
    x0: &[f64],
    v0: &[f64],
) -> Result<PartialResponse, StructureError> {
    spec.simulate_partial_from(method.into(), dt, ground_acc, interface_force, x0, v0)
}

/// An offline run's method and inputs, checked (the step, the inputs' lengths and values, the
/// method's parameters) before any structure is built; [`Run::on`] runs it on a structure in
/// any storage: one loop per method for every form.
pub(crate) struct Run<'a> {
    method: SimulationMethod,
    /// Time step Δt (s).
    pub dt: f64,
    /// Ground acceleration per sample (m/s²).
    pub ground_acc: &'a [f64],
    /// External force on the interface DOF per sample (N), if any ([`Run::force_at`]).
    interface_force: Option<&'a [f64]>,
    /// Initial displacements (m).
    pub x0: &'a [f64],
    /// Initial velocities (m/s).
    pub v0: &'a [f64],
}

impl<'a> Run<'a> {
    pub fn new(
        method: SimulationMethod,
        dt: f64,
        ground_acc: &'a [f64],
        interface_force: Option<&'a [f64]>,
        x0: &'a [f64],
        v0: &'a [f64],
    ) -> Result<Self, StructureError> {
        check_dt(dt)?;
        check_inputs(ground_acc.len(), ground_acc, interface_force)?;
        match method {
            SimulationMethod::Explicit(integ) => integ.validate()?,
            SimulationMethod::ImplicitNewmark(opts) => opts.validate()?,
        }
        Ok(Run {
            method,
            dt,
            ground_acc,
            interface_force,
            x0,
            v0,
        })
    }

    /// The external force on the interface DOF at sample `k` (N; 0 without one).
    pub fn force_at(&self, k: usize) -> f64 {
        self.interface_force.map_or(0.0, |f| f[k])
    }

    /// The explicit scheme as in the loop, or implicit Newmark, on `b`.
    pub fn on<S: Operators + 'static>(&self, b: S) -> Result<PartialResponse, StructureError> {
        match self.method {
            SimulationMethod::Explicit(integ) => simulate_explicit(b, &integ, self),
            SimulationMethod::ImplicitNewmark(opts) => simulate_newmark(b, opts, self),
        }
    }
}

/// Energy balance of a response (all in J), cumulative per sample, by trapezoidal quadrature:
/// `input = kinetic + damping + hysteretic + residual`.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyBalance {
    /// Work of the loads `p = -(M·1 + m_g e_i) d̈ + e_i f_ext` on the relative displacements.
    pub input: Vec<f64>,
    /// Kinetic energy of the relative motion, `½ vᵀ M v`.
    pub kinetic: Vec<f64>,
    /// Energy dissipated by the viscous forces (dashpots and Rayleigh), `∫ vᵀ C dx`.
    pub damping: Vec<f64>,
    /// Work done on the hysteresis laws (recoverable strain energy + hysteretic dissipation).
    pub hysteretic: Vec<f64>,
    /// `input - kinetic - damping - hysteretic` (zero up to the quadrature and the scheme's error;
    /// exactly zero, up to the solver tolerance, for implicit Newmark on any structure).
    pub residual: Vec<f64>,
}

/// Compute the [`EnergyBalance`] of `response` (from `simulate` on `spec` with the same inputs).
pub fn energy_balance(
    spec: &ShearBuildingSpec,
    response: &Response,
    ground_acc: &[f64],
    interface_force: Option<&[f64]>,
) -> Result<EnergyBalance, StructureError> {
    let b = ShearBuilding::from_spec(spec)?;
    let steps = response.len();
    if ground_acc.len() != steps {
        return Err(StructureError::LengthMismatch {
            what: "ground_acc",
            expected: steps,
            got: ground_acc.len(),
        });
    }
    check_inputs(steps, ground_acc, interface_force)?;
    let n = b.dofs();
    let mut p0 = vec![0.0; n];
    let mut p1 = vec![0.0; n];
    let mut cv0 = vec![0.0; n];
    let mut cv1 = vec![0.0; n];
    let f_at = |k: usize| interface_force.map_or(0.0, |f| f[k]);
    let mut out = EnergyBalance {
        input: Vec::with_capacity(steps),
        kinetic: Vec::with_capacity(steps),
        damping: Vec::with_capacity(steps),
        hysteretic: Vec::with_capacity(steps),
        residual: Vec::with_capacity(steps),
    };
    let ke = |v: &[f64]| 0.5 * v.iter().zip(&b.mass).map(|(v, m)| m * v * v).sum::<f64>();
    let (mut win, mut wd, mut wh) = (0.0, 0.0, 0.0);
    for k in 0..steps {
        if k > 0 {
            b.load(ground_acc[k - 1], f_at(k - 1), &mut p0);
            b.load(ground_acc[k], f_at(k), &mut p1);
            b.c.matvec(&response.v[k - 1], &mut cv0);
            b.c.matvec(&response.v[k], &mut cv1);
            for j in 0..n {
                let dx = response.x[k][j] - response.x[k - 1][j];
                win += 0.5 * (p0[j] + p1[j]) * dx;
                wd += 0.5 * (cv0[j] + cv1[j]) * dx;
            }
            for l in 0..response.drift[k].len() {
                let dd = response.drift[k][l] - response.drift[k - 1][l];
                wh += 0.5
                    * (response.hysteretic_force[k][l] + response.hysteretic_force[k - 1][l])
                    * dd;
            }
        }
        let kin = ke(&response.v[k]) - ke(&response.v[0]);
        out.input.push(win);
        out.kinetic.push(kin);
        out.damping.push(wd);
        out.hysteretic.push(wh);
        out.residual.push(win - kin - wd - wh);
    }
    Ok(out)
}
