//! The analyses' model of a general linear rig (`model = "linear"`, examples/linear-rig.toml)
//! against the closed form. The actuator `F = N_w/D · w + N_x/D · x_p` loaded by the specimen
//! `Z(s) x_p = F`, `Z = m_p s² + c_p s + k_p`, gives
//!
//! ```text
//!   G_ts(s) = x_p/w = N_w / (D Z − N_x),
//! ```
//!
//! whose poles are the roots of the cubic `D Z − N_x` (found here from its companion matrix, not
//! by the crate's routines). The sampled rig used by the sampled-loop analysis has the poles
//! `e^{pT}` (plus the delay line's poles at z = 0), all inside the unit circle: a stable rig.

use std::path::Path;

use dss::TestConfig;
use dss_analysis::plant::{LinearSpecimen, RigPlant};
use dss_analysis::sampled::rig::RigDiscrete;
use nalgebra::DMatrix;
use num_complex::Complex64;

#[test]
fn the_linear_rigs_plant_and_its_sampled_form_are_the_closed_form() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/linear-rig.toml");
    let cfg = TestConfig::load(&path, &[]).unwrap();
    // The example's actuator and specimen (examples/linear-rig.toml).
    let (d1, nw, nx1, nx0) = (175.0, 1.49252775e9, -2.478175e7, -1.49252775e9);
    let (m, c, k) = (114.3, 354.6, 158.4e3);
    let plant = RigPlant::new(
        &cfg.rig.transfer,
        LinearSpecimen {
            mass: m,
            damping: c,
            stiffness: k,
        },
    )
    .unwrap();
    // D Z − N_x = m s³ + (c + d1 m) s² + (k + d1 c − nx1) s + (d1 k − nx0), made monic.
    let coef = [c + d1 * m, k + d1 * c - nx1, d1 * k - nx0].map(|v| v / m);
    let companion = DMatrix::from_row_slice(
        3,
        3,
        &[-coef[0], -coef[1], -coef[2], 1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
    );
    let want: Vec<Complex64> = companion.complex_eigenvalues().iter().copied().collect();
    let g = plant.g_ts().unwrap();
    eprintln!("closed-form poles {want:?}\nG_ts poles {:?}", g.poles());
    assert_eq!(g.poles().len(), 3);
    for p in &want {
        let near = g
            .poles()
            .iter()
            .map(|q| (q - p).norm())
            .fold(f64::MAX, f64::min);
        assert!(near < 1e-8 * p.norm(), "pole {p}: nearest at {near}");
    }
    for w in [0.0, 10.0, 61.0, 300.0] {
        let s = Complex64::new(0.0, w);
        let want = nw / ((s + d1) * (m * s * s + c * s + k) - (nx1 * s + nx0));
        let got = g.eval(s);
        assert!(
            (got - want).norm() < 1e-9 * want.norm(),
            "{w}: {got} vs {want}"
        );
    }
    // The sampled rig: Φ's eigenvalues hold e^{pT} of every continuous pole, all inside |z| < 1.
    let t = cfg.sample_time;
    let rd = RigDiscrete::new(&plant, t, cfg.rig.delay, cfg.rig.interpolation).unwrap();
    let eig: Vec<Complex64> = rd.phi().complex_eigenvalues().iter().copied().collect();
    for p in &want {
        let z = (p * t).exp();
        let near = eig.iter().map(|q| (q - z).norm()).fold(f64::MAX, f64::min);
        assert!(near < 1e-9, "e^(pT) = {z}: nearest eigenvalue at {near}");
    }
    let rho = eig.iter().map(|z| z.norm()).fold(0.0, f64::max);
    assert!(rho < 1.0, "sampled rig spectral radius {rho}");
}
