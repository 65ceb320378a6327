//! Implicit Newmark (average acceleration) with Newton–Raphson iterations, for offline
//! references: one implementation, [`ImplicitNewmark`], on any storage of the matrices through
//! the [`Operators`] seam (the shear building's tridiagonal matrices, the matrix form's banded
//! or small dense ones), and its offline run, [`simulate_newmark`].

use super::Operators;
use crate::error::StructureError;
use crate::simulate::{PartialResponse, Response};
use serde::{Deserialize, Serialize};

/// Standard gravity (m/s²), for the structure's displacement scale.
pub(crate) const G: f64 = 9.806_65;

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
/// Each step solves `R(x) = p_{k+1} - M a(x) - C v(x) - r_s(x) = 0`, with
/// `a = 4/Δt² (x - x_k - Δt v_k) - a_k`, `v = v_k + Δt/2 (a_k + a)` and `r_s` the static
/// internal forces (linear part and laws), by Newton–Raphson from `x = x_k` with the consistent
/// tangent `K_eff = 4/Δt² M + 2/Δt C + K_t` (`K_t` from each law's `trial` tangent, assembled
/// and factorised in the storage's own matrices every iteration, allocating nothing):
/// `Δx = K_eff⁻¹ R(x)`, `x ← x + Δx`.
///
/// **Convergence test** (OpenSees' `NormDispIncr` and `EnergyIncr`, made relative so that
/// round-off can always meet them): after each update,
///
/// * `‖Δx‖∞ ≤ tol · s_x` (displacement increment) and
/// * `½ |Δxᵀ R| ≤ tol² · ½ k_s s_x²` (energy increment),
///
/// where `s_x = max(‖x‖∞, ‖x_k‖∞, d_g)` is the step's displacement scale, `d_g` the structure's
/// size ([`Operators::displacement_scale`], its static displacement under a 1 g lateral load),
/// and `k_s = max_j (4/Δt² M_jj + 2/Δt C_jj + K0_jj)` the effective stiffness scale, so that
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
/// convergence (Newton can cycle at the kinks of piecewise-linear laws), or when the tangent is
/// not positive definite, the iterations continue with the initial-stiffness tangent (modified
/// Newton, OpenSees' `ModifiedNewton -initial`: it converges for softening laws; its factor is
/// computed once per step length); at the cap the step is halved (loads interpolated linearly,
/// the laws committed at the half step), recursively up to `max_halvings` times; only then does
/// it return [`StructureError::NoConvergence`]. A non-finite residual or increment is
/// [`StructureError::Diverged`].
///
/// # Reference
/// Newmark N. M. (1959), *A method of computation for structural dynamics*, J. Eng. Mech. Div.
/// ASCE 85(EM3), 67–94; Bathe K.-J. (1996), *Finite Element Procedures*, §8.4 (convergence
/// criteria: displacement and energy), §9.2.4 and §9.5; McKenna F., Fenves G. L., Scott M. H.
/// (2000), *Open System for Earthquake Engineering Simulation* (OpenSees), the `test
/// NormDispIncr`/`EnergyIncr` convergence tests and the step-halving of its
/// `VariableTransient`/user scripts.
#[derive(Debug, Clone)]
pub(crate) struct ImplicitNewmark<S: Operators> {
    pub b: S,
    dt: f64,
    opts: NewmarkOptions,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    pub hforce: Vec<f64>,
    /// Static internal forces `r_s(x)`, loads, residual, `C v` and `M a`.
    fs: Vec<f64>,
    p: Vec<f64>,
    r: Vec<f64>,
    cv: Vec<f64>,
    ma: Vec<f64>,
    /// The (sub-)step's start `x_k`, `v_k`, `a_k`, and the iterate `x`, `a(x)`, `v(x)`, `Δx`.
    x_k: Vec<f64>,
    v_k: Vec<f64>,
    a_k: Vec<f64>,
    x_it: Vec<f64>,
    a_it: Vec<f64>,
    v_it: Vec<f64>,
    dx: Vec<f64>,
    /// Tangent `K_t`, effective tangent and its factor (storage reused every iteration).
    kt: S::Matrix,
    k_eff: S::Matrix,
    k_eff_factor: S::Factor,
    /// Per step length `h = Δt / 2^level`, `level = 0..=max_halvings`: the factor of
    /// `4/h² M + 2/h C + K0` and `k_s`, computed when a step is first halved to that level.
    levels: Vec<Option<Level<S::Factor>>>,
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

/// The initial-stiffness factor and the stiffness scale of one step length.
#[derive(Debug, Clone)]
struct Level<F> {
    initial: F,
    k_s: f64,
}

/// A (sub-)step that did not converge within the cap.
struct Stall {
    iterations: usize,
    increment: f64,
}

impl<S: Operators> ImplicitNewmark<S> {
    pub fn new(
        b: S,
        dt: f64,
        opts: NewmarkOptions,
        x0: &[f64],
        v0: &[f64],
    ) -> Result<Self, StructureError> {
        opts.validate()?;
        let n = b.dofs();
        let e = b.elements();
        let first = level_for(&b, dt, 0)?;
        let size = b.displacement_scale();
        let mut levels = vec![None; opts.max_halvings + 1];
        let k_eff_factor = first.initial.clone();
        levels[0] = Some(first);
        Ok(ImplicitNewmark {
            kt: b.combination(0.0, 0.0, 1.0),
            k_eff: b.combination(1.0, 1.0, 1.0),
            k_eff_factor,
            b,
            dt,
            opts,
            x: x0.to_vec(),
            v: v0.to_vec(),
            a: vec![0.0; n],
            hforce: vec![0.0; e],
            fs: vec![0.0; n],
            p: vec![0.0; n],
            r: vec![0.0; n],
            cv: vec![0.0; n],
            ma: vec![0.0; n],
            x_k: vec![0.0; n],
            v_k: vec![0.0; n],
            a_k: vec![0.0; n],
            x_it: vec![0.0; n],
            a_it: vec![0.0; n],
            v_it: vec![0.0; n],
            dx: vec![0.0; n],
            levels,
            size,
            last_load: (0.0, 0.0),
            iterations: 0,
            halvings: 0,
            accepted_relative_residual: 0.0,
        })
    }

