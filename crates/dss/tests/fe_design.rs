//! The DSS design at finite-element size: the 72-DOF OpenSees frame of `examples/fe-frame.toml`
//! through the reduced interface model (`dss::design::reduction`), checked against direct complex
//! solves of the full `(−ω²M + iωC + K) x = f`, and the LSC/NLSC virtual tests on it.

use std::path::Path;

use dss::design::{Design, DesignParams, InterfaceModel, LinearModels, ReductionParams};
use dss::{TestConfig, simulate};
use dss_structure::LinearModel;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

fn example(name: &str, overrides: &[&str]) -> TestConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    TestConfig::load(&path, &o).unwrap()
}

/// Interface displacement per unit interface force and per unit ground acceleration of the full
/// model at `ω` (rad/s), by a dense complex LU of its own (independent of the crate's).
fn direct(lm: &LinearModel, w: f64) -> (Complex64, Complex64) {
    let n = lm.dofs();
    let a = DMatrix::<Complex64>::from_fn(n, n, |r, c| {
        Complex64::new(lm.k[(r, c)], 0.0) - w * w * lm.m[(r, c)]
            + Complex64::new(0.0, w) * lm.c[(r, c)]
    });
    let mut rhs = DMatrix::<Complex64>::zeros(n, 2);
    rhs[(lm.interface, 0)] = Complex64::new(1.0, 0.0);
    for r in 0..n {
        rhs[(r, 1)] = Complex64::new(lm.ground[r], 0.0);
    }
    let x = a.lu().solve(&rhs).unwrap();
    (x[(lm.interface, 0)], x[(lm.interface, 1)])
}

/// 400 frequencies, linear from 0.02 Hz to `f_max` (not the design's own checking grid).
fn frequencies(f_max: f64) -> Vec<f64> {
    (0..400)
        .map(|k| 2.0 * std::f64::consts::PI * (0.02 + (f_max - 0.02) * k as f64 / 399.0))
        .collect()
}

fn peak_relative_error(got: &[Complex64], want: &[Complex64]) -> f64 {
    let peak = want.iter().fold(0.0_f64, |a, h| a.max(h.norm()));
    let worst = got
        .iter()
        .zip(want)
        .fold(0.0_f64, |a, (g, w)| a.max((g - w).norm()));
    worst / peak
}

fn reduced(d: &Design) -> &dss::design::ReducedModel {
    match &d.interface_model {
        InterfaceModel::Reduced(r) => r,
        other => panic!("expected a reduced interface model, got {other:?}"),
    }
}

#[test]
fn the_frames_reduced_interface_model_matches_a_direct_solve() {
    let cfg = example("fe-frame.toml", &[]);
    let models = cfg.linear_models().unwrap();
    let lm = &models.numerical;
    assert_eq!(lm.dofs(), 72);
    let d = dss::simulation::design(&cfg).unwrap();
    let r = reduced(&d);
    eprintln!("{r:?}");
    assert!(r.modes < 72 && r.states < 2 * 72, "{r:?}");
    assert!(r.error_g_n <= r.tolerance && r.error_g1 <= r.tolerance);
    let grid = frequencies(r.max_frequency_hz);
    let (want_n, want_1): (Vec<_>, Vec<_>) = grid.iter().map(|&w| direct(lm, w)).unzip();
    let got = |g: &dss_lti::Zpk| -> Vec<Complex64> {
        grid.iter()
            .map(|&w| g.eval(Complex64::new(0.0, w)))
            .collect()
    };
    let (e_n, e_1) = (
        peak_relative_error(&got(&d.g_n), &want_n),
        peak_relative_error(&got(&d.g1), &want_1),
    );
    eprintln!("independent grid: Gn {e_n:.3e}, G1 {e_1:.3e}");
    // The stated error, with a margin for points between the design's own grid points.
    assert!(e_n <= 1.5 * r.tolerance, "Gn: {e_n}");
    assert!(e_1 <= 1.5 * r.tolerance, "G1: {e_1}");
    // The static correction makes both static responses exact.
    let k_inv = lm.k.clone().lu();
    let mut e_i = DVector::zeros(72);
    e_i[lm.interface] = 1.0;
    let st_n = k_inv.solve(&e_i).unwrap()[lm.interface];
    let st_1 = k_inv.solve(&lm.ground).unwrap()[lm.interface];
    assert!(
        (d.g_n.dc_gain() - st_n).abs() <= 1e-6 * st_n.abs(),
        "{st_n}"
    );
    assert!((d.g1.dc_gain() - st_1).abs() <= 1e-6 * st_1.abs(), "{st_1}");
}

