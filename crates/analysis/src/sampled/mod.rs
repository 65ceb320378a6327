//! The sampled loop as it runs at 1 kHz: z-domain poles and the sampled critical delay.
//!
//! The continuous analysis idealises the controller and the numerical substructure as continuous
//! systems. The test runs them at the sample time T: the rig holds each command, delays it by τ
//! (any τ, not only multiples of T) and interpolates it ([`rig`]); the numerical substructure is
//! an explicit integrator ([`integrator`]); the controllers are Tustin filters ([`controller`]).
//! Composed in the engine's order (measure, complete, control, advance), one sample is a linear
//! map of the closed-loop state
//!
//! ```text
//!   ξ = [rig state z | commands u[k−1], …, u[k−H] | integrator state ν | controller state c],
//!   ξ[k+1] = Φ_cl ξ[k] + Γ_cl d̈[k],
//! ```
//!
//! built here column by column by applying one sample to unit vectors (every operation is linear,
//! so this is exact up to rounding). The loop is stable when every eigenvalue of `Φ_cl` lies inside
//! the unit circle; `s = ln(z)/T` gives the equivalent continuous poles. The sensors' noise
//! enters as two more inputs, where the controller reads `x_p` and the numerical substructure
//! reads `f_p`; the command's response to it is an H2 norm ([`noise`]). Nothing is cancelled: the
//! free–free substructure's double integrator, the controllers' hidden modes, the block-form
//! NLSC's Tustin differentiator pole at `z = −1` are all eigenvalues. The tests check the model
//! against the engine running the real controller, integrator and virtual rig, sample by sample.
//!
//! # Reference
//! Franklin, G. F., Powell, J. D., Workman, M. L. (1998), *Digital Control of Dynamic Systems*,
//! 3rd ed., ch. 4 and 6 (sampled-data systems, z-plane stability); Åström, K. J., Wittenmark, B.
//! (1997), *Computer-Controlled Systems*, 3rd ed., ch. 2 (sampling with time delays).

pub mod controller;
pub mod integrator;
pub mod margins;
pub mod noise;
pub mod rig;
pub mod tracking;

use std::f64::consts::PI;

use dss::TestConfig;
use dss::controller::HsCompensation;
use dss::design::Design;
use dss_lti::{Discrete, Ss};
use dss_structure::IntegratorSpec;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::error::{AnalysisError, Result};
use crate::loops::SchemeKind;
use crate::models::TrueSubstructures;

use controller::{ControllerDiscrete, Inputs};
use integrator::IntegratorDiscrete;
use rig::RigDiscrete;

/// The outputs of the sampled model, in this order.
pub const OUTPUTS: [&str; 5] = ["x_n_m", "x_p_m", "u_m", "e_m", "f_p_N"];

/// The closed sampled loop.
#[derive(Debug, Clone)]
pub struct SampledLoop {
    /// The scheme.
    pub kind: SchemeKind,
    /// The closed loop: state matrix `Φ_cl`, input matrix `Γ_cl` (from the ground
    /// acceleration), outputs [`OUTPUTS`].
    pub sys: Ss<Discrete>,
    /// State sizes: rig, command history, integrator, controller.
    pub layout: [usize; 4],
    /// The same loop broken at the command into the rig.
    pub open: OpenLoop,
    /// The closed loop from the sensors' noise to the command: `Φ_cl`, inputs the noise added to
    /// the measured `x_p` (m, where the controller reads it) and to the measured `f_p` (N, where
    /// the numerical substructure reads it), output `u` (m) ([`noise`]).
    pub noise: Ss<Discrete>,
}

/// The sampled loop broken at the command into the rig (the actuator's input, where the continuous
/// analysis's loop gain `L = p₁e^{−sτ}/p₀` acts):
///
/// ```text
///   ξ[k+1] = A ξ[k] + B v[k],   u[k] = C ξ[k],
/// ```
///
/// `v` the command the rig receives, `u` the controller's. `v = u` closes the loop
/// (`Φ_cl = A + B C`); `v = k u` multiplies the loop gain by `k`; the loop gain in the usual
/// negative-feedback sign is `L(z) = −C (zI − A)⁻¹ B`.
#[derive(Debug, Clone)]
pub struct OpenLoop {
    /// The model from `v` to `u` (SISO, no feed-through).
    pub ss: Ss<Discrete>,
}

impl OpenLoop {
    /// The loop from `A` (n×n), `B` (from `v`) and `C` (the controller's command, as a column)
    /// at sample time `ts` (s).
    pub fn new(a: DMatrix<f64>, b: &DVector<f64>, c: &DVector<f64>, ts: f64) -> Result<Self> {
        let n = a.nrows();
        let ss = Ss::new(
            a,
            DMatrix::from_column_slice(n, 1, b.as_slice()),
            DMatrix::from_row_slice(1, n, c.as_slice()),
            DMatrix::zeros(1, 1),
            Discrete::new(ts)?,
        )?;
        Ok(OpenLoop { ss })
    }

