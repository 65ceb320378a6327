//! NLSC in the paper's block-diagram form (Fig. 2, eq. 18):
//! `u = K_d̈·d̈ + K_e·e + K_σ̈·σ̈`, with the nonlinear signal formed from a parallel linear model.
//!
//! The parallel linear model gives the linear prediction of the interface motion,
//! `x̄_n = Ḡ1 d̈ − Ḡ0 u`, and of its acceleration, `x̄̈_n = (s²Ḡ1) d̈ − (s²Ḡ0) u`. Then
//! `σ = x_n − x̄_n` and `σ̈ = ẍ_n − x̄̈_n`, with `ẍ_n` the numerical substructure's own
//! acceleration. Because `s²Ḡ0` has a direct path from `u` (through the Tustin realisation) and
//! `K_σ̈` has one too, `u[k]` appears on both sides of the control law; the loop is solved exactly
//! at every sample, `u = r / (1 − D_σ̈·D_0)`, from the filters' free responses and feed-throughs.
//!
//! With the parallel model equal to the design model this gives the same command as
//! [`super::NlscReduced`] (up to rounding, when the integrator's displacement, velocity and
//! acceleration obey the trapezoidal rule, as Newmark's average-acceleration method does); see the
//! tests. The recorded `σ̈` shows the Tustin differentiator's sample-to-sample alternation after
//! steps in `u` (see `tustin.rs`); the reduced form is the one to run.

use dss_lti::{DiscreteFilter, SosFilter};

use super::tustin::ImproperTustin;
use super::{Controller, ControllerInput, ControllerOutput};
use crate::design::{Design, DesignError};

/// Block-form NLSC with its parallel linear model.
#[derive(Debug, Clone)]
pub struct NlscBlock {
    k_dd: SosFilter,
    k_e: SosFilter,
    k_sigma_dd: SosFilter,
    /// `s²Ḡ1`: d̈ → x̄̈_n.
    h1: SosFilter,
    /// `s²Ḡ0`: u → x̄̈_n (improper by one for a first-order actuator).
    h0: ImproperTustin,
    /// `Ḡ1`: d̈ → x̄_n (for the recorded σ).
    g1: SosFilter,
    /// `Ḡ0`: u → x̄_n (for the recorded σ).
    g0: SosFilter,
    /// Form σ ([`Controller::record_sigma`]).
    sigma: bool,
}

impl NlscBlock {
    /// Build from a design at sample time `ts`.
    /// Refused for a reduced interface model (a finite-element numerical substructure): its
    /// parallel linear model would be the reduced one, whose interface acceleration misses the
    /// truncated modes that the full model's `ẍ_n` contains, so `σ̈` is dominated by the
    /// reduction's error (measured on `examples/fe-frame.toml`: diverged at 0.14 s); the reduced
    /// form needs only `x_n, ẋ_n, ẍ_n` of the full model (docs/design.md).
    pub fn new(design: &Design, ts: f64) -> Result<Self, DesignError> {
        if let crate::design::InterfaceModel::Reduced(r) = &design.interface_model {
            return Err(DesignError::Unrealisable(format!(
                "nlsc_form = \"block\" needs the exact linear model of the numerical substructure; \
                 this one ({} DOF) is designed from a reduced interface model: use nlsc_form = \"reduced\"",
                r.dofs
            )));
        }
        Ok(Self {
            k_dd: SosFilter::tustin(&design.k_dd, ts, None)?,
            k_e: SosFilter::tustin(&design.k_e, ts, None)?,
            k_sigma_dd: SosFilter::tustin(&design.k_sigma_dd, ts, None)?,
            h1: SosFilter::tustin(&design.h1, ts, None)?,
            h0: ImproperTustin::new(&design.h0, ts)?,
            g1: SosFilter::tustin(&design.g1, ts, None)?,
            g0: SosFilter::tustin(&design.g0, ts, None)?,
            sigma: true,
        })
    }
}

impl Controller for NlscBlock {
    fn name(&self) -> &'static str {
        "nlsc-block"
    }
    fn step(&mut self, i: &ControllerInput) -> ControllerOutput {
        let e = i.x_n - i.x_p;
        let y_dd = self.k_dd.step(i.ground_acc);
        let y_e = self.k_e.step(e);
        let a1 = self.h1.step(i.ground_acc);
        // σ̈ = ẍ_n − a1 + (free_0 + D_0 u);  K_σ̈ σ̈ = free_σ + D_σ σ̈.
        let d0 = self.h0.feedthrough();
        let ds = self.k_sigma_dd.feedthrough();
        let sigma_dd_wo_u = i.a_n - a1 + self.h0.free_response();
        let r = y_dd + y_e + self.k_sigma_dd.free_response() + ds * sigma_dd_wo_u;
        let u = r / (1.0 - ds * d0);
        let a0 = self.h0.step(u);
        let sigma_dd = i.a_n - a1 + a0;
        let _ = self.k_sigma_dd.step(sigma_dd);
        let sigma = if self.sigma {
            i.x_n - (self.g1.step(i.ground_acc) - self.g0.step(u))
        } else {
            f64::NAN
        };
        ControllerOutput {
            u,
            e,
            sigma,
            sigma_dd,
        }
    }
    fn reset(&mut self) {
        self.k_dd.reset();
        self.k_e.reset();
        self.k_sigma_dd.reset();
        self.h1.reset();
        self.h0.reset();
        self.g1.reset();
        self.g0.reset();
    }
    fn record_sigma(&mut self, on: bool) {
        self.sigma = on;
    }
}
