//! The stability report of the paper's descriptions: what it says, its JSON, the hidden modes, and
//! the two NLSC forms.

use std::path::Path;

use dss::TestConfig;
use dss_analysis::loops::SchemeKind;
use dss_analysis::models::Linearisation;
use dss_analysis::reproduce::{ACCURATE, POOR};
use dss_analysis::stability::{StabilityOptions, analyse};
use num_complex::Complex64;

fn cfg(text: &str, overrides: &[&str]) -> TestConfig {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    TestConfig::from_toml(text, "paper", Path::new("."), &o).unwrap()
}

fn near(p: &[Complex64], want: Complex64, tol: f64) -> bool {
    p.iter().any(|z| (z - want).norm() < tol)
}

#[test]
fn the_paper_cases_as_the_linear_analysis_sees_them() {
    let opts = StabilityOptions::default();
    let acc = analyse(&cfg(ACCURATE, &[]), &opts).unwrap();
    let lsc = acc.scheme("lsc").unwrap();
    assert!(lsc.stable && lsc.pade.agrees);
    assert!(near(&lsc.poles, Complex64::new(-0.0068, 2.4597), 1e-3));
    let s = lsc.sampled.as_ref().unwrap();
    assert!(s.stable && s.spectral_radius < 1.0);
    // The sampled loop loses stability about half a sample earlier than the continuous one (the
    // hold), at a delay it can be set to (the rig's interpolation needs τ ≥ T). The headline is
    // the sampled loop's; the continuous τ_cr is the closed form of the error loop.
    assert_eq!(lsc.verdict_of, "sampled");
    let (tc, ts) = (lsc.continuous.tau_cr_s.unwrap(), s.tau_cr_s.unwrap());
    assert_eq!(lsc.tau_cr_s, Some(ts));
    assert!((tc - 13.654e-3).abs() < 1e-6, "{tc}");
    assert!(tc - ts > 0.2e-3 && tc - ts < 1.0e-3, "{tc} vs {ts}");
    // Delay margin of each loop: its τ_cr minus the configured 6 ms.
    assert!((lsc.delay_margin_s.unwrap() - (ts - 6e-3)).abs() < 1e-9);
    assert!((lsc.continuous.delay_margin_s.unwrap() - (tc - 6e-3)).abs() < 1e-9);
    // The sampled phase margin is the continuous one less the hold's half sample at the crossover
    // (ω_c T/2 = 2.9° at 101.7 rad/s), to within the sampled controllers' own phase.
    let (pc, ps) = (
        lsc.continuous.phase_margin_deg.unwrap(),
        lsc.phase_margin_deg.unwrap(),
    );
    let hold = (101.69 * 0.5e-3_f64).to_degrees();
    assert!((pc - hold - ps).abs() < 1.0, "{pc} − {hold} vs {ps}");
    // The gain margins agree to a fraction of a dB.
    let (gc, gs) = (
        lsc.continuous.gain_margin_db.unwrap(),
        lsc.gain_margin_db.unwrap(),
    );
    assert!(gs < gc && gc - gs < 1.0, "{gc} vs {gs}");
    // HS: unstable with the actuator lag even without delay; 3.1 ms with a pure delay, against
    // the 2ζ_p/ω_p = 2.24 ms estimate.
    let hs = acc.scheme("hs").unwrap();
    assert!(!hs.stable);
    // Unstable at every delay: no τ_cr, said so (not the search's lower bound).
    assert_eq!(hs.tau_cr_s, None);
    assert!(hs.unstable_at_every_delay && !hs.stable_at_every_delay);
    assert!(hs.continuous.unstable_at_every_delay && hs.continuous.tau_cr_s.is_none());
    assert_eq!(hs.exact.tau_cr_s, Some(0.0));
    assert!(
        hs.verdict()
            .tau_cr_text()
            .contains("unstable at every delay")
    );
    assert!((hs.tau_cr_approx_s.unwrap() - 354.6 / 158.4e3).abs() < 1e-12);
    assert!((hs.tau_cr_pure_delay_s.unwrap() - 3.1073e-3).abs() < 1e-6);
    assert!(near(&hs.poles, Complex64::new(0.0600, 6.4299), 1e-3));
    assert!(near(&hs.poles, Complex64::new(0.0353, 2.4589), 1e-3));
    assert!(!hs.sampled.as_ref().unwrap().bounded);
    // LSC with poor estimates: stable with the elastic storey, unstable with its tangent halved
    // (the trilinear's second branch); NLSC does not care.
    let poor = analyse(&cfg(POOR, &[]), &opts).unwrap();
    assert!(poor.scheme("lsc").unwrap().stable);
    let soft = analyse(
        &cfg(POOR, &[]),
        &StabilityOptions {
            linearisation: Linearisation {
                numerical_stiffness: 0.5,
                specimen_stiffness: 1.0,
            },
            ..StabilityOptions::default()
        },
    )
    .unwrap();
    let l = soft.scheme("lsc").unwrap();
    assert!(!l.stable);
    assert!(near(&l.poles, Complex64::new(0.2360, 5.3080), 1e-3));
    assert!(!l.sampled.as_ref().unwrap().bounded);
    let n = soft.scheme("nlsc").unwrap();
    assert!(n.stable && n.sampled.as_ref().unwrap().stable);
    assert!((n.continuous.tau_cr_s.unwrap() - 13.649e-3).abs() < 1e-5);
    assert!((n.tau_cr_s.unwrap() - 13.173e-3).abs() < 1e-5);
}