    /// `A`.
    pub fn a(&self) -> &DMatrix<f64> {
        self.ss.a()
    }

    /// `B` (from `v`).
    pub fn b(&self) -> DVector<f64> {
        self.ss.b().column(0).into_owned()
    }

    /// `C` (the controller's command), as a column.
    pub fn c(&self) -> DVector<f64> {
        self.ss.c().row(0).transpose()
    }

    /// Sample time (s).
    pub fn ts(&self) -> f64 {
        self.ss.ts()
    }

    /// The closed loop with the loop gain multiplied by `k`: `A + k B C`.
    pub fn closed(&self, k: f64) -> DMatrix<f64> {
        self.ss.a() + self.ss.b() * self.ss.c() * k
    }
}

struct Parts {
    rig: RigDiscrete,
    integ: IntegratorDiscrete,
    ctrl: ControllerDiscrete,
    hist: usize,
}

impl Parts {
    fn order(&self) -> usize {
        self.rig.order() + self.hist + self.integ.order() + self.ctrl.order()
    }

    /// One sample: next state and the outputs. `drive`: the command the rig receives (`None`: the
    /// controller's own `u`, the closed loop; `Some(v)`: the loop broken at the command).
    /// `noise`: what the sensors add to the measured `[x_p, f_p]` (m, N), read by the controller
    /// and by the numerical substructure; the outputs are the true `x_p`, `e` and `f_p`.
    fn step(
        &self,
        xi: &DVector<f64>,
        ground: f64,
        drive: Option<f64>,
        noise: [f64; 2],
    ) -> (DVector<f64>, [f64; 5]) {
        let nr = self.rig.order();
        let nh = self.hist;
        let nn = self.integ.order();
        let nc = self.ctrl.order();
        let z = xi.rows(0, nr).into_owned();
        let hist: Vec<f64> = xi.rows(nr, nh).iter().copied().collect();
        let nu = xi.rows(nr + nh, nn).into_owned();
        let c: Vec<f64> = xi.rows(nr + nh + nn, nc).iter().copied().collect();
        let (x_p, f_p) = self.rig.measure(&z, &hist);
        let done = self.integ.complete(&nu, -(f_p + noise[1]), ground);
        let i = self.integ.interface();
        let x = self.integ.x(&nu);
        let inputs = Inputs {
            ground,
            x_n: x[i],
            v_n: done.v[i],
            a_n: done.a[i],
            x_p: x_p + noise[0],
        };
        let (u, c_next) = self.ctrl.step(&c, &inputs);
        let v = drive.unwrap_or(u);
        let nu_next = self.integ.advance(&nu, &done);
        let z_next = self.rig.advance(&z, v, &hist);
        let mut next = DVector::zeros(self.order());
        next.rows_mut(0, nr).copy_from(&z_next);
        if nh > 0 {
            next[nr] = v;
            for m in 1..nh {
                next[nr + m] = hist[m - 1];
            }
        }
        next.rows_mut(nr + nh, nn).copy_from(&nu_next);
        for (j, v) in c_next.iter().enumerate() {
            next[nr + nh + nn + j] = *v;
        }
        (next, [inputs.x_n, x_p, u, inputs.x_n - x_p, f_p])
    }
}

impl SampledLoop {
    /// The sampled loop of `kind` with the true substructures `truth` (its delay), the design and
    /// the integrator of the description.
    pub fn new(
        kind: SchemeKind,
        truth: &TrueSubstructures,
        design: Option<&Design>,
        hs: &HsCompensation,
        integrator: &IntegratorSpec,
    ) -> Result<Self> {
        Self::with_delay(kind, truth, design, hs, integrator, truth.delay)
    }

