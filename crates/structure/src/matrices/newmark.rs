//! Implicit Newmark (average acceleration) with Newton–Raphson on a matrix-form substructure,
//! for the monolithic reference.

use crate::banded::SymBanded;
use crate::error::StructureError;
use crate::integrators::NewmarkOptions;
use crate::matrices::model::MatrixStructure;

/// Standard gravity (m/s²), for the structure's displacement scale.
const G: f64 = 9.806_65;

fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The implicit Newmark solver of [`crate::simulate`] (see `NewmarkOptions` for its convergence
/// test) on banded matrices: each step solves `p_{k+1} - M a(x) - C v(x) - r(x) = 0` by
/// Newton–Raphson with the consistent tangent `4/Δt² M + 2/Δt C + K_t` (assembled and
/// factorised per iteration, banded Cholesky), falling back to the initial tangent after half
/// the iteration cap; at the cap the step is halved (recursively, up to `max_halvings` times).
///
/// # Reference
/// Newmark N. M. (1959), *A method of computation for structural dynamics*, J. Eng. Mech. Div.
/// ASCE 85(EM3), 67–94; Bathe K.-J. (1996), *Finite Element Procedures*, §8.4, §9.2.4.
#[derive(Debug, Clone)]
pub(crate) struct MatrixNewmark {
    pub b: MatrixStructure,
    dt: f64,
    opts: NewmarkOptions,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    pub hforce: Vec<f64>,
    fs: Vec<f64>,
    p: Vec<f64>,
    r: Vec<f64>,
    w: Vec<f64>,
    kt: SymBanded,
    size: f64,
    last_load: (f64, f64),
    pub iterations: usize,
}

impl MatrixNewmark {
    pub fn new(
        b: MatrixStructure,
        dt: f64,
        opts: NewmarkOptions,
        x0: &[f64],
        v0: &[f64],
    ) -> Result<Self, StructureError> {
        opts.validate()?;
        let n = b.dofs();
        let e = b.elements();
        let md = b.mass.diagonal();
        let kd = b.k0.diagonal();
        let size = md
            .iter()
            .zip(&kd)
            .filter(|(_, k)| **k > 0.0)
            .map(|(m, k)| m * G / k)
            .fold(0.0, f64::max);
        let kt = b.k0.clone();
        Ok(MatrixNewmark {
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
            w: vec![0.0; n],
            kt,
            size: if size > 0.0 { size } else { 1.0 },
            last_load: (0.0, 0.0),
            iterations: 0,
        })
    }

    /// The state at sample 0: `M a_0 = p_0 - C v_0 - r(x_0)`, laws loaded to `x_0`.
    pub fn start(&mut self, ground_acc: f64, f_ext: f64) {
        self.b.load(ground_acc, f_ext, &mut self.p);
        self.b
            .trial_static(&self.x, &mut self.fs, &mut self.kt, &mut self.hforce);
        self.b.c_total.matvec(&self.v, &mut self.w);
        for j in 0..self.a.len() {
            self.a[j] = self.p[j] - self.fs[j] - self.w[j];
        }
        self.b.mass_solve(&mut self.a);
        self.b.commit();
        self.last_load = (ground_acc, f_ext);
    }

    /// Step to sample `k` with loads `(ground_acc, f_ext)`.
    pub fn step(&mut self, k: usize, ground_acc: f64, f_ext: f64) -> Result<(), StructureError> {
        self.iterations = 0;
        let (g0, f0) = self.last_load;
        self.substep(k, (g0, f0), (ground_acc, f_ext), self.dt, 0)?;
        self.last_load = (ground_acc, f_ext);
        Ok(())
    }

    fn substep(
        &mut self,
        k: usize,
        from: (f64, f64),
        to: (f64, f64),
        h: f64,
        level: usize,
    ) -> Result<(), StructureError> {
        match self.try_step(to, h) {
            Ok(()) => Ok(()),
            Err(increment) if level < self.opts.max_halvings => {
                let mid = (0.5 * (from.0 + to.0), 0.5 * (from.1 + to.1));
                let _ = increment;
                self.substep(k, from, mid, 0.5 * h, level + 1)?;
                self.substep(k, mid, to, 0.5 * h, level + 1)
            }
            Err(increment) => Err(StructureError::NoConvergence {
                step: k,
                time: k as f64 * self.dt,
                iterations: self.opts.max_iterations,
                halvings: level,
                increment,
                tolerance: self.opts.tolerance,
            }),
        }
    }

    /// One Newton solve over `h`; on failure the laws are reverted and the state kept, and the
    /// last relative increment returned.
    fn try_step(&mut self, load: (f64, f64), h: f64) -> Result<(), f64> {
        let n = self.x.len();
        self.b.load(load.0, load.1, &mut self.p);
        let c4 = 4.0 / (h * h);
        let c2 = 2.0 / h;
        let x_k = self.x.clone();
        let mut x = x_k.clone();
        let (v_k, a_k) = (self.v.clone(), self.a.clone());
        let mut a_new = vec![0.0; n];
        let mut v_new = vec![0.0; n];
        let tol = self.opts.tolerance;
        let md = self.b.mass.diagonal();
        let cd = self.b.c_total.diagonal();
        let kd = self.b.k0.diagonal();
        let k_s = (0..n)
            .map(|j| c4 * md[j] + c2 * cd[j] + kd[j])
            .fold(0.0, f64::max);
        let k_eff0 = self
            .b
            .k0
            .combine(1.0, &self.b.c_total, c2)
            .combine(1.0, &self.b.mass, c4);
        let f0 = k_eff0.cholesky();
        let mut last = f64::INFINITY;
        for it in 0..self.opts.max_iterations {
            self.iterations += 1;
            for j in 0..n {
                a_new[j] = c4 * (x[j] - x_k[j] - h * v_k[j]) - a_k[j];
                v_new[j] = v_k[j] + 0.5 * h * (a_k[j] + a_new[j]);
            }
            self.b
                .trial_static(&x, &mut self.fs, &mut self.kt, &mut self.hforce);
            self.b.mass.matvec(&a_new, &mut self.r);
            self.b.c_total.matvec(&v_new, &mut self.w);
            for j in 0..n {
                self.r[j] = self.p[j] - self.r[j] - self.w[j] - self.fs[j];
            }
            let mut dx = self.r.clone();
            let solved = if it < self.opts.max_iterations / 2 {
                let k_eff =
                    self.kt
                        .combine(1.0, &self.b.c_total, c2)
                        .combine(1.0, &self.b.mass, c4);
                k_eff.cholesky()
            } else {
                None
            };
            match solved.as_ref().or(f0.as_ref()) {
                Some(f) => f.solve_in_place(&mut dx),
                None => break,
            }
            for j in 0..n {
                x[j] += dx[j];
            }
            let s_x = norm_inf(&x).max(norm_inf(&x_k)).max(self.size);
            let energy = 0.5
                * dx.iter()
                    .zip(&self.r)
                    .map(|(d, r)| d * r)
                    .sum::<f64>()
                    .abs();
            last = norm_inf(&dx) / s_x;
            if !last.is_finite() {
                break;
            }
            if last <= tol && energy <= tol * tol * 0.5 * k_s * s_x * s_x {
                for j in 0..n {
                    a_new[j] = c4 * (x[j] - x_k[j] - h * v_k[j]) - a_k[j];
                    v_new[j] = v_k[j] + 0.5 * h * (a_k[j] + a_new[j]);
                }
                self.b
                    .trial_static(&x, &mut self.fs, &mut self.kt, &mut self.hforce);
                self.b.commit();
                self.x = x;
                self.v = v_new;
                self.a = a_new;
                return Ok(());
            }
        }
        self.b.revert();
        Err(last)
    }
}
