//! Implicit Newmark (average acceleration) with Newton–Raphson iterations, for offline references.

use crate::error::StructureError;
use crate::model::ShearBuilding;
use crate::tridiagonal::{Tridiagonal, TridiagonalFactor};
use serde::{Deserialize, Serialize};

/// Standard gravity (m/s²), for the structure's displacement scale.
const G: f64 = 9.806_65;

/// Options of the implicit Newmark solver.
///
/// A step is accepted after a Newton update `Δx` with `‖Δx‖∞ ≤ tolerance · s_x` and
/// `½ |Δxᵀ R| ≤ tolerance² · ½ k_s s_x²` (OpenSees' `NormDispIncr` and `EnergyIncr`, relative):
/// `s_x = max(‖x_{k+1}‖∞, ‖x_k‖∞, d_g)` is the step's displacement scale (`d_g` the structure's
/// static displacement under a 1 g lateral load), `k_s = max_j (4/Δt² m_j + 2/Δt C_jj +
/// K0_jj)`. Round-off always meets it. Without convergence after half of `max_iterations` the
/// iterations continue with the initial stiffness; at the cap the step is halved, at most
/// `max_halvings` times, before [`StructureError::NoConvergence`]. See `docs/validation.md` §6.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NewmarkOptions {
    /// Convergence tolerance of the Newton iterations (relative, see above). Default `1e-10`;
    /// allowed `[1e-14, 1e-2]` (below 1e-14 round-off could not meet it).
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Iteration cap per step (per sub-step once a step is halved). Default 50.
    #[serde(default = "default_max_iterations")]
    pub max_iterations: usize,
    /// How many times a step that does not converge within the cap may be halved (each half
    /// again, recursively, down to `Δt / 2^max_halvings`) before the solver gives up. Default 4;
    /// at most 20.
    #[serde(default = "default_max_halvings")]
    pub max_halvings: usize,
}

fn default_tolerance() -> f64 {
    1e-10
}

fn default_max_iterations() -> usize {
    50
}

fn default_max_halvings() -> usize {
    4
}

/// Smallest and largest accepted [`NewmarkOptions::tolerance`].
pub const TOLERANCE_RANGE: (f64, f64) = (1e-14, 1e-2);
/// Largest accepted [`NewmarkOptions::max_halvings`].
pub const MAX_HALVINGS: usize = 20;

impl Default for NewmarkOptions {
    fn default() -> Self {
        NewmarkOptions {
            tolerance: default_tolerance(),
            max_iterations: default_max_iterations(),
            max_halvings: default_max_halvings(),
        }
    }
}

impl NewmarkOptions {
    /// Check the options.
    pub fn validate(&self) -> Result<(), StructureError> {
        let (lo, hi) = TOLERANCE_RANGE;
        let t = self.tolerance;
        if !(t.is_finite() && (lo..=hi).contains(&t)) {
            return Err(StructureError::invalid(
                "tolerance",
                format!("must be a relative tolerance in [{lo:e}, {hi:e}], got {t}"),
            ));
        }
        if self.max_iterations == 0 {
            return Err(StructureError::invalid(
                "max_iterations",
                "must be at least 1",
            ));
        }
        if self.max_halvings > MAX_HALVINGS {
            return Err(StructureError::invalid(
                "max_halvings",
                format!("must be at most {MAX_HALVINGS}, got {}", self.max_halvings),
            ));
        }
        Ok(())
    }
}