    /// As [`SampledLoop::new`] with another rig delay `tau` (s).
    pub fn with_delay(
        kind: SchemeKind,
        truth: &TrueSubstructures,
        design: Option<&Design>,
        hs: &HsCompensation,
        integrator: &IntegratorSpec,
        tau: f64,
    ) -> Result<Self> {
        let ts = truth.sample_time;
        let rig = RigDiscrete::new(&truth.plant, ts, tau, truth.interpolation)?;
        let integ = IntegratorDiscrete::new(&truth.numerical, integrator, ts)?;
        let ctrl = ControllerDiscrete::new(kind, design, hs, ts)?;
        let parts = Parts {
            hist: rig.depth,
            rig,
            integ,
            ctrl,
        };
        let n = parts.order();
        let mut phi = DMatrix::zeros(n, n);
        let mut c = DMatrix::zeros(OUTPUTS.len(), n);
        let mut open_a = DMatrix::zeros(n, n);
        for j in 0..n {
            let mut e = DVector::zeros(n);
            e[j] = 1.0;
            let (next, y) = parts.step(&e, 0.0, None, [0.0; 2]);
            phi.set_column(j, &next);
            for (r, v) in y.iter().enumerate() {
                c[(r, j)] = *v;
            }
            open_a.set_column(j, &parts.step(&e, 0.0, Some(0.0), [0.0; 2]).0);
        }
        let (gamma, y) = parts.step(&DVector::zeros(n), 1.0, None, [0.0; 2]);
        if phi.iter().chain(gamma.iter()).any(|v| !v.is_finite()) {
            return Err(AnalysisError::Numerical(format!(
                "the sampled {} loop has non-finite coefficients",
                kind.name()
            )));
        }
        let open_b = parts.step(&DVector::zeros(n), 0.0, Some(1.0), [0.0; 2]).0;
        let open = OpenLoop::new(open_a, &open_b, &c.row(2).transpose(), ts)?;
        // The sensors' noise: one column per sensor, into the next state and the command.
        let mut noise_b = DMatrix::zeros(n, 2);
        let mut noise_d = DMatrix::zeros(1, 2);
        for s in 0..2 {
            let mut w = [0.0; 2];
            w[s] = 1.0;
            let (next, y) = parts.step(&DVector::zeros(n), 0.0, None, w);
            noise_b.set_column(s, &next);
            noise_d[(0, s)] = y[2];
        }
        let noise = Ss::new(
            phi.clone(),
            noise_b,
            c.rows(2, 1).into_owned(),
            noise_d,
            Discrete::new(ts)?,
        )?;
        let sys = Ss::new(
            phi,
            DMatrix::from_column_slice(n, 1, gamma.as_slice()),
            c,
            DMatrix::from_column_slice(OUTPUTS.len(), 1, &y),
            Discrete::new(ts)?,
        )?;
        Ok(SampledLoop {
            kind,
            sys,
            layout: [
                parts.rig.order(),
                parts.hist,
                parts.integ.order(),
                parts.ctrl.order(),
            ],
            open,
            noise,
        })
    }

    /// `Φ_cl`.
    pub fn phi(&self) -> &DMatrix<f64> {
        self.sys.a()
    }

    /// Sample time (s).
    pub fn ts(&self) -> f64 {
        self.sys.ts()
    }

    /// The eigenvalues of `Φ_cl`, largest modulus first.
    pub fn poles_z(&self) -> Result<Vec<Complex64>> {
        let mut p = crate::pade::eigenvalues(self.phi())?;
        p.sort_by(|a, b| {
            b.norm()
                .total_cmp(&a.norm())
                .then(a.im.abs().total_cmp(&b.im.abs()))
                .then(b.im.total_cmp(&a.im))
        });
        Ok(p)
    }

    /// Simulate from rest under the ground acceleration `ground` (m/s², one per sample); rows of
    /// [`OUTPUTS`].
    pub fn simulate(&self, ground: &[f64]) -> Vec<[f64; 5]> {
        let n = self.sys.n_states();
        let (phi, gamma) = (self.sys.a(), self.sys.b().column(0));
        let (c, d) = (self.sys.c(), self.sys.d().column(0));
        let mut xi = DVector::zeros(n);
        ground
            .iter()
            .map(|&g| {
                let y = c * &xi + d * g;
                xi = phi * &xi + gamma * g;
                [y[0], y[1], y[2], y[3], y[4]]
            })
            .collect()
    }
}

/// `s = ln(z)/T`.
pub fn z_to_s(z: Complex64, ts: f64) -> Complex64 {
    if z.norm() == 0.0 {
        return Complex64::new(f64::NEG_INFINITY, 0.0);
    }
    z.ln() / ts
}

