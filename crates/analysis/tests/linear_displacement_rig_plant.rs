//! The analyses' model of a linear rig in the displacement form (`model = "linear"`, `output =
//! "displacement"`, examples/linear-displacement-rig.toml) against the closed form. The actuator
//! `D x = N_w w + N_f f_p` loaded by the specimen `f_p = Z(s) x`, `Z = m_p s² + c_p s + k_p`,
//! gives
//!
//! ```text
//!   G_ts(s) = x_p/w = N_w / (D − N_f Z),
//! ```
//!
//! fifth order with no finite zero (`N_w` is a constant). The example describes the actuator of
//! examples/enokida2016-servo-hydraulic.toml (valve, oil column and piston), so its `G_ts` is that
//! named model's to the ten digits of the example's coefficients. The sampled rig has the poles
//! `e^{pT}`, inside the unit circle.

use std::path::Path;

use dss::TestConfig;
use dss_analysis::plant::{LinearSpecimen, RigPlant};
use dss_analysis::sampled::rig::RigDiscrete;
use dss_rig::{LinearOutput, TransferSpec};
use num_complex::Complex64;

fn load(name: &str) -> TestConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    TestConfig::load(&path, &[]).unwrap()
}

fn poly(c: &[f64], s: Complex64) -> Complex64 {
    c.iter().fold(Complex64::default(), |acc, v| {
        acc * s + Complex64::new(*v, 0.0)
    })
}

#[test]
fn the_displacement_forms_plant_is_the_closed_form_and_the_named_models() {
    let cfg = load("linear-displacement-rig.toml");
    let TransferSpec::Linear(l) = &cfg.rig.transfer else {
        panic!("the example's rig is model = \"linear\"");
    };
    assert_eq!(l.output, LinearOutput::Displacement);
    let (den, nw, nf) = (
        l.den.clone().unwrap(),
        l.num_command.clone().unwrap(),
        l.num_force.clone().unwrap(),
    );
    let sp = &cfg.rig.specimen;
    let specimen = LinearSpecimen {
        mass: sp.mass,
        damping: sp.damping,
        stiffness: sp.stiffness.unwrap(),
    };
    let z = [specimen.mass, specimen.damping, specimen.stiffness];
    let plant = RigPlant::new(&cfg.rig.transfer, specimen).unwrap();
    assert_eq!(plant.order(), 5);
    let g = plant.g_ts().unwrap();
    assert!(g.zeros().is_empty(), "zeros {:?}", g.zeros());
    assert_eq!(g.poles().len(), 5);
    for f in [0.0, 1.0, 5.9, 12.0, 60.0, 150.0, 400.0] {
        let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
        let want = poly(&nw, s) / (poly(&den, s) - poly(&nf, s) * poly(&z, s));
        let got = g.eval(s);
        assert!(
            (got - want).norm() < 1e-9 * want.norm(),
            "{f} Hz: {got} vs {want}"
        );
    }
    // The same rig as the named servo-hydraulic model.
    let named = load("enokida2016-servo-hydraulic.toml");
    let gn = RigPlant::new(&named.rig.transfer, specimen)
        .unwrap()
        .g_ts()
        .unwrap();
    for p in gn.poles() {
        let near = g
            .poles()
            .iter()
            .map(|q| (q - p).norm())
            .fold(f64::MAX, f64::min);
        assert!(near < 1e-7 * p.norm(), "pole {p}: nearest at {near}");
    }
    for f in [0.5, 5.9, 30.0, 150.0] {
        let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
        let (a, b) = (g.eval(s), gn.eval(s));
        assert!((a - b).norm() < 1e-7 * b.norm(), "{f} Hz: {a} vs {b}");
    }
    // The sampled rig: e^{pT} of every continuous pole among Φ's eigenvalues, all inside |z| < 1.
    let t = cfg.sample_time;
    let rd = RigDiscrete::new(&plant, t, cfg.rig.delay, cfg.rig.interpolation).unwrap();
    let eig: Vec<Complex64> = rd.phi().complex_eigenvalues().iter().copied().collect();
    for p in g.poles() {
        let zp = (p * t).exp();
        let near = eig.iter().map(|q| (q - zp).norm()).fold(f64::MAX, f64::min);
        assert!(near < 1e-9, "e^(pT) = {zp}: nearest eigenvalue at {near}");
    }
    let rho = eig.iter().map(|z| z.norm()).fold(0.0, f64::max);
    assert!(rho < 1.0, "sampled rig spectral radius {rho}");
}
