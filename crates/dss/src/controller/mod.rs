//! Substructuring controllers: the schemes that turn the numerical substructure's response into the
//! actuator command, once per sample.
//!
//! One [`Controller`] interface, one file per scheme:
//!
//! | scheme | file | law |
//! |---|---|---|
//! | HS | [`hs`] | `u = x_n`, optionally extrapolated over the delay and through the inverse actuator |
//! | LSC | [`lsc`] | `u = K_d̈ d̈ + K_e e` (Enokida et al. 2015, 2016) |
//! | NLSC, block form | [`nlsc`] | `u = K_d̈ d̈ + K_e e + K_σ̈ σ̈`, σ from a parallel linear model (Fig. 2) |
//! | NLSC, reduced form | [`nlsc_reduced`] | `u = Ḡ2⁻¹·[x_n + β(s+b)/s²·e]` |
//!
//! Every `step` is allocation-free and has a fixed cost: the filters are second-order sections
//! built when the controller is built.

pub mod hs;
pub mod lsc;
pub mod nlsc;
pub mod nlsc_reduced;
mod tustin;

pub use hs::{HsCompensation, HybridSimulation};
pub use lsc::Lsc;
pub use nlsc::NlscBlock;
pub use nlsc_reduced::NlscReduced;

/// What a controller sees at sample k (all SI).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerInput {
    /// Time t_k (s).
    pub t: f64,
    /// `d̈[k]`, ground acceleration (m/s²).
    pub ground_acc: f64,
    /// `x_n[k]`, interface displacement of the numerical substructure (m).
    pub x_n: f64,
    /// `ẋ_n[k]`, interface velocity (m/s).
    pub v_n: f64,
    /// `ẍ_n[k]`, interface acceleration (m/s²), relative to the ground.
    pub a_n: f64,
    /// `x_p[k]`, measured physical displacement (m).
    pub x_p: f64,
    /// `f_p[k]`, measured physical force (N).
    pub f_p: f64,
}

/// What a controller produces at sample k.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerOutput {
    /// `u[k]`, the actuator command (m).
    pub u: f64,
    /// `e[k] = x_n[k] − x_p[k]` (m).
    pub e: f64,
    /// `σ[k]`, the nonlinear signal `x_n − x̄_n` (m); NaN for schemes that do not form it.
    pub sigma: f64,
    /// `σ̈[k]` (m/s²); NaN for schemes that do not form it.
    pub sigma_dd: f64,
}

/// A substructuring scheme stepped once per sample.
pub trait Controller: Send {
    /// Short name (`hs`, `lsc`, `nlsc`, `nlsc-block`).
    fn name(&self) -> &'static str;
    /// Compute the command for sample k. Allocation-free, fixed cost.
    fn step(&mut self, input: &ControllerInput) -> ControllerOutput;
    /// Return to the initial (rest) state.
    fn reset(&mut self);
    /// Whether to form the nonlinear signal σ where it is only recorded, not used by the law
    /// (the block-form NLSC's parallel-model displacement path Ḡ1, Ḡ0): off, `sigma` is NaN
    /// and those filters are not stepped, the command is the same. On by default; a caller
    /// that keeps only criteria that do not read σ (the RTHS benchmark's runs, a sweep cell)
    /// turns it off before the test. Schemes without such a path ignore it.
    fn record_sigma(&mut self, on: bool) {
        let _ = on;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::{Design, DesignParams, LinearModels, PhysicalModel, TransferModel};
    use dss_structure::ShearBuildingSpec;

    fn design(cp: f64, kp: f64) -> Design {
        let mut spec = ShearBuildingSpec::enokida2016();
        spec.storeys[0].damping = 364.0;
        spec.storeys[0].hysteresis = dss_structure::HysteresisSpec::Linear { k: 160e3 };
        let models = LinearModels {
            numerical: spec.linearize(),
            physical: PhysicalModel::Sdof {
                mass: 114.3,
                damping: cp,
                stiffness: kp,
            },
            transfer: TransferModel::FirstOrder { a: 75.0 },
        };
        Design::new(&models, &DesignParams::default()).unwrap()
    }

    /// A seeded pseudo-random sequence (xorshift), smoothed: no dependency on `rand` here.
    fn noise(seed: u64, n: usize) -> Vec<f64> {
        let mut s = seed;
        let mut y = 0.0;
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                let r = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                y = 0.99 * y + r;
                y
            })
            .collect()
    }

    /// With the interface motion obeying the trapezoidal rule (as Newmark's average-acceleration
    /// method makes it), the block form — three filters on d̈, e and σ̈, σ̈ from the parallel linear
    /// model, the algebraic loop solved at every sample — and the reduced form
    /// `u = Ḡ2⁻¹[x_n + β(s+b)/s² e]` give the same command, sample by sample, for any inputs and
    /// for accurate and poor estimates alike.
    #[test]
    fn block_and_reduced_forms_give_the_same_command() {
        let ts = 1e-3;
        let n = 20_000;
        for (cp, kp) in [(364.0, 160e3), (3640.0, 1600e3)] {
            let d = design(cp, kp);
            let mut block = NlscBlock::new(&d, ts).unwrap();
            let mut reduced = NlscReduced::new(&d, ts).unwrap();
            // Zero before and at k = 0, so that x, v, a obey the trapezoidal rule from the start
            // (the filters start from rest).
            let mut a = noise(7, n);
            a[0] = 0.0;
            let ground = noise(11, n);
            let xp = noise(13, n);
            let (mut x, mut v) = (0.0, 0.0);
            let mut worst = 0.0_f64;
            let mut peak = 0.0_f64;
            for k in 0..n {
                if k > 0 {
                    let a0 = 0.01 * a[k - 1];
                    let a1 = 0.01 * a[k];
                    let v1 = v + 0.5 * ts * (a0 + a1);
                    x += 0.5 * ts * (v + v1);
                    v = v1;
                }
                let input = ControllerInput {
                    t: k as f64 * ts,
                    ground_acc: ground[k],
                    x_n: x,
                    v_n: v,
                    a_n: 0.01 * a[k],
                    x_p: x + 1e-4 * xp[k],
                    f_p: 0.0,
                };
                let ub = block.step(&input).u;
                let ur = reduced.step(&input).u;
                worst = worst.max((ub - ur).abs());
                peak = peak.max(ur.abs());
            }
            assert!(peak > 1e-3, "the test drives the controllers ({peak})");
            assert!(
                worst <= 1e-8 * peak,
                "c_p = {cp}: max |u_block − u_reduced| = {worst:e} (peak {peak:e})"
            );
        }
    }

    #[test]
    fn lsc_uses_both_filters_and_resets() {
        let d = design(364.0, 160e3);
        let dd = d.discretise(1e-3).unwrap();
        let mut lsc = Lsc::new(&dd).unwrap();
        let i = ControllerInput {
            ground_acc: 1.0,
            x_n: 0.01,
            ..Default::default()
        };
        let first: Vec<f64> = (0..100).map(|_| lsc.step(&i).u).collect();
        lsc.reset();
        let again: Vec<f64> = (0..100).map(|_| lsc.step(&i).u).collect();
        assert_eq!(first, again);
        assert!(first.iter().any(|u| u.abs() > 1e-6));
        assert!(lsc.step(&i).sigma.is_nan());
    }
}