/// Stability of a set of discrete poles: the spectral radius and whether it exceeds `1 + tol`.
pub fn spectral_radius(poles: &[Complex64]) -> f64 {
    poles.iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// Tolerance on `|z| − 1` below which an eigenvalue counts as on the unit circle.
pub const UNIT_CIRCLE_TOL: f64 = 1e-9;

/// Eigenvalues closer to each other than this form a cluster, judged by its mean
/// ([`judged_moduli`]).
pub const CLUSTER_TOL: f64 = 1e-6;

/// The modulus by which each eigenvalue is judged against the unit circle, in the order given:
/// its own `|z|`, or, where it lies within [`CLUSTER_TOL`] of others (transitively), the modulus
/// of the cluster's mean. A multiple eigenvalue in a Jordan block — a controller's double
/// integrator at `z = 1`, a double closed-loop pole the design puts there — is computed as a
/// cluster split by round-off of the order of `ε^{1/m}` (`1.5e-8` for a double one), some members
/// outside the circle by far more than [`UNIT_CIRCLE_TOL`]; the mean of a cluster is as well
/// conditioned as a simple eigenvalue (Kato; Golub & Van Loan §7.2), so it is what decides.
pub fn judged_moduli(poles: &[Complex64]) -> Vec<f64> {
    let n = poles.len();
    // Single-linkage clusters by union–find.
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for i in 0..n {
        for j in i + 1..n {
            if (poles[i] - poles[j]).norm() <= CLUSTER_TOL {
                let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
                if ri != rj {
                    parent[ri] = rj;
                }
            }
        }
    }
    let mut sum = vec![Complex64::new(0.0, 0.0); n];
    let mut count = vec![0usize; n];
    for (i, z) in poles.iter().enumerate() {
        let r = root(&mut parent, i);
        sum[r] += z;
        count[r] += 1;
    }
    (0..n)
        .map(|i| {
            let r = root(&mut parent, i);
            (sum[r] / count[r] as f64).norm()
        })
        .collect()
}

/// The largest of [`judged_moduli`] (0 without eigenvalues): the spectral radius the verdicts use.
pub fn judged_radius(poles: &[Complex64]) -> f64 {
    judged_moduli(poles).into_iter().fold(0.0, f64::max)
}

/// The loop's modes split into those the loop moves and those it does not: the minimal
/// realisation of the loop broken at the command ([`dss_lti::Ss::minreal`]) and the eigenvalues
/// of its hidden modes (the modes the command does not reach or the controller's command does
/// not see). Closing the loop with any gain `k` keeps the hidden eigenvalues and moves only
/// the minimal part's, so margins are searched on the minimal part, and the hidden modes are
/// judged once, from their own block (where round-off does not couple them to the loop's).
#[derive(Debug, Clone)]
pub struct LoopModes {
    /// The minimal part of the open loop.
    pub minimal: OpenLoop,
    /// Eigenvalues of the hidden modes (z-domain).
    pub hidden: Vec<Complex64>,
    /// Eigenvalues (of the minimal part closed at `k = 1`) of modes on the unit circle (within
    /// [`CANCELLED_TOL`]) that the minimal realisation at [`dss_lti::MINREAL_TOL`] keeps but
    /// whose residues in the loop are of round-off ([`LoopModes::of`]): not moved by the loop
    /// gain, not seen in the command; judged on the circle (bounded, not decaying). Only a
    /// cluster whose mean lies on the circle within its round-off spread is tested: a mode
    /// clearly inside or outside decays or grows whether or not the loop moves it, and stays
    /// among the moved ones.
    pub cancelled: Vec<Complex64>,
}

/// How far from the unit circle (`||z| − 1|`) a mode of the minimal part may be computed to be
/// tested as a cancelled marginal mode, and how close near-circle modes must be to form one
/// cluster ([`LoopModes::of`]): the block-form NLSC's double eigenvalue at `z = 1` (`K_e`'s and
/// `K_σ̈`'s double integrators) comes out of the eigenvalue solver as `1 ± 1e-7 … 1e-5`.
pub const CANCELLED_TOL: f64 = 1e-4;

/// The largest share of the closed loop's response (command to command) on a circle around a
/// near-circle cluster that the cluster's own principal part may have for the cluster to count
/// as cancelled ([`LoopModes::of`]): 1e-6.
pub const CANCELLED_SHARE: f64 = 1e-6;

/// Points on the circle around a cluster ([`LoopModes::of`]).
const CONTOUR_POINTS: usize = 16;

/// The largest radius of the circle around a cluster ([`LoopModes::of`]).
const CONTOUR_MAX: f64 = 0.1;

/// `(A, B, C)` after the diagonal similarity of powers of two that balances `A`
/// ([`dss_lti::balance_matrix`]; exact): `D⁻¹AD`, `D⁻¹B`, `CD`, the same transfer function with
/// the round-off of a solve relative to comparable entries ([`margins::FreqResponse`],
/// [`cancelled_clusters`]).
pub(crate) fn balanced(
    mut a: DMatrix<f64>,
    b: &DVector<f64>,
    c: &DVector<f64>,
) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let d = dss_lti::balance_matrix(&mut a);
    let b = DVector::from_iterator(d.len(), b.iter().zip(&d).map(|(b, d)| b / d));
    let c = DVector::from_iterator(d.len(), c.iter().zip(&d).map(|(c, d)| c * d));
    (a, b, c)
}