    /// `p = ground_load·d̈ + e_i f_ext`.
    fn load(&mut self, ground_acc: f64, f_ext: f64) {
        for (pj, gj) in self.p.iter_mut().zip(self.b.ground_load()) {
            *pj = gj * ground_acc;
        }
        self.p[self.b.interface()] += f_ext;
    }

    /// Initial acceleration from the equation of motion at t_0, `M a_0 = p_0 - C v_0 - r_s(x_0)`
    /// (the laws loaded to `x_0` and committed).
    pub fn start(&mut self, ground_acc: f64, f_ext: f64) {
        self.b
            .trial_static(&self.x, &mut self.fs, &mut self.kt, &mut self.hforce);
        self.b.commit_laws();
        self.load(ground_acc, f_ext);
        self.b.damping_product(&self.v, &mut self.cv);
        for j in 0..self.x.len() {
            self.a[j] = self.p[j] - self.fs[j] - self.cv[j];
        }
        self.b.mass_solve(&mut self.a);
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
        self.load(to.0, to.1);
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
        let c2 = 2.0 / h;
        let tol = self.opts.tolerance;
        if self.levels[level].is_none() {
            self.levels[level] = Some(level_for(&self.b, self.dt, level)?);
        }
        let k_s = self.levels[level].as_ref().map_or(0.0, |l| l.k_s);
        self.x_k.copy_from_slice(&self.x);
        self.v_k.copy_from_slice(&self.v);
        self.a_k.copy_from_slice(&self.a);
        self.x_it.copy_from_slice(&self.x);
        let x_k_norm = norm_inf(&self.x_k);
        let mut increment = f64::INFINITY;
        for it in 0..self.opts.max_iterations {
            for j in 0..n {
                self.a_it[j] = c4 * (self.x_it[j] - self.x_k[j] - h * self.v_k[j]) - self.a_k[j];
                self.v_it[j] = self.v_k[j] + 0.5 * h * (self.a_k[j] + self.a_it[j]);
            }
            self.b.revert_laws();
            self.b
                .trial_static(&self.x_it, &mut self.fs, &mut self.kt, &mut self.hforce);
            self.b.damping_product(&self.v_it, &mut self.cv);
            self.b.mass_product(&self.a_it, &mut self.ma);
            let mut res = 0.0_f64;
            for j in 0..n {
                self.r[j] = self.p[j] - self.ma[j] - self.cv[j] - self.fs[j];
                res = res.max(self.r[j].abs());
            }
            if !res.is_finite() {
                self.b.revert_laws();
                return Err(self.diverged(k));
            }
            self.dx.copy_from_slice(&self.r);
            self.solve(level, it, c4, c2);
            for j in 0..n {
                self.x_it[j] += self.dx[j];
            }
            let s_x = norm_inf(&self.x_it).max(x_k_norm).max(self.size);
            let energy = 0.5
                * self
                    .dx
                    .iter()
                    .zip(&self.r)
                    .map(|(d, r)| d * r)
                    .sum::<f64>()
                    .abs();
            increment = norm_inf(&self.dx) / s_x;
            if !increment.is_finite() {
                self.b.revert_laws();
                return Err(self.diverged(k));
            }
            if increment <= tol && energy <= tol * tol * 0.5 * k_s * s_x * s_x {
                self.accept(h);
                return Ok(Ok(it + 1));
            }
        }
        self.b.revert_laws();
        Ok(Err(Stall {
            iterations: self.opts.max_iterations,
            increment,
        }))
    }

