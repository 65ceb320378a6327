//! The command path: zero-order hold of `u`, the pure delay τ, and the command interpolation.
//!
//! The command u\[i\] is held over [t_i, t_{i+1}) (zero-order hold, right-continuous) and delayed
//! by τ. The interpolator then smooths the delayed staircase with one (`linear`) or two
//! (`quadratic`) moving averages of width T. A moving average of width T delays by exactly T/2
//! (linear phase), so the path is written as
//!
//! w(t) = (B^p u_zoh)(t − τ′),  B(s) = (1 − e^{−sT})/(sT),  τ′ = τ − p·T/2,  p ∈ {0, 1, 2}
//!
//! and w is a piecewise polynomial of degree p with knots at t_i + τ′. With θ ∈ [0, 1) the
//! position inside the knot interval that starts at t_i + τ′:
//!
//! - `hold` (p = 0): w = u\[i\];
//! - `linear` (p = 1): w = (1 − θ) u\[i−1\] + θ u\[i\];
//! - `quadratic` (p = 2): w = (1 − θ)²/2 · u\[i−2\] + (1/2 + θ − θ²) · u\[i−1\] + θ²/2 · u\[i\]
//!   (the uniform quadratic B-spline: the convolution of the staircase with the triangle of
//!   width 2T).
//!
//! Within one sample interval [t_k, t_{k+1}) the sub-step grid t_k + j·h (h = T/N) is fixed
//! relative to the knots, so the pieces of polynomial input (which knot interval, where inside
//! it, how long) repeat identically every sample and are precomputed here; `step` then only
//! evaluates polynomial coefficients from the command history (a ring buffer sized at
//! construction): no allocation, fixed cost. A knot that falls inside a sub-step (τ′ not a
//! multiple of h) splits that sub-step into two pieces, so the input of every piece is a single
//! polynomial and its exact discretisation is exact.
//!
//! # Reference
//! C. de Boor (1978), *A Practical Guide to Splines*, Springer, ch. IX (uniform B-splines as
//! repeated convolutions of the box function; the quadratic basis); I. J. Schoenberg (1946),
//! "Contributions to the problem of approximation of equidistant data by analytic functions",
//! Quart. Appl. Math. 4, 45–99 and 112–141 (cardinal splines, their sinc^p spectra).

use crate::Interpolation;

/// Which of the three precomputed piece lengths a piece has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PieceLength {
    /// A whole sub-step, h.
    Full = 0,
    /// The part of a split sub-step before the knot, δ.
    Head = 1,
    /// The part of a split sub-step after the knot, h − δ.
    Tail = 2,
}

/// One piece of polynomial input within a sample interval.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Piece {
    /// Length class (see [`CommandPath::lengths`]).
    pub length: PieceLength,
    /// The knot interval is i = k − lag, where k is the sample being stepped.
    pub lag: usize,
    /// Position θ ∈ [0, 1) inside the knot interval at the start of the piece.
    pub theta0: f64,
    /// Position θ ∈ (0, 1] at the end of the piece.
    pub theta1: f64,
}

/// Value and time derivatives (w, ẇ, ẅ) of the interpolated command at one instant.
pub(crate) type Jet = [f64; 3];

/// The three commands [u\[i−2\], u\[i−1\], u\[i\]] that define the interpolated command on the knot
/// interval i.
pub(crate) type Taps = [f64; 3];

/// Jet as a linear map of the taps: `jet[r] = Σ_c weights[r][c] · taps[c]`.
pub(crate) type JetWeights = [[f64; 3]; 3];

/// Applies jet weights to taps.
#[inline]
pub(crate) fn apply(w: &JetWeights, u: &Taps) -> Jet {
    [
        w[0][0] * u[0] + w[0][1] * u[1] + w[0][2] * u[2],
        w[1][0] * u[0] + w[1][1] * u[1] + w[1][2] * u[2],
        w[2][0] * u[0] + w[2][1] * u[1] + w[2][2] * u[2],
    ]
}

/// Delay, hold and interpolation of the command.
#[derive(Clone, Debug)]
pub(crate) struct CommandPath {
    interpolation: Interpolation,
    sample_time: f64,
    /// Pure delay τ (s).
    delay: f64,
    /// Mirrored ring buffer of commands (length 2·depth, `hist[m] == hist[m + depth]`), so that
    /// the taps of any lag are contiguous; `hist[head + depth]` is the latest u\[k\].
    hist: Vec<f64>,
    depth: usize,
    head: usize,
    pieces: Vec<Piece>,
    /// Jet weights at the start and at the end of each piece.
    weights: Vec<(JetWeights, JetWeights)>,
    lengths: [f64; 3],
    /// u_delayed at the end of a step is u[k − lag_delayed].
    lag_delayed: usize,
}