/// The clusters of the eigenvalues of `m` closed at `k = 1` within [`CANCELLED_TOL`] of the unit
/// circle whose residues in the closed loop from the command into the rig to the controller's
/// command are of round-off (their principal part on a circle around them is at most
/// [`CANCELLED_SHARE`] of the response there); their eigenvalues.
///
/// The closed loop's transfer function `T(z) = C (zI − A_cl)⁻¹ B` around a cluster centred at
/// `c` is `Σ_q R_q/(z − c)^{q+1}` (the cluster's principal part) plus a part analytic there; on
/// the circle `z_j = c + ρ e^{2πij/N}` (`ρ` a quarter of the distance to the nearest other
/// eigenvalue, at most [`CONTOUR_MAX`], and at least four times the cluster's spread: the widest
/// circle keeps the round-off of the response, amplified by `1/ρ^{q+1}` in the moments, small)
/// the mean of `T(z_j)(z_j − c)^{q+1}` is `R_q`
/// (the analytic part averages out), so `Σ_q |R_q|/ρ^{q+1}`, `q` below the cluster's size, is
/// what the cluster adds to `|T|` there.
fn cancelled_clusters(m: &OpenLoop) -> Result<Vec<Complex64>> {
    let a = m.closed(1.0);
    let poles = crate::pade::eigenvalues(&a)?;
    let near: Vec<usize> = (0..poles.len())
        .filter(|&i| (poles[i].norm() - 1.0).abs() <= CANCELLED_TOL)
        .collect();
    if near.is_empty() {
        return Ok(Vec::new());
    }
    // Single-linkage clusters of the near-circle eigenvalues.
    let mut label: Vec<usize> = (0..near.len()).collect();
    for i in 0..near.len() {
        for j in 0..i {
            if (poles[near[i]] - poles[near[j]]).norm() <= CANCELLED_TOL {
                let (from, to) = (label[i], label[j]);
                for l in label.iter_mut() {
                    if *l == from {
                        *l = to;
                    }
                }
            }
        }
    }
    // The clusters that can be cancelled marginal modes, with their contours.
    let mut labels = label.clone();
    labels.sort_unstable();
    labels.dedup();
    let mut candidates = Vec::new();
    for l in labels {
        let members: Vec<usize> = (0..near.len())
            .filter(|&i| label[i] == l)
            .map(|i| near[i])
            .collect();
        let centre = members.iter().map(|&i| poles[i]).sum::<Complex64>() / members.len() as f64;
        let spread = members
            .iter()
            .map(|&i| (poles[i] - centre).norm())
            .fold(0.0_f64, f64::max);
        // Only a cluster on the circle within its spread (the mean of a cluster is as well
        // conditioned as a simple eigenvalue) can be a cancelled marginal mode: one whose mean
        // lies farther inside (or outside) decays (or grows) whether or not the loop moves it,
        // so being cancelled would change no verdict and no margin. Judged on the circle, the
        // lightly damped modes of an emulated structure that LSC's loop cancels (|z| = 1 − 4e-5
        // for ζω = 0.04 1/s at 1 ms) read "bounded but not decaying"; and they are most of the
        // near-circle modes at fine sample times, 16 dense solves each.
        if (centre.norm() - 1.0).abs() > spread + UNIT_CIRCLE_TOL {
            continue;
        }
        let others = (0..poles.len())
            .filter(|i| !members.contains(i))
            .map(|i| (poles[i] - centre).norm())
            .fold(f64::INFINITY, f64::min);
        // As wide as the other eigenvalues allow: round-off in the response grows as 1/ρ^{q+1} in
        // the moments, while the trapezoidal rule's aliasing of the analytic part is of order
        // (ρ/d)^N = 4^-16 ≈ 2e-10 of it (d the distance to the nearest other eigenvalue).
        let rho = (others / 4.0).min(CONTOUR_MAX);
        if rho >= 4.0 * spread && rho > 1e-7 {
            candidates.push((members, centre, rho));
        }
    }
    if candidates.is_empty() {
        return Ok(Vec::new());
    }
    // The closed loop balanced (exact), its response by a dense LU at each point: near a
    // cancelled pair this keeps the pair's round-off residue 10 times smaller than without the
    // balancing, and 100 to 1000 times smaller than a Hessenberg reduction of the loop does (whose
    // own round-off perturbs the nearly defective pair; the benchmark's case 2 NLSC at β = 10 1/s:
    // 3e-8, 3e-7 and 1e-5 of the response).
    let n = a.nrows();
    let (ab, b, c) = balanced(a, &m.b(), &m.c());
    let complex = |v: &f64| Complex64::new(*v, 0.0);
    let (ac, b, c) = (
        ab.map(|v| complex(&v)),
        b.map(|v| complex(&v)),
        c.map(|v| complex(&v)),
    );
    let mut out = Vec::new();
    for (members, centre, rho) in candidates {
        let mut moments = vec![Complex64::new(0.0, 0.0); members.len()];
        let mut size = 0.0;
        for j in 0..CONTOUR_POINTS {
            let w = Complex64::from_polar(rho, 2.0 * PI * j as f64 / CONTOUR_POINTS as f64);
            let mut zi = -ac.clone();
            for k in 0..n {
                zi[(k, k)] += centre + w;
            }
            let Some(x) = zi.lu().solve(&b) else {
                size = f64::NAN;
                break;
            };
            let t = (c.transpose() * x)[(0, 0)];
            size += t.norm() / CONTOUR_POINTS as f64;
            let mut wq = w;
            for mq in moments.iter_mut() {
                *mq += t * wq / CONTOUR_POINTS as f64;
                wq *= w;
            }
        }
        let principal: f64 = moments
            .iter()
            .enumerate()
            .map(|(q, r)| r.norm() / rho.powi(q as i32 + 1))
            .sum();
        if size.is_finite() && size > 0.0 && principal <= CANCELLED_SHARE * size {
            out.extend(members.iter().map(|&i| poles[i]));
        }
    }
    Ok(out)
}