/// The controllers themselves: `K_e = β(s+b)/s² / (Ḡts (1 + Ḡn Ḡp))` and
/// `K_d̈ = Ḡ1 / (Ḡts (1 + Ḡn Ḡp))` formed from the full model's direct solve.
#[test]
fn the_frames_controllers_match_the_full_model() {
    let cfg = example("fe-frame.toml", &[]);
    let models = cfg.linear_models().unwrap();
    let d = dss::simulation::design(&cfg).unwrap();
    let f_max = reduced(&d).max_frequency_hz;
    let grid = frequencies(f_max);
    let a = 2000.0; // examples/fe-frame.toml [design] transfer
    let (mp, cp, kp) = (50.0, 500.0, 2.0e7);
    let (mut got_e, mut want_e, mut got_dd, mut want_dd) = (vec![], vec![], vec![], vec![]);
    for &w in &grid {
        let s = Complex64::new(0.0, w);
        let (gn, g1) = direct(&models.numerical, w);
        let gts = a / (s + a);
        let gu = gts * (1.0 + gn * (mp * s * s + cp * s + kp));
        want_e.push(d.beta * (s + d.b) / (s * s) / gu);
        want_dd.push(g1 / gu);
        got_e.push(d.k_e.eval(s));
        got_dd.push(d.k_dd.eval(s));
    }
    let (e_e, e_dd) = (
        peak_relative_error(&got_e, &want_e),
        peak_relative_error(&got_dd, &want_dd),
    );
    eprintln!("K_e {e_e:.3e}, K_dd {e_dd:.3e}");
    assert_eq!(d.properness_stages, 0);
    assert!(e_e <= 0.02, "K_e: {e_e}");
    assert!(e_dd <= 0.02, "K_dd: {e_dd}");
}

/// A tighter tolerance keeps more modes and meets it; a bad tolerance names its key.
#[test]
fn the_reduction_follows_its_tolerance() {
    let cfg = example("fe-frame.toml", &[]);
    let models: LinearModels = cfg.linear_models().unwrap();
    let params = DesignParams::default();
    let loose = Design::with_reduction(
        &models,
        &params,
        &ReductionParams {
            tolerance: 0.05,
            ..ReductionParams::default()
        },
    )
    .unwrap();
    let tight = Design::with_reduction(
        &models,
        &params,
        &ReductionParams {
            tolerance: 1e-3,
            ..ReductionParams::default()
        },
    )
    .unwrap();
    let (l, t) = (reduced(&loose), reduced(&tight));
    eprintln!("loose {l:?}\ntight {t:?}");
    assert!(t.modes >= l.modes);
    assert!(t.error_g_n <= 1e-3 && t.error_g1 <= 1e-3);
    // The reduced NLSC form does not use the numerical model at all: identical whatever the
    // reduction (docs/design.md, "NLSC at finite-element size").
    assert_eq!(loose.reduced.k_r, tight.reduced.k_r);
    assert_eq!(
        loose.reduced.feedforward.derivative_gains,
        tight.reduced.feedforward.derivative_gains
    );
    let err = Design::with_reduction(
        &models,
        &params,
        &ReductionParams {
            tolerance: 0.0,
            ..ReductionParams::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("reduction.tolerance"), "{err}");
    let err = Design::with_reduction(
        &models,
        &params,
        &ReductionParams {
            max_frequency_hz: Some(-1.0),
            ..ReductionParams::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("reduction.max_frequency_hz"), "{err}");
}

/// The frame with the base spring on the rig, LSC and NLSC (reduced form): each completes and matches the monolithic reference (the frame with the specimen's law in place of
/// the rig) within 5 % of the peak interface displacement.
#[test]
fn lsc_and_nlsc_run_the_frame() {
    for (scheme, form) in [("nlsc", "reduced"), ("lsc", "reduced")] {
        let set = format!("controller.scheme=\"{scheme}\"");
        let set_form = format!("controller.nlsc_form=\"{form}\"");
        let sim = simulate(
            &example("fe-frame.toml", &[&set, &set_form, "duration=4.0"]),
            &mut |_, _| {},
        )
        .unwrap();
        let s = &sim.summary;
        eprintln!(
            "{scheme} ({form}): {:?} max|e| {} m, |x_n - ref| {:?} m, peak x_n {} m",
            s.outcome, s.max_abs_error_m, s.max_abs_error_vs_reference_m, s.peak_x_n_m
        );
        assert!(s.outcome.is_completed(), "{scheme}: {s:?}");
        let vs_ref = s.max_abs_error_vs_reference_m.unwrap();
        assert!(
            vs_ref <= 0.05 * s.peak_x_n_m,
            "{scheme}: |x_n - ref| {vs_ref} m of peak {} m",
            s.peak_x_n_m
        );
    }
}

/// NLSC's block form is refused at FE size, with the way out named.
#[test]
fn the_block_form_is_refused_for_a_reduced_model() {
    let cfg = example(
        "fe-frame.toml",
        &[
            "controller.scheme=\"nlsc\"",
            "controller.nlsc_form=\"block\"",
        ],
    );
    let err = match simulate(&cfg, &mut |_, _| {}) {
        Err(e) => e.to_string(),
        Ok(s) => panic!("ran: {:?}", s.summary.outcome),
    };
    assert!(err.contains("nlsc_form = \"reduced\""), "{err}");
}