/// Splits `x/h` into an integer count and a remainder in [0, h), snapping to the nearest grid
/// point when within a relative 1e-9 (so that 6 ms / 0.1 ms is 60, not 59 + 0.99999…).
fn split_grid(x: f64, h: f64) -> (usize, f64) {
    let r = x / h;
    let rr = r.round();
    if (r - rr).abs() <= 1e-9 * rr.max(1.0) {
        (rr.max(0.0) as usize, 0.0)
    } else {
        let n = r.floor();
        let rem = ((r - n) * h).clamp(0.0, h);
        (n.max(0.0) as usize, rem)
    }
}

impl CommandPath {
    /// Builds the command path. `delay` must be ≥ the interpolator's own delay (validated by
    /// the spec); a shortfall below 1e-12·T is treated as zero.
    pub fn new(
        interpolation: Interpolation,
        sample_time: f64,
        substeps: usize,
        delay: f64,
    ) -> Self {
        let t = sample_time;
        let n = substeps.max(1);
        let h = t / n as f64;
        let tau_eff = (delay - interpolation.delay(t)).max(0.0);
        // τ′ = D·h + δ with 0 ≤ δ < h; D = L·N + j*.
        let (d, delta) = split_grid(tau_eff, h);
        let l_s = d / n;
        let j_star = d % n;
        let split = delta > 0.0;
        let mut pieces = Vec::with_capacity(n + 1);
        let dn = n as f64;
        let frac = delta / h;
        for j in 0..n {
            let jj = j as f64;
            let js = j_star as f64;
            if j < j_star {
                let th0 = (jj - js - frac) / dn + 1.0;
                pieces.push(Piece {
                    length: PieceLength::Full,
                    lag: l_s + 1,
                    theta0: th0,
                    theta1: th0 + 1.0 / dn,
                });
            } else if j == j_star {
                if split {
                    pieces.push(Piece {
                        length: PieceLength::Head,
                        lag: l_s + 1,
                        theta0: 1.0 - frac / dn,
                        theta1: 1.0,
                    });
                    pieces.push(Piece {
                        length: PieceLength::Tail,
                        lag: l_s,
                        theta0: 0.0,
                        theta1: (1.0 - frac) / dn,
                    });
                } else {
                    pieces.push(Piece {
                        length: PieceLength::Full,
                        lag: l_s,
                        theta0: 0.0,
                        theta1: 1.0 / dn,
                    });
                }
            } else {
                let th0 = (jj - js - frac) / dn;
                pieces.push(Piece {
                    length: PieceLength::Full,
                    lag: l_s,
                    theta0: th0,
                    theta1: th0 + 1.0 / dn,
                });
            }
        }
        // u_delayed at t_{k+1} (left limit): u[k + floor((N − 1 − D_τ)/N)], τ = D_τ h + δ_τ.
        let (d_tau, _) = split_grid(delay.max(0.0), h);
        let num = n as i64 - 1 - d_tau as i64;
        let lag_delayed = (-num.div_euclid(n as i64)).max(0) as usize;
        let depth = (l_s + 4).max(lag_delayed + 1);
        let weights = pieces
            .iter()
            .map(|p| {
                (
                    interpolation.jet_weights(t, p.theta0),
                    interpolation.jet_weights(t, p.theta1),
                )
            })
            .collect();
        CommandPath {
            interpolation,
            sample_time: t,
            delay,
            hist: vec![0.0; 2 * depth],
            depth,
            head: 0,
            pieces,
            weights,
            lengths: [h, delta, h - delta],
            lag_delayed,
        }
    }

    /// Fills the history with `u0` (the rig at rest under a constant command).
    pub fn reset(&mut self, u0: f64) {
        self.hist.fill(u0);
        self.head = 0;
    }

    /// Records the command u\[k\] of the sample about to be stepped.
    #[inline]
    pub fn push(&mut self, u: f64) {
        self.head += 1;
        if self.head == self.depth {
            self.head = 0;
        }
        self.hist[self.head] = u;
        self.hist[self.head + self.depth] = u;
    }