impl LoopModes {
    /// Split `open` (rank decisions at [`dss_lti::MINREAL_TOL`]), then recognise the cancelled
    /// marginal modes of the minimal part ([`LoopModes::cancelled`]): clusters of its closed
    /// poles within [`CANCELLED_TOL`] of the unit circle whose residues in the closed loop are of
    /// round-off (their principal part on a circle around them under [`CANCELLED_SHARE`] of the
    /// loop's response there).
    ///
    /// Why this is right: a mode whose residue in the loop is of round-off is, in exact
    /// arithmetic, not reached by the command into the rig or not seen in the controller's
    /// command; the loop's gain does not move it, and the command is the only way the
    /// controller's states reach the rig, the numerical substructure or any output, so it
    /// cannot make the test grow (the engine's command stays stationary: the tests). A mode the
    /// loop does have — a reachable, observable double pole at `z = 1` — has a principal part
    /// that dominates the response near it, is not cancelled, and is judged as a moved mode.
    /// Without this the block-form NLSC's double eigenvalue at `z = 1` (`K_e`'s and `K_σ̈`'s
    /// double integrators), split by round-off into `1 ± 1e-5` at small β (beyond
    /// [`CLUSTER_TOL`], so not judged by its mean), was a mode growing at `1.00001`: the tuner
    /// refused such candidates as growing at the configured delay while the engine ran them
    /// bounded.
    pub fn of(open: &OpenLoop) -> Result<Self> {
        let m = open.ss.minreal(dss_lti::MINREAL_TOL)?;
        let hidden = m.hidden();
        let minimal = OpenLoop { ss: m.sys };
        let cancelled = cancelled_clusters(&minimal)?;
        Ok(LoopModes {
            minimal,
            hidden,
            cancelled,
        })
    }

    /// The closed poles at `k` without the cancelled ones ([`LoopModes::cancelled`]: for each,
    /// the nearest closed pole, if within [`CANCELLED_TOL`]; the loop's gain does not move them).
    fn moved_poles(&self, closed: &[Complex64]) -> Vec<Complex64> {
        let mut p = closed.to_vec();
        for z in &self.cancelled {
            if let Some(i) = (0..p.len())
                .min_by(|&i, &j| (p[i] - z).norm().total_cmp(&(p[j] - z).norm()))
                .filter(|&i| (p[i] - z).norm() <= CANCELLED_TOL)
            {
                p.swap_remove(i);
            }
        }
        p
    }

    /// The closed loop matrix `phi` (of the minimal part) grows: a judged modulus of a pole
    /// that is not cancelled beyond `1 + UNIT_CIRCLE_TOL`.
    fn closed_grows(&self, phi: &DMatrix<f64>) -> Result<bool> {
        let p = crate::pade::eigenvalues(phi)?;
        Ok(judged_radius(&self.moved_poles(&p)) > 1.0 + UNIT_CIRCLE_TOL)
    }

    /// The judged spectral radius of the hidden modes ([`judged_radius`]; 0 without any).
    pub fn hidden_radius(&self) -> f64 {
        judged_radius(&self.hidden)
    }

    /// The eigenvalues of the minimal part closed with the loop gain times `k`.
    pub fn closed_poles(&self, k: f64) -> Result<Vec<Complex64>> {
        crate::pade::eigenvalues(&self.minimal.closed(k))
    }

    /// The loop closed with the loop gain times `k` grows: a judged modulus ([`judged_moduli`])
    /// of a moved or a hidden mode beyond `1 + UNIT_CIRCLE_TOL`.
    pub fn grows(&self, k: f64) -> Result<bool> {
        Ok(self.hidden_radius() > 1.0 + UNIT_CIRCLE_TOL
            || self.closed_grows(&self.minimal.closed(k))?)
    }

