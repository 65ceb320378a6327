//! A linear transfer system integrated exactly: the continuous model, its outputs, the end stops.
//!
//! Each piece of a sample interval (see [`crate::command`]) has its own precomputed matrices:
//! the transition z ← Φ z + G u₃, where u₃ = [u[i−2], u[i−1], u[i]] are the commands that define
//! the interpolated input on the piece (G = Γ·W, Γ the exact polynomial-input matrix of the
//! piece's length, W the jet weights at the piece's start), and the outputs at the piece's end,
//! y = C z + E u₃. The real-time path is then a handful of small fixed-size products per piece.

// Small fixed-size kernels index several parallel arrays; index loops read best there.
#![allow(clippy::needless_range_loop)]

use crate::RigError;
use crate::command::{CommandPath, Taps};
use crate::discretise::ExactPieces;
use dss_lti::{Continuous, Ss};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use num_complex::Complex64;

/// Number of model outputs: x_p, ẋ_p, ẍ_p, actuator force, valve opening.
pub(crate) const OUTPUTS: usize = 5;

/// Rows evaluated by the plant: the model outputs, then the interpolated command w and the
/// specimen's inertia + damping force m_p ẍ_p + c_p ẋ_p.
const ROWS: usize = 7;
const ROW_X: usize = 0;
const ROW_V: usize = 1;
const ROW_A: usize = 2;
const ROW_FACT: usize = 3;
const ROW_VALVE: usize = 4;
const ROW_W: usize = 5;
const ROW_FDYN: usize = 6;

/// Continuous-time linear model ż = A z + B w with outputs y = C z + D [w, ẇ, ẅ]ᵀ, the rows of
/// y being [x_p, ẋ_p, ẍ_p, f_actuator, valve] (zeros where the model has no such quantity).
///
/// The matrices are one [`Ss`] with the three inputs `[w, ẇ, ẅ]` (the columns of `B` for `ẇ`
/// and `ẅ` are zero: the derivatives of the command enter the outputs only).
#[derive(Clone, Debug)]
pub(crate) struct LinearModel {
    /// The model: 3 inputs `[w, ẇ, ẅ]`, [`OUTPUTS`] outputs.
    pub ss: Ss<Continuous>,
    /// Index of the displacement state (clamped at the end stops).
    pub ix: usize,
    /// Index of the velocity state, if the model has one.
    pub iv: Option<usize>,
    /// Whether the actuator-force row is meaningful (servo-hydraulic model).
    pub has_force: bool,
}

impl LinearModel {
    /// The model `ż = A z + b w`, `y = C z + D [w, ẇ, ẅ]ᵀ` (`C` with [`OUTPUTS`] rows, `D`
    /// [`OUTPUTS`] × 3).
    ///
    /// # Errors
    /// [`RigError::InvalidSpec`] under `key` when an entry is not finite (parameters whose
    /// quotients overflow) or the sizes do not match.
    pub fn new(
        key: &str,
        a: DMatrix<f64>,
        b: &DVector<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        (ix, iv, has_force): (usize, Option<usize>, bool),
    ) -> Result<Self, RigError> {
        let n = a.nrows();
        let mut b3 = DMatrix::zeros(n, 3);
        if b.len() == n {
            b3.set_column(0, b);
        }
        let ss = Ss::new(a, b3, c, d, Continuous)
            .map_err(|e| RigError::invalid(key, format!("the model's state space: {e}")))?;
        Ok(LinearModel {
            ss,
            ix,
            iv,
            has_force,
        })
    }

    /// State matrix A.
    pub fn a(&self) -> &DMatrix<f64> {
        self.ss.a()
    }

    /// Input vector b (from w).
    pub fn b(&self) -> DVector<f64> {
        self.ss.b().column(0).into_owned()
    }

    /// Frequency response from w to x_p at ω (rad/s): C_x (jωI − A)⁻¹ B + D_x [1, jω, (jω)²]
    /// (an imaginary-axis pole at ω gives a non-finite value).
    pub fn frequency_response(&self, omega: f64) -> Complex64 {
        let s = Complex64::new(0.0, omega);
        let h = self.ss.eval(s);
        h[(0, 0)] + s * h[(0, 1)] + s * s * h[(0, 2)]
    }
}

/// Outputs of the plant at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Kinematics {
    pub x: f64,
    pub v: f64,
    pub a: f64,
    pub f_actuator: f64,
    pub valve: f64,
    /// The interpolated command w at the instant.
    pub w: f64,
    /// The piston is at an end stop.
    pub pinned: bool,
}

/// A piston held by an end stop: pressed against it (velocity outward, or at rest with the
/// acceleration outward) it is at rest; moving inward it leaves the stop freely.
#[inline]
pub(crate) fn pin(k: &mut Kinematics) {
    if k.x * k.v > 0.0 {
        k.v = 0.0;
        k.a = 0.0;
    } else if k.v == 0.0 && k.x * k.a > 0.0 {
        k.a = 0.0;
    }
}

/// Precomputed matrices of one piece.
#[derive(Clone, Debug)]
struct PieceMats<const N: usize> {
    phi: SMatrix<f64, N, N>,
    g: SMatrix<f64, N, 3>,
    /// Input part of the rows at the piece's end.
    e: [[f64; 3]; ROWS],
}