    /// `dx ← K⁻¹ dx` with the consistent tangent `K_t + c2 C + c4 M` for the first half of the
    /// cap, then (or when the tangent is not positive definite) with the initial stiffness.
    fn solve(&mut self, level: usize, it: usize, c4: f64, c2: f64) {
        if it < self.opts.max_iterations / 2 {
            self.b.effective_tangent(&self.kt, c4, c2, &mut self.k_eff);
            if self.b.refactor(&self.k_eff, &mut self.k_eff_factor) {
                S::solve(&self.k_eff_factor, &mut self.dx);
                return;
            }
        }
        let l = self.levels[level]
            .as_ref()
            .expect("the level's factor is computed before its Newton iterations");
        S::solve(&l.initial, &mut self.dx);
    }

    /// Make the iterate the new state: kinematics, the laws' trial at it, commit.
    fn accept(&mut self, h: f64) {
        let c4 = 4.0 / (h * h);
        for j in 0..self.x.len() {
            self.a[j] = c4 * (self.x_it[j] - self.x_k[j] - h * self.v_k[j]) - self.a_k[j];
            self.v[j] = self.v_k[j] + 0.5 * h * (self.a_k[j] + self.a[j]);
        }
        self.b.revert_laws();
        self.b
            .trial_static(&self.x_it, &mut self.fs, &mut self.kt, &mut self.hforce);
        self.b.commit_laws();
        self.b.damping_product(&self.v, &mut self.cv);
        self.b.mass_product(&self.a, &mut self.ma);
        let (mut res, mut s_f) = (0.0_f64, 0.0_f64);
        for j in 0..self.x.len() {
            let (ma, cv, fs) = (self.ma[j], self.cv[j], self.fs[j]);
            res = res.max((self.p[j] - ma - cv - fs).abs());
            s_f = s_f
                .max(self.p[j].abs())
                .max(ma.abs())
                .max(cv.abs())
                .max(fs.abs());
        }
        self.accepted_relative_residual = if s_f > 0.0 { res / s_f } else { 0.0 };
        self.x.copy_from_slice(&self.x_it);
    }

    fn diverged(&self, k: usize) -> StructureError {
        StructureError::Diverged {
            step: k,
            time: k as f64 * self.dt,
        }
    }
}

/// The factor of `4/h² M + 2/h C + K0` and `k_s` for `h = Δt / 2^level`.
fn level_for<S: Operators>(
    b: &S,
    dt: f64,
    level: usize,
) -> Result<Level<S::Factor>, StructureError> {
    let h = dt / f64::powi(2.0, level as i32);
    let (c4, c2) = (4.0 / (h * h), 2.0 / h);
    let initial = b.factor(&b.combination(c4, c2, 1.0)).ok_or_else(|| {
        StructureError::invalid("", "4/dt^2 M + 2/dt C + K0 is not positive definite")
    })?;
    Ok(Level {
        initial,
        k_s: b.effective_diagonal_max(c4, c2),
    })
}

pub(crate) fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Offline run of implicit Newmark on the built structure `b` from `x0`, `v0`: every channel at
/// every sample, up to a failure (no convergence, divergence), which is returned with the
/// samples before it.
pub(crate) fn simulate_newmark<S: Operators>(
    b: S,
    opts: NewmarkOptions,
    run: &crate::simulate::Run<'_>,
) -> Result<PartialResponse, StructureError> {
    let dt = run.dt;
    super::check_initial_state(b.dofs(), run.x0, run.v0)?;
    let mut nm = ImplicitNewmark::new(b, dt, opts, run.x0, run.v0)?;
    let e = nm.b.elements();
    let (mut drift, mut sf) = (vec![0.0; e], vec![0.0; e]);
    let mut out = Response::with_capacity(dt, run.ground_acc.len());
    for (k, &ag) in run.ground_acc.iter().enumerate() {
        if k == 0 {
            nm.start(ag, run.force_at(0));
        } else if let Err(e) = nm.step(k, ag, run.force_at(k)) {
            return Ok(PartialResponse {
                response: out,
                failure: Some(e),
            });
        }
        if nm.x.iter().any(|v| !v.is_finite()) {
            return Ok(PartialResponse {
                response: out,
                failure: Some(StructureError::Diverged {
                    step: k,
                    time: k as f64 * dt,
                }),
            });
        }
        nm.b.drifts(&nm.x, &mut drift);
        nm.b.element_forces(&nm.v, &nm.hforce, &mut sf);
        out.x.push(nm.x.clone());
        out.v.push(nm.v.clone());
        out.a.push(nm.a.clone());
        out.drift.push(drift.clone());
        out.storey_force.push(sf.clone());
        out.hysteretic_force.push(nm.hforce.clone());
        out.iterations.push(nm.iterations);
    }
    Ok(PartialResponse {
        response: out,
        failure: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::building::ShearBuildingSpec;
    use crate::model::ShearBuilding;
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