#[test]
fn hidden_modes_are_reported_and_kept() {
    let r = analyse(&cfg(ACCURATE, &[]), &StabilityOptions::default()).unwrap();
    let lsc = r.scheme("lsc").unwrap();
    // K_e's zeros sit on the design model's numerical mode (0.5 % from the true one) and on the
    // transfer system's pole (exactly): the closed loop keeps poles there, stable.
    let num = lsc
        .hidden_modes
        .iter()
        .find(|h| h.pole_of.contains("numerical substructure"))
        .unwrap();
    assert!(num.separation > 1e-3 && num.separation < 1e-2);
    assert!(num.stable);
    let ts = lsc
        .hidden_modes
        .iter()
        .find(|h| h.pole_of.contains("transfer system"))
        .unwrap();
    assert_eq!(ts.separation, 0.0);
    assert!(near(&lsc.poles, Complex64::new(-75.0, 0.0), 1e-9));
    // The free–free double pole at s = 0 is in the loop (not hidden): no closed-loop pole at 0.
    assert!(!lsc.hidden_modes.iter().any(|h| h.pole.norm() == 0.0));
    assert!(lsc.poles.iter().all(|p| p.norm() > 1e-3));
    // The characteristic quasi-polynomial keeps them: p₀ has the exact double root at s = 0 of the
    // free–free numerical substructure, p₁ none, so that Δ(0) ≠ 0.
    let c = cfg(ACCURATE, &[]);
    let truth =
        dss_analysis::models::TrueSubstructures::new(&c, &Linearisation::default()).unwrap();
    let d = dss::simulation::design(&c).unwrap();
    for kind in [SchemeKind::Lsc, SchemeKind::NlscReduced, SchemeKind::Hs] {
        let lp =
            dss_analysis::loops::DelayLoop::new(kind, &truth, Some(&d), &c.controller.hs).unwrap();
        let zeros = |r: &[Complex64]| r.iter().filter(|z| z.norm() == 0.0).count();
        let want = if kind == SchemeKind::NlscReduced {
            4
        } else {
            2
        };
        assert_eq!(zeros(&lp.p0.roots), want, "{kind:?}: p₀ roots at 0");
        assert_eq!(zeros(&lp.p1.roots), 0, "{kind:?}: p₁ roots at 0");
    }
    // The outside-loop feed-forward K_dd has stable poles.
    assert!(lsc.outside_loop[0].poles.iter().all(|p| p.re < 0.0));
}

