//! Time integrators: the real-time stepping seam [`RealTimeStructure`] with four explicit
//! schemes (one file each), and the offline implicit Newmark solver (one file too).
//!
//! | scheme | file | stability (linear, initial stiffness) |
//! |---|---|---|
//! | [`Cr`] (Chen & Ricles 2008) | `cr.rs` | unconditional for linear and softening structures |
//! | [`KrAlpha`] (Kolay & Ricles 2014) | `kr_alpha.rs` | unconditional for linear and softening structures, numerical damping set by `ρ∞` |
//! | [`CentralDifference`] | `central_difference.rs` | `ω_max Δt ≤ 2` |
//! | [`ExplicitNewmark`] (β = 0, γ = ½) | `explicit_newmark.rs` | `ω_max Δt ≤ 2` |
//! | implicit Newmark (average acceleration), offline | `newmark.rs` | unconditional |
//!
//! Each explicit scheme is written once, generic over the storage of the structure's matrices
//! through the seam [`Operators`] (`operators.rs`): the shear building's tridiagonal matrices
//! ([`crate::ShearBuilding`], O(n) per step) and the matrix form's banded ones
//! ([`crate::MatrixStructure`], O(n w), with a dense path for small models). `Cr` alone (and
//! likewise the others) is the shear building's; `Cr<MatrixStructure>` the matrix form's. Every
//! matrix a scheme inverts is factorised once at construction; `complete`/`advance` allocate
//! nothing. Implicit Newmark is generic over the same seam: its Newton tangent is assembled and
//! refactorised in each storage's own matrices; the offline runs of every form are one loop per
//! method (`simulate_explicit`, `newmark::simulate_newmark`, dispatched by `simulate::Run`).

mod central_difference;
mod cr;
mod explicit_newmark;
pub(crate) mod kr_alpha;
pub(crate) mod newmark;
mod operators;

pub use central_difference::CentralDifference;
pub use cr::Cr;
pub use explicit_newmark::ExplicitNewmark;
pub use kr_alpha::KrAlpha;
pub use newmark::NewmarkOptions;
pub use operators::Operators;

use crate::error::StructureError;
use crate::model::ShearBuilding;
use crate::tridiagonal::Tridiagonal;
use serde::{Deserialize, Serialize};

/// Displacement (m), velocity (m/s) and acceleration (m/s²) of one DOF, relative to the ground.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Kinematics {
    /// Displacement (m).
    pub x: f64,
    /// Velocity (m/s).
    pub v: f64,
    /// Acceleration (m/s²).
    pub a: f64,
}

/// A numerical substructure stepped once per controller sample.
///
/// Protocol at sample `k` (see "Sample timing" in `docs/architecture.md`):
/// [`complete`](RealTimeStructure::complete) with `d̈[k]` and the interface force, read
/// [`interface`](RealTimeStructure::interface) and the other channels, then
/// [`advance`](RealTimeStructure::advance) to predict `t_{k+1}`.
pub trait RealTimeStructure: Send {
    /// Number of DOFs.
    fn dofs(&self) -> usize;
    /// Time step (s).
    fn dt(&self) -> f64;
    /// Finish step k: ground acceleration d̈\[k\] (m/s²) and external force on the interface DOF (N)
    /// at t_k; computes restoring forces and accelerations (and, for schemes that need it, the
    /// velocity) at t_k. The displacement at t_k was already fixed by the previous `advance`.
    fn complete(&mut self, ground_acc: f64, interface_force: f64);
    /// Explicit predictor to t_{k+1} (displacements, and velocities where the scheme has them).
    fn advance(&mut self);
    /// Interface DOF kinematics.
    fn interface(&self) -> Kinematics;
    /// Displacements of all DOFs (m).
    fn displacements(&self) -> &[f64];
    /// Velocities of all DOFs (m/s).
    fn velocities(&self) -> &[f64];
    /// Accelerations of all DOFs (m/s²).
    fn accelerations(&self) -> &[f64];
    /// Storey j drift (m); base storey first if present.
    fn storey_drifts(&self) -> &[f64];
    /// Hysteretic + viscous force per storey (N).
    fn storey_forces(&self) -> &[f64];
    /// Back to rest in the virgin state.
    fn reset(&mut self);
}

