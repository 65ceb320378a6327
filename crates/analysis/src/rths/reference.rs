//! The reference structure's response: the whole structure (M, C, K) under the ground motion,
//! no actuator, solved exactly for the ground acceleration held over each sample.
//!
//! `M ẍ + C ẋ + K x = −M ι a_g` in relative coordinates, as the state-space model
//! ż = [[0, I], [−M⁻¹K, −M⁻¹C]] z + [0; −ι] a_g, discretised with a zero-order hold
//! (dss-lti's `Ss::sample`, matrix exponential): exact for a held input, unconditionally stable,
//! and independent of the test's own integrator. Checked against scipy's `cont2discrete` +
//! `dlsim` (fixture `tests/fixtures/rths_reference.json`).
//!
//! # Reference
//! C. F. Van Loan (1978), "Computing integrals involving the matrix exponential", IEEE Trans.
//! Automatic Control 23(3), 395–404.

use dss_lti::{Method, Ss};
use nalgebra::{DMatrix, DVector};

use crate::error::{AnalysisError, Result};

/// Floor displacements (m) `x[j][k]` of the structure (M, C, K) under the ground acceleration
/// `ag` (m/s², sample k held over `[kT, (k+1)T)`), with `x[·][0] = 0`.
///
/// # Errors
/// A singular mass matrix, or a discretisation that fails.
pub fn response(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
    ag: &[f64],
    ts: f64,
) -> Result<Vec<Vec<f64>>> {
    let n = m.nrows();
    let minv = m.clone().try_inverse().ok_or_else(|| {
        AnalysisError::Numerical("the reference's mass matrix is singular".into())
    })?;
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n))
        .copy_from(&DMatrix::identity(n, n));
    a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * k));
    a.view_mut((n, n), (n, n)).copy_from(&(-&minv * c));
    let mut b = DMatrix::zeros(2 * n, 1);
    for i in 0..n {
        b[(n + i, 0)] = -1.0;
    }
    let mut cc = DMatrix::zeros(n, 2 * n);
    cc.view_mut((0, 0), (n, n))
        .copy_from(&DMatrix::identity(n, n));
    let ss = Ss::new(a, b, cc, DMatrix::zeros(n, 1), dss_lti::Continuous)?;
    let sd = ss.sample(ts, Method::Zoh)?;
    let (phi, gam) = (
        sd.a().clone(),
        DVector::from_column_slice(sd.b().as_slice()),
    );
    let mut z = DVector::zeros(2 * n);
    let mut out = vec![Vec::with_capacity(ag.len()); n];
    for &u in ag {
        for (j, o) in out.iter_mut().enumerate() {
            o.push(z[j]);
        }
        z = &phi * &z + &gam * u;
    }
    Ok(out)
}
