//! State shared by the explicit schemes on a [`MatrixStructure`], and their stability checks.

use crate::error::StructureError;
use crate::integrators::{Kinematics, check_dt, kr_spectral_radius};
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
        let n = self.b.dofs();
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
        self.x0.copy_from_slice(x0);
        self.v0.copy_from_slice(v0);
        self.reset();
        Ok(())
    }

    /// Refuse `ω_max Δt > 2` (central difference, explicit Newmark), `ω_max` from `(M, K_max)`.
    pub fn check_central_limit(&self, method: &'static str) -> Result<(), StructureError> {
        let w = self.b.omega_max(&self.b.k_max)?;
        if w * self.dt > 2.0 {
            return Err(StructureError::UnstableTimeStep {
                method,
                dt: self.dt,
                dt_max: 2.0 / w,
                omega_max: w,
                condition: "omega_max * dt <= 2",
            });
        }
        Ok(())
    }

    /// Refuse a step where CR / KR-α lose their unconditional stability (an element law that
    /// stiffens beyond its initial stiffness), as for shear buildings.
    pub fn check_kr_limit(&self, rho_inf: f64, method: &'static str) -> Result<(), StructureError> {
        let ratio = self.b.stiffening;
        if ratio <= 1.0 + 1e-12 {
            return Ok(());
        }
        let w0 = self.b.omega_max(&self.b.k0)?;
        let dt = self.dt;
        if kr_spectral_radius(rho_inf, w0 * dt, ratio) > 1.0 + 1e-9 {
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
