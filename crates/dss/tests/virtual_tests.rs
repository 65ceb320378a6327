//! End-to-end virtual tests of the paper's configurations (built-in ground motion; the Kobe record
//! where `DSS_SHARED_DIR` points at the shared data).

use std::path::{Path, PathBuf};

use dss::engine::ch;
use dss::{TestConfig, simulate};

fn example(name: &str, overrides: &[&str]) -> TestConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    TestConfig::load(&path, &o).unwrap()
}

fn kobe() -> Option<PathBuf> {
    let dir = std::env::var_os("DSS_SHARED_DIR").filter(|d| !d.is_empty())?;
    let p = Path::new(&dir).join("ground-motions/kobe.txt");
    p.exists().then_some(p)
}

/// The acceptance: NLSC with accurate estimates tracks within 1 mm and its x_n matches the
/// monolithic (emulated-system) reference within 2 mm.
#[test]
fn nlsc_accurate_tracks_and_matches_the_reference() {
    let sim = simulate(&example("enokida2016.toml", &[]), &mut |_, _| {}).unwrap();
    let s = &sim.summary;
    assert!(s.outcome.is_completed(), "{s:?}");
    assert_eq!(s.steps, 40_001);
    assert!(
        s.max_abs_error_m < 1e-3,
        "max |e| = {} m",
        s.max_abs_error_m
    );
    let vs_ref = s.max_abs_error_vs_reference_m.unwrap();
    assert!(vs_ref < 2e-3, "|x_n - reference| = {vs_ref} m");
    // The structure really yields: the storey drift passes the trilinear's first breakpoint.
    assert!(s.peak_drift_m[0] > 0.015, "peak drift {:?}", s.peak_drift_m);
    // and the motion is strong enough to matter
    assert!(s.peak_x_n_m > 0.05);
}

