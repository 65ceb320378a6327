//! State shared by the explicit schemes on a [`MatrixStructure`], and their stability checks.

use crate::error::StructureError;
use crate::integrators::{Kinematics, central_limit, check_dt, kr_limit};
use crate::matrices::model::MatrixStructure;
use crate::matrices::spec::MatrixSpec;

/// State of an explicit scheme on a matrix-form substructure.
#[derive(Debug, Clone)]
pub(crate) struct MCore {
    pub b: MatrixStructure,
    pub dt: f64,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    /// Internal forces `r(x, v)`.
    pub r: Vec<f64>,
    pub w: Vec<f64>,
    pub w2: Vec<f64>,
    pub drift: Vec<f64>,
    pub hforce: Vec<f64>,
    pub sforce: Vec<f64>,
    pub x0: Vec<f64>,
    pub v0: Vec<f64>,
    pub first: bool,
}

impl MCore {
    pub fn new(spec: &MatrixSpec, dt: f64) -> Result<Self, StructureError> {
        check_dt(dt)?;
        let b = MatrixStructure::from_spec(spec)?;
        let n = b.dofs();
        let e = b.elements();
        Ok(MCore {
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

    /// `r = r(x, vel)` with the element channels.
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
        let g = &self.b.ground_load;
        for j in 0..out.len() {
            out[j] = g[j] * ground_acc - self.r[j];
        }
        out[self.b.interface()] += f_ext;
    }

    /// `a = M⁻¹ (p - r)`.
    #[inline]
    pub fn accelerations(&mut self, ground_acc: f64, f_ext: f64) {
        let mut a = std::mem::take(&mut self.a);
        self.residual_into(ground_acc, f_ext, &mut a);
        self.b.mass_solve(&mut a);
        self.a = a;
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
        self.b.reset();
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
        crate::integrators::check_initial_state(self.b.dofs(), x0, v0)?;
        self.x0.copy_from_slice(x0);
        self.v0.copy_from_slice(v0);
        self.reset();
        Ok(())
    }

    /// Refuse `ω_max Δt > 2` (central difference, explicit Newmark), `ω_max` from `(M, K_max)`.
    pub fn check_central_limit(&self, method: &'static str) -> Result<(), StructureError> {
        central_limit(self.b.omega_max(&self.b.k_max)?, self.dt, method)
    }

    /// Refuse a step where CR / KR-α lose their unconditional stability (an element law that
    /// stiffens beyond its initial stiffness), as for shear buildings.
    pub fn check_kr_limit(&self, rho_inf: f64, method: &'static str) -> Result<(), StructureError> {
        let b = &self.b;
        kr_limit(
            b.stiffening,
            || b.omega_max(&b.k0),
            self.dt,
            rho_inf,
            method,
        )
    }
}

/// The trait methods that only read the shared state.
macro_rules! matrix_accessors {
    () => {
        fn dofs(&self) -> usize {
            self.core.b.dofs()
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
pub(crate) use matrix_accessors;