/// Choice of real-time integrator, as written in configuration files
/// (`method = "cr"`, `method = "kr-alpha"` with `rho_inf`, `method = "central-difference"`,
/// `method = "explicit-newmark"`).
///
/// Unknown keys are rejected for every method (`method = "cr"` with a `rho_inf` is an error).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(
    tag = "method",
    rename_all = "kebab-case",
    deny_unknown_fields,
    from = "IntegratorSpecRepr"
)]
pub enum IntegratorSpec {
    /// Chen–Ricles explicit algorithm.
    Cr,
    /// Kolay–Ricles explicit α-method.
    KrAlpha {
        /// Spectral radius at infinite frequency, in `[0, 1]` (1: no numerical damping, = CR).
        rho_inf: f64,
    },
    /// Central difference.
    CentralDifference,
    /// Explicit Newmark, β = 0, γ = ½.
    ExplicitNewmark,
}

/// Deserialisation form of [`IntegratorSpec`]: serde's `deny_unknown_fields` does not reach
/// the unit variants of an internally tagged enum, so they are read as empty struct variants.
#[derive(Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case", deny_unknown_fields)]
enum IntegratorSpecRepr {
    Cr {},
    KrAlpha { rho_inf: f64 },
    CentralDifference {},
    ExplicitNewmark {},
}

impl From<IntegratorSpecRepr> for IntegratorSpec {
    fn from(r: IntegratorSpecRepr) -> Self {
        match r {
            IntegratorSpecRepr::Cr {} => IntegratorSpec::Cr,
            IntegratorSpecRepr::KrAlpha { rho_inf } => IntegratorSpec::KrAlpha { rho_inf },
            IntegratorSpecRepr::CentralDifference {} => IntegratorSpec::CentralDifference,
            IntegratorSpecRepr::ExplicitNewmark {} => IntegratorSpec::ExplicitNewmark,
        }
    }
}

impl IntegratorSpec {
    /// Short name.
    pub fn name(&self) -> &'static str {
        match self {
            IntegratorSpec::Cr => "CR",
            IntegratorSpec::KrAlpha { .. } => "KR-alpha",
            IntegratorSpec::CentralDifference => "central difference",
            IntegratorSpec::ExplicitNewmark => "explicit Newmark",
        }
    }

    /// Check the parameters.
    pub fn validate(&self) -> Result<(), StructureError> {
        if let IntegratorSpec::KrAlpha { rho_inf } = *self {
            crate::error::in_range("rho_inf", rho_inf, 0.0, 1.0)?;
        }
        Ok(())
    }
}

/// Build a real-time numerical substructure (a [`crate::ShearBuildingSpec`], a [`crate::MatrixSpec`] or
/// a [`crate::NumericalSpec`]): validates the spec, the integrator and the time step (refusing a
/// step beyond the scheme's stability limit for the linearised model).
pub fn build_realtime<S: crate::StructureSpec + ?Sized>(
    spec: &S,
    integrator: &IntegratorSpec,
    dt: f64,
) -> Result<Box<dyn RealTimeStructure>, StructureError> {
    spec.build_realtime(integrator, dt)
}

/// A real-time scheme on a structure in storage `S`, with its state (for the offline
/// simulation's extra channels) and its initial conditions.
pub(crate) trait Scheme<S: Operators>: RealTimeStructure {
    /// The shared state.
    fn core(&self) -> &Core<S>;
    /// Start from `x0`, `v0` instead of rest.
    fn set_initial_state(&mut self, x0: &[f64], v0: &[f64]) -> Result<(), StructureError>;
}

macro_rules! scheme {
    ($($t:ident),*) => { $(impl<S: Operators> Scheme<S> for $t<S> {
        fn core(&self) -> &Core<S> {
            &self.core
        }
        fn set_initial_state(&mut self, x0: &[f64], v0: &[f64]) -> Result<(), StructureError> {
            $t::set_initial_state(self, x0, v0)
        }
    })* };
}
scheme!(Cr, KrAlpha, CentralDifference, ExplicitNewmark);