/// Implicit Newmark integrator (`β = ¼`, `γ = ½`, average acceleration): unconditionally stable,
/// second order, no numerical damping; energy-conserving for linear structures (the discrete
/// energy balance with trapezoidal quadrature holds exactly).
///
/// Each step solves `R(x) = p_{k+1} - M a(x) - C v(x) - r(x) = 0`, with
/// `a = 4/Δt² (x - x_k - Δt v_k) - a_k`, `v = v_k + Δt/2 (a_k + a)`, by Newton–Raphson from
/// `x = x_k` with the consistent tangent `K_eff = 4/Δt² M + 2/Δt C + K_t` (tridiagonal, `K_t`
/// from each law's `trial` tangent): `Δx = K_eff⁻¹ R(x)`, `x ← x + Δx`.
///
/// **Convergence test** (OpenSees' `NormDispIncr` and `EnergyIncr`, made relative so that
/// round-off can always meet them): after each update,
///
/// * `‖Δx‖∞ ≤ tol · s_x` (displacement increment) and
/// * `½ |Δxᵀ R| ≤ tol² · ½ k_s s_x²` (energy increment),
///
/// where `s_x = max(‖x‖∞, ‖x_k‖∞, d_g)` is the step's displacement scale, `d_g` the structure's
/// size (`‖K₀⁻¹ M 1 g‖∞`, its static displacement under a 1 g lateral load), and
/// `k_s = max_j (4/Δt² m_j + 2/Δt C_jj + K0_jj)` the effective stiffness scale, so that
/// `½ k_s s_x²` is the step's energy scale. Round-off leaves `Δx` at a few ulps of `s_x` (the
/// residual's round-off, `ε · k_s s_x`, divided by `K_eff`) and the energy increment at
/// `ε² k_s s_x²`, far below `tol ≥ 1e-14`: unlike a residual test (`‖R‖ ≤ tol · s_f` with
/// `s_f = max(‖p‖, ‖r‖, ‖M a‖, ‖C v‖)`, whose round-off floor `ε · 4/Δt² M ‖x‖` exceeds
/// `1e-10 s_f` once a yielded storey has drifted far at a small Δt), this test converges
/// whenever Newton does. (OpenSees' `EnergyIncr` is absolute; relative to a force scale `s_f`
/// instead of `k_s s_x` it too would stall where `s_f` passes near zero.) The accepted state is
/// the last iterate.
///
/// **Fallbacks** (as OpenSees users script them): after half the iteration cap without
/// convergence (Newton can cycle at the kinks of piecewise-linear laws) the iterations continue
/// with the initial-stiffness tangent (modified Newton, OpenSees' `ModifiedNewton -initial`: it
/// converges for softening laws); at the cap the step is halved (loads interpolated linearly, the laws
/// committed at the half step), recursively up to `max_halvings` times; only then does it return
/// [`StructureError::NoConvergence`].
///
/// # Reference
/// Newmark N. M. (1959), *A method of computation for structural dynamics*, J. Eng. Mech. Div.
/// ASCE 85(EM3), 67–94; Bathe K.-J. (1996), *Finite Element Procedures*, §8.4 (convergence
/// criteria: displacement and energy), §9.2.4 and §9.5; McKenna F., Fenves G. L., Scott M. H.
/// (2000), *Open System for Earthquake Engineering Simulation* (OpenSees), the `test
/// NormDispIncr`/`EnergyIncr` convergence tests and the step-halving of its
/// `VariableTransient`/user scripts.
#[derive(Debug, Clone)]
pub(crate) struct ImplicitNewmark {
    pub b: ShearBuilding,
    dt: f64,
    opts: NewmarkOptions,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    pub fh: Vec<f64>,
    pub hforce: Vec<f64>,
    p: Vec<f64>,
    r: Vec<f64>,
    w: Vec<f64>,
    kt: Tridiagonal,
    /// `4/h² M + 2/h C + K0` factorised, for `h = Δt / 2^level`, `level = 0..=max_halvings`.
    initial_factors: Vec<TridiagonalFactor>,
    /// The structure's displacement scale `d_g` (m).
    size: f64,
    /// Loads `(ground_acc, f_ext)` of the last accepted state.
    last_load: (f64, f64),
    /// Newton iterations of the last step (all sub-steps).
    pub iterations: usize,
    /// Halvings in the last step (0 when the full step converged).
    pub halvings: usize,
    /// `‖R‖∞ / s_f` at the state accepted by the last (sub-)step (a diagnostic: what a residual
    /// test would have had to meet).
    #[allow(dead_code)]
    pub accepted_relative_residual: f64,
}

/// A (sub-)step that did not converge within the cap.
struct Stall {
    iterations: usize,
    increment: f64,
}

impl ImplicitNewmark {
    pub fn new(
        b: ShearBuilding,
        dt: f64,
        opts: NewmarkOptions,
        x0: &[f64],
        v0: &[f64],
    ) -> Result<Self, StructureError> {
        opts.validate()?;
        let n = b.dofs();
        let e = b.elements();
        let mut initial_factors = Vec::with_capacity(opts.max_halvings + 1);
        for level in 0..=opts.max_halvings {
            let h = dt / f64::powi(2.0, level as i32);
            let mut k_init = b.k0.combine(1.0, &b.c, 2.0 / h);
            for (d, m) in k_init.diag.iter_mut().zip(&b.mass) {
                *d += 4.0 / (h * h) * m;
            }
            initial_factors.push(k_init.factor().ok_or_else(|| {
                StructureError::invalid("", "4/dt^2 M + 2/dt C + K0 is not positive definite")
            })?);
        }
        let size = structure_size(&b);
        Ok(ImplicitNewmark {
            b,
            dt,
            opts,
            x: x0.to_vec(),
            v: v0.to_vec(),
            a: vec![0.0; n],
            fh: vec![0.0; n],
            hforce: vec![0.0; e],
            p: vec![0.0; n],
            r: vec![0.0; n],
            w: vec![0.0; n],
            kt: Tridiagonal::zeros(n),
            initial_factors,
            size,
            last_load: (0.0, 0.0),
            iterations: 0,
            halvings: 0,
            accepted_relative_residual: 0.0,
        })
    }