    /// u[k − lag] (lag < history depth).
    #[inline]
    fn back(&self, lag: usize) -> f64 {
        self.hist[self.head + self.depth - lag]
    }

    /// The taps [u\[i−2\], u\[i−1\], u\[i\]] of the knot interval i = k − lag.
    #[inline]
    pub fn taps(&self, lag: usize) -> Taps {
        let i = self.head + self.depth - lag;
        let t = &self.hist[i - 2..=i];
        [t[0], t[1], t[2]]
    }

    /// Jet weights at the start and at the end of piece `idx`.
    #[inline]
    pub fn weights(&self, idx: usize) -> &(JetWeights, JetWeights) {
        &self.weights[idx]
    }

    /// The pieces of one sample interval, in time order.
    #[inline]
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    /// The three piece lengths [h, δ, h − δ] (s); δ = 0 when no sub-step is split.
    pub fn lengths(&self) -> [f64; 3] {
        self.lengths
    }

    /// Delay τ′ = τ − own delay of the interpolator (s).
    pub fn effective_delay(&self) -> f64 {
        (self.delay - self.interpolation.delay(self.sample_time)).max(0.0)
    }

    /// The interpolation mode.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// (w, ẇ, ẅ) at position θ of the knot interval i = k − lag.
    #[cfg(test)]
    pub fn jet(&self, lag: usize, theta: f64) -> Jet {
        apply(
            &self.interpolation.jet_weights(self.sample_time, theta),
            &self.taps(lag),
        )
    }

    /// Delayed (not interpolated) command u_zoh(t_{k+1} − τ) at the end of the step (left limit).
    #[inline]
    pub fn delayed_at_end(&self) -> f64 {
        self.back(self.lag_delayed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_split_snaps_round_off() {
        assert_eq!(split_grid(6e-3, 1e-4), (60, 0.0));
        assert_eq!(split_grid(5e-3, 1e-3 / 10.0), (50, 0.0));
        let (n, r) = split_grid(5.25e-3, 1e-4);
        assert_eq!(n, 52);
        assert!((r - 0.5e-4).abs() < 1e-15);
    }

    #[test]
    fn pieces_tile_the_sample() {
        for &(tau, n) in &[
            (6e-3, 10usize),
            (6.37e-3, 10),
            (1e-3, 1),
            (1.05e-3, 3),
            (2.999e-3, 7),
        ] {
            for interp in [
                Interpolation::Hold,
                Interpolation::Linear,
                Interpolation::Quadratic,
            ] {
                let p = CommandPath::new(interp, 1e-3, n, tau);
                let l = p.lengths();
                let total: f64 = p.pieces().iter().map(|q| l[q.length as usize]).sum();
                assert!((total - 1e-3).abs() < 1e-15, "{tau} {n} {interp:?}");
                for q in p.pieces() {
                    assert!(q.theta0 >= -1e-12 && q.theta1 <= 1.0 + 1e-12);
                    let len = l[q.length as usize];
                    assert!((q.theta1 - q.theta0 - len / 1e-3).abs() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn quadratic_spline_is_continuous_with_continuous_slope_across_knots() {
        let mut p = CommandPath::new(Interpolation::Quadratic, 1e-3, 4, 3e-3);
        for u in [0.3, -1.0, 2.0, 0.5, 0.7] {
            p.push(u);
        }
        // End of the interval with lag 1 equals the start of the interval with lag 0.
        let a = p.jet(1, 1.0);
        let b = p.jet(0, 0.0);
        assert!((a[0] - b[0]).abs() < 1e-12);
        assert!((a[1] - b[1]).abs() < 1e-9);
    }

    #[test]
    fn delayed_command_lag() {
        // τ = 6 ms at T = 1 ms: u_delayed at t_{k+1} = t_{k−5} + τ, left limit, is u[k − 6].
        let p = CommandPath::new(Interpolation::Quadratic, 1e-3, 10, 6e-3);
        assert_eq!(p.lag_delayed, 6);
        let p = CommandPath::new(Interpolation::Hold, 1e-3, 10, 0.0);
        assert_eq!(p.lag_delayed, 0);
        let p = CommandPath::new(Interpolation::Hold, 1e-3, 10, 0.95e-3);
        assert_eq!(p.lag_delayed, 0);
        let p = CommandPath::new(Interpolation::Hold, 1e-3, 10, 1.05e-3);
        assert_eq!(p.lag_delayed, 1);
    }
}