/// NLSC's robustness (Fig. 8): with c_p and k_p estimated ten times too large it behaves exactly as
/// with accurate estimates, because its reduced form does not depend on them; LSC loses the test
/// (Fig. 7).
#[test]
fn poor_estimates_break_lsc_but_not_nlsc() {
    let good = simulate(&example("enokida2016.toml", &[]), &mut |_, _| {}).unwrap();
    let nlsc = simulate(&example("enokida2016-poor.toml", &[]), &mut |_, _| {}).unwrap();
    assert!(nlsc.summary.outcome.is_completed());
    assert!(nlsc.summary.max_abs_error_m < 1e-3);
    let (a, b) = (
        good.outcome.record.column(ch::U),
        nlsc.outcome.record.column(ch::U),
    );
    assert_eq!(
        a, b,
        "NLSC's command does not depend on the physical estimates"
    );
    let lsc = simulate(
        &example("enokida2016-poor.toml", &["controller.scheme=lsc"]),
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(
        lsc.summary.outcome.kind,
        dss::OutcomeKind::TrackingLost,
        "{:?}",
        lsc.summary
    );
    let reason = lsc.summary.outcome.reason.clone();
    assert!(reason.contains("tracking lost"), "{reason}");
    // The figure that decided it, beside its threshold.
    let tr = &lsc.summary.tracking;
    assert!(
        tr.worst_relative_error.unwrap() > tr.max_relative_error,
        "{tr:?}"
    );
    // The data up to the stop are kept.
    let stop = lsc.summary.outcome.stopped_at_s().unwrap();
    assert_eq!(lsc.outcome.record.len(), lsc.summary.steps);
    let t = lsc.outcome.record.column(ch::T);
    assert!((t[t.len() - 1] - stop).abs() < 1e-12);
}

#[test]
fn lsc_accurate_is_stable_and_less_accurate_than_nlsc() {
    let lsc = simulate(
        &example("enokida2016.toml", &["controller.scheme=lsc"]),
        &mut |_, _| {},
    )
    .unwrap();
    assert!(lsc.summary.outcome.is_completed());
    assert!(
        lsc.summary.max_abs_error_m < 5e-3,
        "{}",
        lsc.summary.max_abs_error_m
    );
    assert!(lsc.summary.max_abs_error_m > 5.0 * 0.122e-3);
}

/// The block-diagram form (parallel linear model, σ̈ fed back) and the reduced form command the
/// same actuator motion in the loop (they differ only by how the integrator's x, v, a relate).
#[test]
fn block_and_reduced_nlsc_agree_in_the_loop() {
    let red = simulate(&example("enokida2016.toml", &[]), &mut |_, _| {}).unwrap();
    let blk = simulate(
        &example("enokida2016.toml", &["controller.nlsc_form=block"]),
        &mut |_, _| {},
    )
    .unwrap();
    assert!(blk.summary.outcome.is_completed());
    let (a, b) = (
        red.outcome.record.column(ch::U),
        blk.outcome.record.column(ch::U),
    );
    let peak = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(
        diff < 2e-3 * peak,
        "max |u_block - u_reduced| = {diff} m (peak {peak} m)"
    );
    // The block form reports the nonlinear signal; it is zero until the storey yields.
    let sigma = blk.outcome.record.column(ch::SIGMA);
    assert!(sigma.iter().all(|v| v.is_finite()));
    let early = sigma[..1500].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let all = sigma.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    eprintln!("sigma: first 1.5 s {early:e} m, whole test {all:e} m");
    assert!(all > 1e-3);
    assert!(early < 0.05 * all);
}

/// HS with a linear storey (no hysteretic dissipation) diverges: the 6 ms delay exceeds HS's
/// critical delay. The test is stopped by the rig's stroke limit and the data are kept.
#[test]
fn hs_with_a_linear_structure_diverges_and_keeps_its_data() {
    let sim = simulate(
        &example(
            "enokida2016.toml",
            &[
                "controller.scheme=hs",
                "numerical.storeys=[{damping=354.6, hysteresis={model=\"linear\", k=158.4e3}}]",
                "ground_motion={builtin=\"default\", pga=0.5}",
                "duration=80",
            ],
        ),
        &mut |_, _| {},
    )
    .unwrap();
    let s = &sim.summary;
    assert!(!s.outcome.is_completed(), "{s:?}");
    assert!(s.steps < s.planned_steps);
    assert_eq!(sim.outcome.record.len(), s.steps);
    let e = sim.outcome.record.column(ch::E);
    assert!(e.iter().all(|v| v.is_finite()));
}

#[test]
fn kobe_x03_reproduces_the_papers_errors() {
    let Some(path) = kobe() else {
        eprintln!("skipped: DSS_SHARED_DIR is not set or has no ground-motions/kobe.txt");
        return;
    };
    let gm = format!(
        "ground_motion={{file=\"{}\", column=1, units=\"cm/s2\", scale=0.3}}",
        path.display()
    );
    let nlsc = simulate(&example("enokida2016.toml", &[&gm]), &mut |_, _| {}).unwrap();
    let lsc = simulate(
        &example("enokida2016.toml", &[&gm, "controller.scheme=lsc"]),
        &mut |_, _| {},
    )
    .unwrap();
    assert!(nlsc.summary.outcome.is_completed() && lsc.summary.outcome.is_completed());
    // The paper: 0.5 mm (NLSC) and 1.2 mm (LSC) on the real rig.
    assert!(
        nlsc.summary.max_abs_error_m < 0.5e-3,
        "{}",
        nlsc.summary.max_abs_error_m
    );
    let e_lsc = lsc.summary.max_abs_error_m;
    assert!((0.6e-3..2.4e-3).contains(&e_lsc), "LSC max |e| = {e_lsc} m");
    assert!((nlsc.summary.ground_motion.pga_m_s2 - 2.475).abs() < 0.01);
}

/// HS's compensations help: the inverse first-order actuator removes the 13 ms lag of a = 75 1/s,
/// and polynomial extrapolation over the 6 ms delay removes part of the rest.
#[test]
fn hs_compensation_reduces_the_error() {
    let run = |extra: &[&str]| {
        let mut o = vec!["controller.scheme=hs"];
        o.extend_from_slice(extra);
        simulate(&example("enokida2016.toml", &o), &mut |_, _| {})
            .unwrap()
            .summary
    };
    let plain = run(&[]);
    let inverse = run(&["controller.hs.inverse_actuator=75.0"]);
    let extrapolated = run(&["controller.hs.order=3", "controller.hs.horizon=0.006"]);
    assert!(inverse.outcome.is_completed() && extrapolated.outcome.is_completed());
    assert!(inverse.max_abs_error_m < 0.5 * plain.max_abs_error_m);
    assert!(extrapolated.max_abs_error_m < 0.8 * plain.max_abs_error_m);
    // J1 measures the remaining delay of x_p behind x_n: ≈ τ + 1/a without compensation.
    assert!(
        (plain.J1_ms - (6.0 + 1e3 / 75.0)).abs() < 1.5,
        "J1 = {}",
        plain.J1_ms
    );
    assert!(inverse.J1_ms < 0.5 * plain.J1_ms);
}