    /// Initial acceleration from the equation of motion at t_0.
    pub fn start(&mut self, ground_acc: f64, f_ext: f64) {
        self.b
            .trial_hysteresis(&self.x, &mut self.fh, &mut self.kt, &mut self.hforce);
        self.b.commit();
        self.b.load(ground_acc, f_ext, &mut self.p);
        self.b.c.matvec(&self.v, &mut self.w);
        for j in 0..self.x.len() {
            self.a[j] = (self.p[j] - self.fh[j] - self.w[j]) * self.b.inv_mass[j];
        }
        self.last_load = (ground_acc, f_ext);
        self.iterations = 0;
        self.halvings = 0;
    }

    /// Advance one step to loads `(ground_acc, f_ext)` at t_{k+1}.
    pub fn step(&mut self, k: usize, ground_acc: f64, f_ext: f64) -> Result<(), StructureError> {
        self.iterations = 0;
        self.halvings = 0;
        let from = self.last_load;
        self.advance(k, 0, from, (ground_acc, f_ext))?;
        self.last_load = (ground_acc, f_ext);
        Ok(())
    }

    /// Advance by `Δt / 2^level` from loads `from` to loads `to`, halving on a stall.
    fn advance(
        &mut self,
        k: usize,
        level: usize,
        from: (f64, f64),
        to: (f64, f64),
    ) -> Result<(), StructureError> {
        self.b.load(to.0, to.1, &mut self.p);
        match self.newton(k, level)? {
            Ok(it) => {
                self.iterations += it;
                Ok(())
            }
            Err(stall) => {
                self.iterations += stall.iterations;
                if level >= self.opts.max_halvings {
                    return Err(StructureError::NoConvergence {
                        step: k,
                        time: k as f64 * self.dt,
                        iterations: self.opts.max_iterations,
                        halvings: self.opts.max_halvings,
                        increment: stall.increment,
                        tolerance: self.opts.tolerance,
                    });
                }
                self.halvings += 1;
                let mid = (0.5 * (from.0 + to.0), 0.5 * (from.1 + to.1));
                self.advance(k, level + 1, from, mid)?;
                self.advance(k, level + 1, mid, to)
            }
        }
    }

    /// Newton–Raphson on one (sub-)step of `Δt / 2^level` to the loads in `self.p`. On success
    /// the state and the laws are advanced and the iteration count returned; on a stall the
    /// laws are reverted and the state is left as it was.
    fn newton(&mut self, k: usize, level: usize) -> Result<Result<usize, Stall>, StructureError> {
        let n = self.x.len();
        let h = self.dt / f64::powi(2.0, level as i32);
        let c4 = 4.0 / (h * h);
        let tol = self.opts.tolerance;
        let x_k = self.x.clone();
        let v_k = self.v.clone();
        let a_k = self.a.clone();
        let x_k_norm = norm_inf(&x_k);
        let k_s = (0..n)
            .map(|j| c4 * self.b.mass[j] + 2.0 / h * self.b.c.diag[j] + self.b.k0.diag[j])
            .fold(0.0, f64::max);
        let mut x = x_k.clone();
        let mut a_new = vec![0.0; n];
        let mut v_new = vec![0.0; n];
        let mut dx = vec![0.0; n];
        let mut increment = f64::INFINITY;
        for it in 0..self.opts.max_iterations {
            for j in 0..n {
                a_new[j] = c4 * (x[j] - x_k[j] - h * v_k[j]) - a_k[j];
                v_new[j] = v_k[j] + 0.5 * h * (a_k[j] + a_new[j]);
            }
            self.b.revert();
            self.b
                .trial_hysteresis(&x, &mut self.fh, &mut self.kt, &mut self.hforce);
            self.b.c.matvec(&v_new, &mut self.w);
            let mut res = 0.0_f64;
            let mut s_f = 0.0_f64;
            for j in 0..n {
                let ma = self.b.mass[j] * a_new[j];
                self.r[j] = self.p[j] - ma - self.w[j] - self.fh[j];
                res = res.max(self.r[j].abs());
                s_f = s_f
                    .max(self.p[j].abs())
                    .max(ma.abs())
                    .max(self.w[j].abs())
                    .max(self.fh[j].abs());
            }
            if !res.is_finite() {
                self.b.revert();
                return Err(self.diverged(k));
            }
            dx.copy_from_slice(&self.r);
            self.solve(level, it, h, &mut dx);
            for j in 0..n {
                x[j] += dx[j];
            }
            let s_x = norm_inf(&x).max(x_k_norm).max(self.size);
            let energy = 0.5
                * dx.iter()
                    .zip(&self.r)
                    .map(|(d, r)| d * r)
                    .sum::<f64>()
                    .abs();
            increment = norm_inf(&dx) / s_x;
            if !increment.is_finite() {
                self.b.revert();
                return Err(self.diverged(k));
            }
            if increment <= tol && energy <= tol * tol * 0.5 * k_s * s_x * s_x {
                self.accept(x, &x_k, &v_k, &a_k, h);
                return Ok(Ok(it + 1));
            }
        }
        self.b.revert();
        Ok(Err(Stall {
            iterations: self.opts.max_iterations,
            increment,
        }))
    }