/// The scheme `integrator` on the built structure `b` (validates the integrator and the step).
pub(crate) fn build_on<S: Operators + 'static>(
    b: S,
    integrator: &IntegratorSpec,
    dt: f64,
) -> Result<Box<dyn Scheme<S>>, StructureError> {
    integrator.validate()?;
    Ok(match *integrator {
        IntegratorSpec::Cr => Box::new(Cr::on(b, dt)?),
        IntegratorSpec::KrAlpha { rho_inf } => Box::new(KrAlpha::on(b, dt, rho_inf)?),
        IntegratorSpec::CentralDifference => Box::new(CentralDifference::on(b, dt)?),
        IntegratorSpec::ExplicitNewmark => Box::new(ExplicitNewmark::on(b, dt)?),
    })
}

/// Offline run of an explicit scheme from the run's `x0`, `v0`: every channel at every sample, up to a
/// divergence (non-finite displacements), which is returned with the samples before it.
pub(crate) fn simulate_explicit<S: Operators + 'static>(
    b: S,
    integrator: &IntegratorSpec,
    run: &crate::simulate::Run<'_>,
) -> Result<crate::simulate::PartialResponse, StructureError> {
    let dt = run.dt;
    let mut s = build_on(b, integrator, dt)?;
    s.set_initial_state(run.x0, run.v0)?;
    let mut out = crate::simulate::Response::with_capacity(dt, run.ground_acc.len());
    for (k, &ag) in run.ground_acc.iter().enumerate() {
        s.complete(ag, run.force_at(k));
        let c = s.core();
        if c.x.iter().any(|v| !v.is_finite()) {
            return Ok(crate::simulate::PartialResponse {
                response: out,
                failure: Some(StructureError::Diverged {
                    step: k,
                    time: k as f64 * dt,
                }),
            });
        }
        out.x.push(c.x.clone());
        out.v.push(c.v.clone());
        out.a.push(c.a.clone());
        out.drift.push(c.drift.clone());
        out.storey_force.push(c.sforce.clone());
        out.hysteretic_force.push(c.hforce.clone());
        out.iterations.push(0);
        s.advance();
    }
    Ok(crate::simulate::PartialResponse {
        response: out,
        failure: None,
    })
}

/// State shared by the explicit schemes, on a structure in any storage ([`Operators`]).
#[derive(Debug, Clone)]
pub(crate) struct Core<S: Operators> {
    pub b: S,
    pub dt: f64,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    /// Internal forces `r(x, v)`.
    pub r: Vec<f64>,
    /// Scratch vectors.
    pub w: Vec<f64>,
    pub w2: Vec<f64>,
    pub drift: Vec<f64>,
    pub hforce: Vec<f64>,
    pub sforce: Vec<f64>,
    /// Initial conditions restored by `reset`.
    pub x0: Vec<f64>,
    pub v0: Vec<f64>,
    /// True until the first `complete`.
    pub first: bool,
}

pub(crate) fn check_dt(dt: f64) -> Result<(), StructureError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(StructureError::InvalidTimeStep(dt))
    }
}

impl<S: Operators> Core<S> {
    pub fn new(b: S, dt: f64) -> Result<Self, StructureError> {
        check_dt(dt)?;
        let n = b.dofs();
        let e = b.elements();
        Ok(Core {
            b,
            dt,
            x: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            r: vec![0.0; n],
            w: vec![0.0; n],
            w2: vec![0.0; n],
            drift: vec![0.0; e],
            hforce: vec![0.0; e],
            sforce: vec![0.0; e],
            x0: vec![0.0; n],
            v0: vec![0.0; n],
            first: true,
        })
    }

    /// `r = r(x, vel)` with the element channels, `vel` the velocities (`false`) or `w2`
    /// (`true`).
    #[inline]
    pub fn pass(&mut self, use_w2: bool) {
        let vel = if use_w2 { &self.w2 } else { &self.v };
        self.b.element_pass(
            &self.x,
            vel,
            &mut self.r,
            &mut self.drift,
            &mut self.hforce,
            &mut self.sforce,
        );
    }