/// An N-state linear plant stepped exactly piece by piece.
#[derive(Clone, Debug)]
pub(crate) struct LinearPlant<const N: usize> {
    pieces: Vec<PieceMats<N>>,
    /// State part of the rows.
    c: [[f64; N]; ROWS],
    z: SVector<f64, N>,
    ix: usize,
    iv: Option<usize>,
}

#[inline]
fn dot3(a: &[f64; 3], b: &Taps) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl<const N: usize> LinearPlant<N> {
    /// Discretises `model` for the pieces of `command`; `mass` and `damping` are the specimen's
    /// m_p and c_p (for the inertia + damping force row).
    ///
    /// # Panics
    /// If the model does not have N states (programmer error).
    pub fn new(model: &LinearModel, command: &CommandPath, mass: f64, damping: f64) -> Self {
        let exact = ExactPieces::<N>::new(model.a(), &model.b(), command.lengths());
        let (mc, md) = (model.ss.c(), model.ss.d());
        let mut c = [[0.0; N]; ROWS];
        for j in 0..N {
            for r in 0..OUTPUTS {
                c[r][j] = mc[(r, j)];
            }
            c[ROW_FDYN][j] = mass * mc[(ROW_A, j)] + damping * mc[(ROW_V, j)];
        }
        let pieces = command
            .pieces()
            .iter()
            .enumerate()
            .map(|(idx, piece)| {
                let (w0, w1) = command.weights(idx);
                let (phi, gam) = exact.matrices(piece.length);
                let w0m = SMatrix::<f64, 3, 3>::from_fn(|r, col| w0[r][col]);
                let g = gam * w0m;
                let mut e = [[0.0; 3]; ROWS];
                for col in 0..3 {
                    for r in 0..OUTPUTS {
                        e[r][col] = (0..3).map(|q| md[(r, q)] * w1[q][col]).sum();
                    }
                    e[ROW_W][col] = w1[0][col];
                    e[ROW_FDYN][col] = mass * e[ROW_A][col] + damping * e[ROW_V][col];
                }
                PieceMats { phi, g, e }
            })
            .collect();
        LinearPlant {
            pieces,
            c,
            z: SVector::zeros(),
            ix: model.ix,
            iv: model.iv,
        }
    }

    /// Rest at x_p = 0 under a zero command.
    pub fn reset(&mut self) {
        self.z = SVector::zeros();
    }

    /// Advances the state over piece `idx` with taps `u`.
    #[inline]
    pub fn advance(&mut self, idx: usize, u: &Taps) {
        let p = &self.pieces[idx];
        let uv = SVector::<f64, 3>::new(u[0], u[1], u[2]);
        self.z = p.phi * self.z + p.g * uv;
    }

    #[inline]
    fn row(&self, r: usize, idx: usize, u: &Taps) -> f64 {
        let mut y = dot3(&self.pieces[idx].e[r], u);
        for j in 0..N {
            y += self.c[r][j] * self.z[j];
        }
        y
    }

    /// Displacement x_p (m).
    #[inline]
    pub fn x(&self) -> f64 {
        self.z[self.ix]
    }

    /// Inertia + damping force of the specimen m_p ẍ_p + c_p ẋ_p at the end of piece `idx`
    /// (not valid when pinned: use [`outputs`](Self::outputs)).
    #[inline]
    pub fn inertia_damping(&self, idx: usize, u: &Taps) -> f64 {
        self.row(ROW_FDYN, idx, u)
    }

    /// Actuator force (servo-hydraulic model).
    #[inline]
    pub fn actuator_force(&self, idx: usize, u: &Taps) -> f64 {
        self.row(ROW_FACT, idx, u)
    }

    /// Valve opening and interpolated command at the end of piece `idx`.
    #[inline]
    pub fn valve_and_command(&self, idx: usize, u: &Taps) -> (f64, f64) {
        (self.row(ROW_VALVE, idx, u), self.row(ROW_W, idx, u))
    }

    /// Holds the piston at the end stops ±`stroke`; returns whether it is held there.
    #[inline]
    pub fn clamp(&mut self, stroke: f64) -> bool {
        let x = self.z[self.ix];
        if x.abs() < stroke {
            return false;
        }
        self.z[self.ix] = stroke.copysign(x);
        if let Some(iv) = self.iv
            && self.z[iv] * x > 0.0
        {
            self.z[iv] = 0.0;
        }
        true
    }

    /// All outputs at the end of piece `idx`.
    #[inline]
    pub fn outputs(&self, idx: usize, u: &Taps, pinned: bool) -> Kinematics {
        let mut k = Kinematics {
            x: self.row(ROW_X, idx, u),
            v: self.row(ROW_V, idx, u),
            a: self.row(ROW_A, idx, u),
            f_actuator: self.row(ROW_FACT, idx, u),
            valve: self.row(ROW_VALVE, idx, u),
            w: self.row(ROW_W, idx, u),
            pinned,
        };
        if pinned {
            pin(&mut k);
        }
        k
    }
}