    /// `dx ← K⁻¹ dx` with the consistent tangent for the first half of the cap, then (or when
    /// the tangent matrix is not positive definite) with the initial stiffness.
    fn solve(&self, level: usize, it: usize, h: f64, dx: &mut [f64]) {
        if it < self.opts.max_iterations / 2 {
            let mut keff = self.kt.combine(1.0, &self.b.c, 2.0 / h);
            for (d, m) in keff.diag.iter_mut().zip(&self.b.mass) {
                *d += 4.0 / (h * h) * m;
            }
            if let Some(f) = keff.factor() {
                f.solve_in_place(dx);
                return;
            }
        }
        self.initial_factors[level].solve_in_place(dx);
    }

    /// Make `x` the new state: kinematics, the laws' trial at `x`, commit.
    fn accept(&mut self, x: Vec<f64>, x_k: &[f64], v_k: &[f64], a_k: &[f64], h: f64) {
        let c4 = 4.0 / (h * h);
        for j in 0..x.len() {
            self.a[j] = c4 * (x[j] - x_k[j] - h * v_k[j]) - a_k[j];
            self.v[j] = v_k[j] + 0.5 * h * (a_k[j] + self.a[j]);
        }
        self.b.revert();
        self.b
            .trial_hysteresis(&x, &mut self.fh, &mut self.kt, &mut self.hforce);
        self.b.commit();
        self.b.c.matvec(&self.v, &mut self.w);
        let (mut res, mut s_f) = (0.0_f64, 0.0_f64);
        for j in 0..x.len() {
            let ma = self.b.mass[j] * self.a[j];
            res = res.max((self.p[j] - ma - self.w[j] - self.fh[j]).abs());
            s_f = s_f
                .max(self.p[j].abs())
                .max(ma.abs())
                .max(self.w[j].abs())
                .max(self.fh[j].abs());
        }
        self.accepted_relative_residual = if s_f > 0.0 { res / s_f } else { 0.0 };
        self.x = x;
    }

    fn diverged(&self, k: usize) -> StructureError {
        StructureError::Diverged {
            step: k,
            time: k as f64 * self.dt,
        }
    }
}

fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The structure's displacement scale: `‖K₀⁻¹ M 1 g‖∞`, its static displacement under a 1 g
/// lateral load (1 m if the initial stiffness is singular).
fn structure_size(b: &ShearBuilding) -> f64 {
    let mut d: Vec<f64> = b.mass.iter().map(|m| m * G).collect();
    match b.k0.factor() {
        Some(f) => {
            f.solve_in_place(&mut d);
            let s = norm_inf(&d);
            if s.is_finite() && s > 0.0 { s } else { 1.0 }
        }
        None => 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::building::ShearBuildingSpec;
    use crate::{PhysicalSpec, simulate};

    /// The paper's emulated structure (trilinear storey, softened to a tenth beyond 30 mm)
    /// driven far beyond yield at 0.5 ms: a 0.4 Hz sine of 3 m/s² for 12 s.
    fn large_response() -> (ShearBuildingSpec, f64, Vec<f64>) {
        let spec = ShearBuildingSpec::enokida2016().emulated(&PhysicalSpec::enokida2016());
        let dt = 5e-4;
        let ground = (0..24_000)
            .map(|k| 3.0 * (2.0 * std::f64::consts::PI * 0.4 * k as f64 * dt).sin())
            .collect();
        (spec, dt, ground)
    }

    #[test]
    fn round_off_defeats_a_residual_test_but_not_the_increment_test() {
        let (spec, dt, ground) = large_response();
        let b = ShearBuilding::from_spec(&spec).unwrap();
        let n = b.dofs();
        let mut nm = ImplicitNewmark::new(
            b,
            dt,
            NewmarkOptions::default(),
            &vec![0.0; n],
            &vec![0.0; n],
        )
        .unwrap();
        nm.start(ground[0], 0.0);
        let (mut worst_residual, mut worst_iterations, mut peak_drift) = (0.0_f64, 0, 0.0_f64);
        let mut stalls = 0;
        for (k, &ag) in ground.iter().enumerate().skip(1) {
            nm.step(k, ag, 0.0).unwrap();
            // The relative residual of the converged state (Newton's last increment is at
            // round-off): a residual test at 1e-10 of the force scale (the old criterion) could
            // not accept the step.
            if nm.accepted_relative_residual > 1e-10 {
                stalls += 1;
            }
            worst_residual = worst_residual.max(nm.accepted_relative_residual);
            worst_iterations = worst_iterations.max(nm.iterations);
            peak_drift = peak_drift.max((nm.x[1] - nm.x[0]).abs());
        }
        eprintln!(
            "peak drift {peak_drift:.3} m, worst |R|/s_f {worst_residual:.2e} \
             ({stalls} steps a residual test could not accept), worst iterations {worst_iterations}"
        );
        assert!(
            peak_drift > 0.3,
            "the storey must be far beyond d2: {peak_drift}"
        );
        assert!(
            stalls > 0,
            "round-off should defeat a 1e-10 residual test somewhere (worst {worst_residual:.2e})"
        );
        // ... while the accepted states are converged to round-off (ε 4/Δt² M ‖x‖ / s_f ≈ 2e-9
        // here).
        assert!(worst_residual < 1e-7, "{worst_residual:.2e}");
        // Newton still converges quickly: at most a few iterations a step, never halved.
        assert!(worst_iterations <= 10, "{worst_iterations}");
    }

    #[test]
    fn converged_steps_are_accurate() {
        // The accepted states agree with a run at a 1000× tighter tolerance: the test stops
        // Newton at a converged state, not at an arbitrary one.
        let (spec, dt, ground) = large_response();
        let loose = simulate(&spec, NewmarkOptions::default(), dt, &ground, None).unwrap();
        let tight = NewmarkOptions {
            tolerance: 1e-13,
            ..NewmarkOptions::default()
        };
        let tight = simulate(&spec, tight, dt, &ground, None).unwrap();
        let peak = loose.x.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
        let diff = loose
            .x
            .iter()
            .zip(&tight.x)
            .map(|(a, b)| (a[1] - b[1]).abs())
            .fold(0.0, f64::max);
        eprintln!("max |x1(1e-10) - x1(1e-13)| = {diff:.2e} m on a peak of {peak:.3} m");
        assert!(diff < 1e-9 * peak, "{diff} m");
    }

    #[test]
    fn a_stalled_step_is_halved() {
        // With a cap of 2 iterations, the full step cannot converge where a law changes branch
        // (Newton needs a third iteration there); halving lets it through.
        let (spec, dt, ground) = large_response();
        let opts = NewmarkOptions {
            max_iterations: 2,
            max_halvings: 0,
            ..NewmarkOptions::default()
        };
        assert!(matches!(
            simulate(&spec, opts, dt, &ground, None),
            Err(StructureError::NoConvergence { .. })
        ));
        let opts = NewmarkOptions {
            max_iterations: 2,
            max_halvings: 8,
            ..NewmarkOptions::default()
        };
        let halved = simulate(&spec, opts, dt, &ground, None).unwrap();
        let full = simulate(&spec, NewmarkOptions::default(), dt, &ground, None).unwrap();
        let peak = full.x.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
        let diff = halved
            .x
            .iter()
            .zip(&full.x)
            .map(|(a, b)| (a[1] - b[1]).abs())
            .fold(0.0, f64::max);
        eprintln!("halved vs full steps: max |Δx1| = {diff:.2e} m on {peak:.3} m");
        // The halved steps are a finer Newmark discretisation of a few steps: the responses
        // differ by the scheme's O(Δt²) error at those steps only.
        assert!(diff < 1e-3 * peak, "{diff}");
    }
}