    /// `out = p - r` (the load minus the internal forces).
    #[inline]
    pub fn residual_into(&self, ground_acc: f64, f_ext: f64, out: &mut [f64]) {
        let n = out.len();
        let (g, r) = (&self.b.ground_load()[..n], &self.r[..n]);
        for j in 0..n {
            out[j] = g[j] * ground_acc - r[j];
        }
        out[self.b.interface()] += f_ext;
    }

    /// `a = M⁻¹ (p - r)`.
    #[inline]
    pub fn accelerations(&mut self, ground_acc: f64, f_ext: f64) {
        self.b
            .accelerations(ground_acc, f_ext, &self.r, &mut self.a);
    }

    /// Element forces at the current velocities.
    #[inline]
    pub fn finish(&mut self) {
        self.b
            .element_forces(&self.v, &self.hforce, &mut self.sforce);
    }

    pub fn interface(&self) -> Kinematics {
        let i = self.b.interface();
        Kinematics {
            x: self.x[i],
            v: self.v[i],
            a: self.a[i],
        }
    }

    pub fn reset(&mut self) {
        self.b.reset_laws();
        self.x.copy_from_slice(&self.x0);
        self.v.copy_from_slice(&self.v0);
        for s in [
            &mut self.a,
            &mut self.r,
            &mut self.w,
            &mut self.w2,
            &mut self.hforce,
            &mut self.sforce,
        ] {
            s.fill(0.0);
        }
        self.b.drifts(&self.x0, &mut self.drift);
        self.first = true;
    }

    pub fn set_initial_state(&mut self, x0: &[f64], v0: &[f64]) -> Result<(), StructureError> {
        check_initial_state(self.b.dofs(), x0, v0)?;
        self.x0.copy_from_slice(x0);
        self.v0.copy_from_slice(v0);
        self.reset();
        Ok(())
    }

    /// Factorise `m`, or the error `"<what> is not positive definite"`.
    pub fn factor(&self, m: &S::Matrix, what: &str) -> Result<S::Factor, StructureError> {
        self.b
            .factor(m)
            .ok_or_else(|| StructureError::invalid("", format!("{what} is not positive definite")))
    }
}

/// Highest natural frequency (rad/s) of `(diag(m), K)`.
pub(crate) fn omega_max(mass: &[f64], k: &Tridiagonal) -> Result<f64, StructureError> {
    let w = crate::linear_model::undamped_frequencies(mass, &k.to_dense())?;
    Ok(w.into_iter().fold(0.0, f64::max))
}

/// Refuse `dt` beyond `ω_max Δt ≤ 2` (central difference and explicit Newmark), with `ω_max` from
/// the largest tangent stiffnesses of the laws.
pub(crate) fn check_central_limit(
    b: &ShearBuilding,
    dt: f64,
    method: &'static str,
) -> Result<(), StructureError> {
    central_limit(omega_max(&b.mass, &b.k_max)?, dt, method)
}

/// The central-difference limit `ω_max Δt ≤ 2` for a given `ω_max` (rad/s), whatever the storage
/// of the matrices it came from.
pub(crate) fn central_limit(w: f64, dt: f64, method: &'static str) -> Result<(), StructureError> {
    if w * dt > 2.0 {
        return Err(StructureError::UnstableTimeStep {
            method,
            dt,
            dt_max: 2.0 / w,
            omega_max: w,
            condition: "omega_max * dt <= 2",
        });
    }
    Ok(())
}