    /// The gain margin of these modes ([`margins::gain_margin`], without splitting the loop
    /// again): `None` if the loop grows at `k = 1` or not up to [`margins::GAIN_MARGIN_MAX`].
    pub fn gain_margin(&self) -> Result<Option<f64>> {
        if self.grows(1.0)? {
            return Ok(None);
        }
        margins::gain_margin_by(&self.minimal, 1e-9, true, |phi| self.closed_grows(phi))
    }

    /// The lower gain margin: the largest factor `k < 1` at which the loop grows
    /// ([`margins::gain_margin_by`] downward; a conditionally stable loop, such as an error loop
    /// whose integrators need enough gain, has one): `None` if the loop grows at `k = 1` or
    /// not down to `1/`[`margins::GAIN_MARGIN_MAX`].
    pub fn gain_margin_lower(&self) -> Result<Option<f64>> {
        if self.grows(1.0)? {
            return Ok(None);
        }
        margins::gain_margin_by(&self.minimal, 1e-9, false, |phi| self.closed_grows(phi))
    }

    /// The verdict at `k = 1`: `(stable, bounded, the moved modes' judged spectral radius)`;
    /// stable when every mode decays, bounded when none grows (judged moduli within
    /// `UNIT_CIRCLE_TOL` of 1 count as on the circle).
    pub fn verdict(&self) -> Result<(bool, bool, f64)> {
        let rho = judged_radius(&self.moved_poles(&self.closed_poles(1.0)?));
        let r = rho.max(self.hidden_radius());
        let marginal = !self.cancelled.is_empty();
        Ok((
            r < 1.0 - UNIT_CIRCLE_TOL && !marginal,
            r <= 1.0 + UNIT_CIRCLE_TOL,
            rho,
        ))
    }

    /// The eigenvalues on the unit circle (judged moduli within `UNIT_CIRCLE_TOL` of 1), moved
    /// ones first, then hidden ones, then the cancelled ones ([`LoopModes::cancelled`]).
    pub fn on_unit_circle(&self) -> Result<Vec<Complex64>> {
        let moved = self.moved_poles(&self.closed_poles(1.0)?);
        let on = |p: &[Complex64]| -> Vec<Complex64> {
            p.iter()
                .zip(judged_moduli(p))
                .filter(|(_, m)| (m - 1.0).abs() <= UNIT_CIRCLE_TOL)
                .map(|(z, _)| *z)
                .collect()
        };
        let mut all = on(&moved);
        all.extend(on(&self.hidden));
        all.extend_from_slice(&self.cancelled);
        Ok(all)
    }

    /// The hidden eigenvalues on the unit circle (judged as in [`LoopModes::on_unit_circle`]).
    pub fn hidden_on_unit_circle(&self) -> Vec<Complex64> {
        self.hidden
            .iter()
            .zip(judged_moduli(&self.hidden))
            .filter(|(_, m)| (m - 1.0).abs() <= UNIT_CIRCLE_TOL)
            .map(|(z, _)| *z)
            .collect()
    }
}

