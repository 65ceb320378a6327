//! The sampled-loop analysis of the FE-size example (`examples/fe-frame.toml`, 72 DOF), with the
//! full linearised frame in the integrator's recursion and the controllers designed from the
//! reduced interface model: with the example's β = 400, b = 100 1/s, LSC and NLSC (reduced form)
//! are stable (the dominant pole is then the frame's first mode, |z| ≈ 0.9998); plain HS behind
//! the same 1 ms delay is unstable (|z| ≈ 1.015). With the paper's rule `b = a/4` = 500 1/s
//! (a = 2000 1/s here) NLSC's error loop is marginal (a pair at 82 Hz, |z| = 1.00015): the ideal
//! loop `β(s + b)/s²` then crosses over at 544 rad/s with 47° of phase margin, and the 1 ms delay
//! plus the half-sample hold (1.5 ms) take 47° of it (docs/design.md "Finite-element size").

use std::path::Path;

use dss::TestConfig;
use dss_analysis::loops::SchemeKind;
use dss_analysis::models::{Linearisation, TrueSubstructures};
use dss_analysis::sampled::{for_config, spectral_radius};

#[test]
fn the_frames_sampled_loop_lsc_stable_nlsc_marginal_hs_unstable() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/fe-frame.toml");
    let cfg = TestConfig::load(&path, &[]).unwrap();
    let design = dss::simulation::design(&cfg).unwrap();
    let truth = TrueSubstructures::new(&cfg, &Linearisation::default()).unwrap();
    let rho = |kind| {
        let lp = for_config(kind, &cfg, &truth, Some(&design)).unwrap();
        let r = spectral_radius(&lp.poles_z().unwrap());
        eprintln!("{kind:?}: spectral radius {r}");
        r
    };
    assert!(rho(SchemeKind::Lsc) < 1.0);
    let nlsc = rho(SchemeKind::NlscReduced);
    assert!(nlsc < 1.0, "NLSC: {nlsc}");
    assert!(rho(SchemeKind::Hs) > 1.005);
}

/// The cause of NLSC's marginal loop with the paper's `b = a/4`: `b` too large for β behind the
/// delay. At β = 400 1/s, b = 500 (= a/4) the reduced NLSC is unstable; b = 250 and 100 (and
/// β = 250, b = 62.5) are stable; at b = 500 a larger β (600) makes LSC unstable too.
#[test]
fn nlsc_on_the_frame_needs_b_below_the_papers_a_over_4() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/fe-frame.toml");
    let rho = |beta: f64, b: f64, kind| {
        let o = vec![
            format!("controller.beta={beta}"),
            format!("controller.b={b}"),
        ];
        let cfg = TestConfig::load(&path, &o).unwrap();
        let design = dss::simulation::design(&cfg).unwrap();
        let truth = TrueSubstructures::new(&cfg, &Linearisation::default()).unwrap();
        let lp = for_config(kind, &cfg, &truth, Some(&design)).unwrap();
        let r = spectral_radius(&lp.poles_z().unwrap());
        eprintln!("beta {beta} b {b} {kind:?}: spectral radius {r}");
        r
    };
    assert!(rho(400.0, 500.0, SchemeKind::NlscReduced) > 1.0);
    assert!(rho(400.0, 250.0, SchemeKind::NlscReduced) < 1.0);
    assert!(rho(400.0, 100.0, SchemeKind::NlscReduced) < 1.0);
    assert!(rho(250.0, 62.5, SchemeKind::NlscReduced) < 1.0);
    assert!(rho(600.0, 500.0, SchemeKind::Lsc) > 1.0);
}