/// Spectral radius of one step of the KR-α family (CR for `ρ∞ = 1`) on an undamped SDOF whose
/// integration parameters were built for `Ω0 = ω0 Δt` while its actual stiffness is `ratio`
/// times the initial one.
pub(crate) fn kr_spectral_radius(rho_inf: f64, omega0_dt: f64, ratio: f64) -> f64 {
    let p = kr_alpha::KrParams::new(rho_inf);
    let o2 = omega0_dt * omega0_dt;
    let den = 1.0 + p.beta * o2;
    let a1 = 1.0 / den;
    let a2 = (0.5 + p.gamma) * a1;
    let a3 = (p.alpha_m + p.alpha_f * p.beta * o2) / den;
    let w2 = ratio * o2;
    // State (x, Δt v, Δt² a).
    let step = |s: [f64; 3]| -> [f64; 3] {
        let [x, v, a] = s;
        let v1 = v + a1 * a;
        let x1 = x + v + a2 * a;
        let a1n = -(a3 * a + w2 * ((1.0 - p.alpha_f) * x1 + p.alpha_f * x)) / (1.0 - a3);
        [x1, v1, a1n]
    };
    let mut m = nalgebra::Matrix3::zeros();
    for c in 0..3 {
        let mut e = [0.0; 3];
        e[c] = 1.0;
        let r = step(e);
        for (row, val) in r.iter().enumerate() {
            m[(row, c)] = *val;
        }
    }
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// Refuse `dt` where the CR / KR-α scheme loses its unconditional stability: only possible when
/// a law stiffens beyond its initial stiffness (Bouc–Wen with `β > γ`).
pub(crate) fn check_kr_limit(
    b: &ShearBuilding,
    dt: f64,
    rho_inf: f64,
    method: &'static str,
) -> Result<(), StructureError> {
    let mut ratio: f64 = 1.0;
    for (k0, km) in b.k0.diag.iter().zip(&b.k_max.diag) {
        if *k0 > 0.0 {
            ratio = ratio.max(km / k0);
        }
    }
    if ratio <= 1.0 + 1e-12 {
        return Ok(());
    }
    kr_limit(ratio, || omega_max(&b.mass, &b.k0), dt, rho_inf, method)
}

/// The CR / KR-α limit for the largest ratio of a law's largest to initial tangent stiffness,
/// `ω_0` (rad/s, of the initial stiffness) computed only when a law stiffens (`ratio > 1`),
/// whatever the storage of the matrices.
pub(crate) fn kr_limit(
    ratio: f64,
    omega0: impl FnOnce() -> Result<f64, StructureError>,
    dt: f64,
    rho_inf: f64,
    method: &'static str,
) -> Result<(), StructureError> {
    if ratio <= 1.0 + 1e-12 {
        return Ok(());
    }
    let w0 = omega0()?;
    let rho = kr_spectral_radius(rho_inf, w0 * dt, ratio);
    if rho > 1.0 + 1e-9 {
        // Largest stable dt by bisection on the same criterion.
        let (mut lo, mut hi) = (0.0, dt);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if kr_spectral_radius(rho_inf, w0 * mid, ratio) > 1.0 + 1e-9 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        return Err(StructureError::UnstableTimeStep {
            method,
            dt,
            dt_max: lo,
            omega_max: w0,
            condition: "spectral radius <= 1 with the laws' largest tangent stiffness \
                        (a law stiffens beyond its initial stiffness)",
        });
    }
    Ok(())
}

/// Check initial displacements and velocities: `n` entries each, all finite.
pub(crate) fn check_initial_state(n: usize, x0: &[f64], v0: &[f64]) -> Result<(), StructureError> {
    for (what, s) in [("initial displacements", x0), ("initial velocities", v0)] {
        if s.len() != n {
            return Err(StructureError::LengthMismatch {
                what,
                expected: n,
                got: s.len(),
            });
        }
        if let Some((index, &value)) = s.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StructureError::NonFiniteInput { what, index, value });
        }
    }
    Ok(())
}

/// The trait methods that only read the shared state.
macro_rules! common_accessors {
    () => {
        fn dofs(&self) -> usize {
            $crate::integrators::Operators::dofs(&self.core.b)
        }
        fn dt(&self) -> f64 {
            self.core.dt
        }
        fn interface(&self) -> $crate::integrators::Kinematics {
            self.core.interface()
        }
        fn displacements(&self) -> &[f64] {
            &self.core.x
        }
        fn velocities(&self) -> &[f64] {
            &self.core.v
        }
        fn accelerations(&self) -> &[f64] {
            &self.core.a
        }
        fn storey_drifts(&self) -> &[f64] {
            &self.core.drift
        }
        fn storey_forces(&self) -> &[f64] {
            &self.core.sforce
        }
    };
}
pub(crate) use common_accessors;