/// Convenience: the sampled loop of a description's scheme.
pub fn for_config(
    kind: SchemeKind,
    cfg: &TestConfig,
    truth: &TrueSubstructures,
    design: Option<&Design>,
) -> Result<SampledLoop> {
    SampledLoop::new(kind, truth, design, &cfg.controller.hs, &cfg.integrator)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_jordan_block_at_z_1_split_by_round_off_is_judged_on_the_circle() {
        // A double eigenvalue at z = 1 in a Jordan block, perturbed by 1e-16: computed as
        // 1 ± 1e-8, one of them 1e-8 outside the circle (ten times UNIT_CIRCLE_TOL).
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 1.0, 0.0, 1e-16, 1.0, 0.0, 0.0, 0.0, 0.5]);
        let p = crate::pade::eigenvalues(&a).unwrap();
        assert!(spectral_radius(&p) > 1.0 + 5e-9, "{p:?}");
        let m = judged_moduli(&p);
        for (z, m) in p.iter().zip(&m) {
            if z.re > 0.9 {
                assert!((m - 1.0).abs() < 1e-12, "{z}: {m}");
            } else {
                assert_eq!(*m, z.norm());
            }
        }
        assert!(judged_radius(&p) <= 1.0 + UNIT_CIRCLE_TOL);
        assert!(!margins::grows(&a).unwrap());
    }

    #[test]
    fn a_cluster_outside_the_circle_still_grows() {
        // The same pair around 1 + 1e-7: its mean is outside.
        let c = 1.0 + 1e-7;
        let a = DMatrix::from_row_slice(2, 2, &[c, 1.0, 1e-16, c]);
        assert!(margins::grows(&a).unwrap());
        // Two simple eigenvalues far apart are judged by their own moduli.
        let p = [Complex64::new(0.5, 0.0), Complex64::new(1.0 + 2e-9, 0.0)];
        assert_eq!(judged_moduli(&p), vec![0.5, 1.0 + 2e-9]);
    }

    fn loop_closing_to(a_cl: &[f64], n: usize, b: &[f64], c: &[f64]) -> OpenLoop {
        let a_cl = DMatrix::from_row_slice(n, n, a_cl);
        let (b, c) = (DVector::from_row_slice(b), DVector::from_row_slice(c));
        OpenLoop::new(&a_cl - &b * c.transpose(), &b, &c, 1e-3).unwrap()
    }

    #[test]
    fn a_pair_at_z_1_split_beyond_the_cluster_tolerance_is_cancelled_only_without_residue() {
        // The closed loop has a Jordan block at z = 1 perturbed by 1e-10: computed as 1 ± 1e-5,
        // beyond CLUSTER_TOL, so judged one by one it grows at 1.00001.
        let a_cl = [1.0, 1.0, 0.0, 1e-10, 1.0, 0.0, 0.0, 0.0, 0.5];
        // Reached and seen only at round-off (1e-13 each way): cancelled, bounded.
        let hidden = loop_closing_to(&a_cl, 3, &[1e-13, 1e-13, 1.0], &[1e-13, 1e-13, 1.0]);
        let p = crate::pade::eigenvalues(&hidden.closed(1.0)).unwrap();
        assert!(judged_radius(&p) > 1.0 + 5e-6, "{p:?}");
        let c = cancelled_clusters(&hidden).unwrap();
        assert_eq!(c.len(), 2, "{c:?}");
        assert!(c.iter().all(|z| (z.norm() - 1.0).abs() < 2e-5));
        let modes = LoopModes {
            minimal: hidden,
            hidden: vec![],
            cancelled: c,
        };
        assert!(!modes.grows(1.0).unwrap());
        let (stable, bounded, rho) = modes.verdict().unwrap();
        assert!(!stable && bounded && (rho - 0.5).abs() < 1e-9, "{rho}");
        // The same pair reached by the command and seen in it: a real double pole, it grows.
        let seen = loop_closing_to(&a_cl, 3, &[0.0, 1.0, 1.0], &[1.0, 0.0, 1.0]);
        assert!(cancelled_clusters(&seen).unwrap().is_empty());
        let modes = LoopModes {
            minimal: seen,
            hidden: vec![],
            cancelled: vec![],
        };
        assert!(modes.grows(1.0).unwrap());
    }

    #[test]
    fn a_lightly_damped_pair_the_loop_cancels_decays_and_one_outside_the_circle_grows() {
        // A complex pair at |z| = r, 0.0077 rad a sample (7.7 rad/s at 1 ms), reached and seen
        // only at round-off. At r = 1 − 4.4e-5 (ζω = 0.044 1/s, the first mode of a frame with
        // 0.6 % damping that LSC's loop cancels) it decays: stable, nothing on the circle (it
        // read "bounded but not decaying" when every near-circle cancelled mode was judged on
        // the circle). Just outside, it grows; on the circle, it is cancelled: bounded.
        let pair = |r: f64| {
            let (c, s) = (r * 0.0077f64.cos(), r * 0.0077f64.sin());
            [c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 0.5]
        };
        let modes_of = |r: f64| {
            let l = loop_closing_to(&pair(r), 3, &[1e-13, 1e-13, 1.0], &[1e-13, 1e-13, 1.0]);
            let cancelled = cancelled_clusters(&l).unwrap();
            LoopModes {
                minimal: l,
                hidden: vec![],
                cancelled,
            }
        };
        let inside = modes_of(1.0 - 4.4e-5);
        let (stable, bounded, rho) = inside.verdict().unwrap();
        assert!(
            stable && bounded && (rho - (1.0 - 4.4e-5)).abs() < 1e-12,
            "{rho}"
        );
        assert!(inside.on_unit_circle().unwrap().is_empty());
        assert!(!inside.grows(1.0).unwrap());
        let outside = modes_of(1.0 + 4.4e-5);
        let (stable, bounded, _) = outside.verdict().unwrap();
        assert!(!stable && !bounded);
        assert!(outside.grows(1.0).unwrap());
        let on = modes_of(1.0);
        assert_eq!(on.cancelled.len(), 2, "{:?}", on.cancelled);
        let (stable, bounded, _) = on.verdict().unwrap();
        assert!(!stable && bounded);
        assert_eq!(on.on_unit_circle().unwrap().len(), 2);
    }
}