#[test]
fn block_form_nlsc_is_the_reduced_form_plus_hidden_modes() {
    let opts = StabilityOptions {
        schemes: Some(vec![SchemeKind::NlscReduced]),
        ..StabilityOptions::default()
    };
    let red = analyse(&cfg(POOR, &[]), &opts).unwrap();
    let blk = analyse(
        &cfg(POOR, &["controller.nlsc_form=block"]),
        &StabilityOptions {
            schemes: Some(vec![SchemeKind::NlscBlock]),
            ..StabilityOptions::default()
        },
    )
    .unwrap();
    let (r, b) = (&red.schemes[0], &blk.schemes[0]);
    assert_eq!(b.form.as_deref(), Some("block"));
    // Every pole of the reduced form is a pole of the block form...
    for p in &r.poles {
        assert!(near(&b.poles, *p, 1e-6 * p.norm().max(1.0)), "{p} missing");
    }
    // ...the others are hidden modes of the block form (exact cancellations), all stable.
    assert_eq!(b.poles.len() - r.poles.len(), 2 * 4 + 3 - 2);
    let extra: Vec<Complex64> = b
        .poles
        .iter()
        .filter(|p| !near(&r.poles, **p, 1e-6 * p.norm().max(1.0)))
        .copied()
        .collect();
    for p in &extra {
        assert!(p.re < 0.0);
    }
    assert_eq!(
        r.continuous.tau_cr_s.map(|t| (1e9 * t).round()),
        b.continuous.tau_cr_s.map(|t| (1e9 * t).round())
    );
    // Sampled, the two forms are different discrete controllers (the block form's Tustin
    // parallel model is not the reduced form discretised): their critical delays agree to a
    // microsecond, not exactly.
    let (rs, bs) = (r.tau_cr_s.unwrap(), b.tau_cr_s.unwrap());
    assert!((rs - bs).abs() < 1e-6, "{rs} vs {bs}");
    // Sampled: the Tustin differentiator of the parallel model's improper path puts an
    // eigenvalue at z = −1 — bounded, never decaying.
    let sb = b.sampled.as_ref().unwrap();
    assert!(sb.bounded && !sb.stable);
    assert!(
        sb.on_unit_circle
            .iter()
            .any(|z| (z + Complex64::new(1.0, 0.0)).norm() < 1e-9)
    );
    let sr = r.sampled.as_ref().unwrap();
    assert!(sr.stable);
}

#[test]
fn json_has_the_documented_keys() {
    let r = analyse(&cfg(ACCURATE, &[]), &StabilityOptions::default()).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    let schemes = v["schemes"].as_array().unwrap();
    let names: Vec<&str> = schemes
        .iter()
        .map(|s| s["scheme"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["hs", "lsc", "nlsc"]);
    assert_eq!(v["configured_scheme"], "nlsc");
    for s in schemes {
        assert!(s["stable"].is_boolean());
        assert!(s.get("tau_cr_s").is_some());
        assert_eq!(s["verdict_of"], "sampled");
        for k in ["unstable_at_every_delay", "stable_at_every_delay"] {
            assert!(s[k].is_boolean() && s["continuous"][k].is_boolean(), "{k}");
        }
        for k in [
            "stable",
            "tau_cr_s",
            "gain_margin",
            "gain_margin_db",
            "gain_margin_lower",
            "gain_margin_lower_db",
            "phase_margin_deg",
            "delay_margin_s",
            "tau_limit_s",
        ] {
            assert!(s["continuous"].get(k).is_some(), "continuous.{k}");
        }
        // The paper's LSC and NLSC are conditionally stable (their error loops need enough gain).
        if s["scheme"] != "hs" {
            let low = s["gain_margin_lower"].as_f64().unwrap();
            assert!(low > 0.0 && low < 1.0, "{low}");
            let db = s["gain_margin_lower_db"].as_f64().unwrap();
            assert!(db < 0.0);
            // The continuous loop's, from its phase crossovers (an independent computation),
            // within a fraction of a dB (-32.15 / -32.14 dB LSC, -17.40 / -17.33 dB NLSC).
            let c = s["continuous"]["gain_margin_lower_db"].as_f64().unwrap();
            assert!((db - c).abs() < 0.2, "sampled {db} dB, continuous {c} dB");
        }
        let p = s["poles"].as_array().unwrap();
        assert!(p.iter().all(|z| z.as_array().unwrap().len() == 2));
        assert!(s["sampled"]["poles_z"].is_array());
    }
    assert!(schemes[0]["tau_cr_approx_s"].is_number());
    assert!(schemes[1].get("tau_cr_approx_s").is_none());
    // With a configured HS compensation the compensated loop is analysed too.
    let r = analyse(
        &cfg(ACCURATE, &["controller.hs={ order = 2, horizon = 0.0185 }"]),
        &StabilityOptions::default(),
    )
    .unwrap();
    let c = r.scheme("hs-compensated").unwrap();
    assert!(c.stable && c.sampled.as_ref().unwrap().stable);
}
