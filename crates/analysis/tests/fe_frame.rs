//! The sampled-loop analysis of the FE-size example (`examples/fe-frame.toml`, 72 DOF), with the
//! full linearised frame in the integrator's recursion and the controllers designed from the
//! reduced interface model: LSC (the example's scheme, β = 400) is stable; NLSC (reduced form) is
//! marginal, a pair at 82 Hz with |z| = 1.00015 (its minimum over β = 250…600; the virtual test
//! over 4 s completes); plain HS behind the same 1 ms delay is unstable (|z| ≈ 1.015).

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
    assert!(nlsc < 1.001, "NLSC: {nlsc}");
    assert!(rho(SchemeKind::Hs) > 1.005);
}
