//! The linear verdict is the virtual test's: across the sampled loop's critical delay, for HS, LSC
//! and NLSC, with a slow servo-valve and with a fast actuator, `dss analyze stability` says
//! "unstable" exactly where the virtual test (the engine with the real controller, integrator and
//! virtual rig) grows — and the continuous idealisation, which used to be the headline, does not.
//!
//! The substructures are linear (the storey's hysteresis replaced by its initial stiffness) and the
//! sensors ideal, so that a linearly unstable loop cannot be held bounded by hysteresis or hidden
//! by quantisation: the comparison is of the same loop.
//!
//! **The virtual test's verdict.** The test is excited by one short acceleration pulse (a 20 ms
//! Hann pulse, broadband up to ~100 Hz: every mode of the loop is excited) and then vibrates
//! freely for [`FREE_S`] seconds. It is *unstable* if the engine stopped it (error, displacement or
//! rig limit, error growth), or if its error grows: the largest |e| over the last
//! [`WINDOW_S`] seconds exceeds twice that over [`WINDOW_S`] seconds early in the free vibration.
//! For a linear loop in free vibration this is the eigenvalue question itself: a stable loop's
//! response is a sum of decaying modes (the windows are longer than the slowest structural period,
//! 2.6 s, so beating cannot double a window's peak), an unstable one contains a growing mode that
//! overtakes everything. The growth rates at ±0.1 ms from the boundary (printed with
//! `--nocapture`: about ±0.37 1/s for LSC and NLSC, which the engine's own growth check stops at
//! 14 s) give factors of e^{±8} over the free vibration; HS, whose boundary is in a structural mode
//! of 20 t, is checked on a light structure with a longer record (see [`FAST_HS_LIGHT`]).

use std::path::Path;

use dss::TestConfig;
use dss::clock::VirtualClock;
use dss::engine::{self, ch};
use dss_analysis::reproduce::ACCURATE;
use dss_analysis::stability::{SchemeStability, StabilityOptions, analyse, configured_kind};
use dss_rig::VirtualRig;
use dss_structure::build_realtime;

/// Free vibration after the pulse (s), unless a case says otherwise.
const FREE_S: f64 = 24.0;
/// Length of the windows compared (s).
const WINDOW_S: f64 = 3.0;

/// The linear paper test with ideal sensors, a scheme and rig overrides.
fn config(scheme: &str, rig: &[&str], delay: Option<f64>, free_s: f64) -> TestConfig {
    let mut o: Vec<String> = vec![
        "numerical.storeys=[{ damping = 354.6, hysteresis = { model = \"linear\", k = 158400.0 } }]"
            .to_string(),
        "rig.sensors.lvdt={ range = 0.12, bits = 0, noise_std = 0.0, offset = 0.0 }".to_string(),
        "rig.sensors.load_cell={ range = 25000.0, bits = 0, noise_std = 0.0, offset = 0.0 }"
            .to_string(),
        format!("controller.scheme={scheme}"),
        "reference.enabled=false".to_string(),
        format!("duration={free_s}"),
    ];
    o.extend(rig.iter().map(|s| s.to_string()));
    if let Some(d) = delay {
        o.push(format!("rig.delay={d:e}"));
    }
    TestConfig::from_toml(ACCURATE, "linear", Path::new("."), &o).unwrap()
}

/// The description's own scheme, analysed (the headline and the continuous figures).
fn analysis(cfg: &TestConfig) -> SchemeStability {
    let opts = StabilityOptions {
        schemes: Some(vec![configured_kind(cfg)]),
        critical_delays: false,
        ..StabilityOptions::default()
    };
    analyse(cfg, &opts).unwrap().schemes.remove(0)
}

/// One 20 ms Hann pulse of ground acceleration, then rest.
fn pulse(ts: f64, total_s: f64) -> Vec<f64> {
    let n = (total_s / ts).round() as usize;
    let w = (0.02 / ts).round() as usize;
    (0..n)
        .map(|k| {
            if k < w {
                let x = std::f64::consts::PI * k as f64 / w as f64;
                0.1 * x.sin().powi(2)
            } else {
                0.0
            }
        })
        .collect()
}

/// The virtual test: `Some(why)` if unstable (stopped by the engine, or its error grows).
fn virtual_verdict(cfg: &TestConfig) -> (bool, String) {
    let design = match cfg.controller.scheme {
        dss::config::Scheme::Hs => None,
        _ => Some(dss::simulation::design(cfg).unwrap()),
    };
    let ts = cfg.sample_time;
    let ground = pulse(ts, cfg.duration.unwrap_or(FREE_S));
    let mut controller = dss::simulation::build_controller(cfg, design.as_ref()).unwrap();
    let mut numerical = build_realtime(&cfg.numerical, &cfg.integrator, ts).unwrap();
    let mut rig = VirtualRig::new(&cfg.rig).unwrap();
    let out = engine::run(
        numerical.as_mut(),
        controller.as_mut(),
        &mut rig,
        &mut VirtualClock::new(),
        &ground,
        &cfg.limits,
        &mut |_, _| {},
    )
    .unwrap();
    if out.steps < ground.len() {
        return (
            true,
            format!(
                "stopped at {:.2} s: {:?}",
                out.steps as f64 * ts,
                out.outcome
            ),
        );
    }
    let e = out.record.column(ch::E);
    let w = (WINDOW_S / ts).round() as usize;
    let start = (1.0 / ts).round() as usize;
    let peak = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let early = peak(&e[start..start + w]);
    let late = peak(&e[e.len() - w..]);
    let ratio = late / early;
    (
        !ratio.is_finite() || ratio > 2.0,
        format!("max |e|: {early:.3e} m early, {late:.3e} m late (ratio {ratio:.3e})"),
    )
}

struct Case {
    name: &'static str,
    rig: &'static [&'static str],
    free_s: f64,
}

/// A 30 Hz servo-valve stage behind the paper's first-order actuator.
const SERVO_VALVE: Case = Case {
    name: "30 Hz servo-valve",
    rig: &[
        "rig.transfer={ model = \"first-order\", a = 75.0, servo_valve = { frequency = 30.0, damping = 0.7 } }",
    ],
    free_s: FREE_S,
};

/// The issue's fast actuator: a = 3000 1/s, and the design knows it (b = a/4 = 750 1/s). HS has a
/// boundary (2.27 ms sampled, 2.77 ms continuous); LSC and NLSC, stable to 1.28 ms as continuous
/// loops, are unstable at every delay as they run (the rig's smallest delay is 1 ms).
const FAST: Case = Case {
    name: "fast actuator a = 3000 1/s",
    rig: &[
        "rig.transfer={ model = \"first-order\", a = 3000.0 }",
        "design.transfer={ a = 3000.0 }",
    ],
    free_s: FREE_S,
};

/// The fast actuator with the paper's error loop (b = 18.75 1/s), whose boundary lies above the
/// rig's smallest delay (13.18 ms sampled).
const FAST_PAPER_LOOP: Case = Case {
    name: "fast actuator a = 3000 1/s, b = 18.75 1/s",
    rig: &[
        "rig.transfer={ model = \"first-order\", a = 3000.0 }",
        "design.transfer={ a = 3000.0 }",
        "controller.b=18.75",
    ],
    free_s: FREE_S,
};

/// HS on the fast actuator. With the paper's 20 t structure HS loses stability in its isolation
/// mode, whose growth rate changes by only about 0.002 1/s per ms of delay (the specimen's
/// negative damping k_p Δτ against 20 t of modal mass): a growth the virtual test shows only
/// after thousands of seconds at ±0.1 ms. A light numerical substructure (2 × 300 kg; lighter ones are stabilised by the delay) makes the
/// same boundary show within four minutes of simulated time (±0.006 1/s at ±0.1 ms: factors
/// of 4.6 and 0.2 over the record).
const FAST_HS_LIGHT: Case = Case {
    name: "fast actuator a = 3000 1/s, HS on a 2 × 300 kg structure",
    rig: &[
        "rig.transfer={ model = \"first-order\", a = 3000.0 }",
        "numerical.masses=[300.0, 300.0]",
    ],
    free_s: 240.0,
};

/// The delays compared: 2 ms apart across the sampled boundary, and 0.1 ms either side of it.
const OFFSETS: [f64; 4] = [-1e-3, 1e-3, -1e-4, 1e-4];

/// Check one scheme on one rig at the offsets around its sampled critical delay; the number of
/// delays at which the continuous verdict would have been wrong.
fn check(case: &Case, scheme: &str) -> usize {
    let base = analysis(&config(scheme, case.rig, None, case.free_s));
    let mut wrong_continuous = 0;
    let delays: Vec<f64> = match base.tau_cr_s {
        Some(t) => OFFSETS.iter().map(|d| t + d).collect(),
        // No boundary: two delays a loop unstable at every delay is unstable at.
        None => {
            assert!(
                base.unstable_at_every_delay,
                "{} {scheme}: no critical delay, and not unstable everywhere: {}",
                case.name,
                base.verdict().tau_cr_text()
            );
            let lo = base.sampled.as_ref().unwrap().tau_min_s;
            vec![lo, lo + 5e-3]
        }
    };
    for tau in delays {
        let cfg = config(scheme, case.rig, Some(tau), case.free_s);
        let a = analysis(&cfg);
        let (unstable, why) = virtual_verdict(&cfg);
        let s = a.sampled.as_ref().unwrap();
        let sigma = s
            .poles_s
            .iter()
            .map(|p| p.re)
            .fold(f64::NEG_INFINITY, f64::max);
        eprintln!(
            "{} {scheme} τ = {:.4} ms: analysis {} (ρ = {:.6}, Re s = {sigma:+.3} 1/s; continuous {}, {}), virtual test {} ({why})",
            case.name,
            1e3 * tau,
            if a.stable { "stable" } else { "unstable" },
            s.spectral_radius,
            if a.continuous.stable {
                "stable"
            } else {
                "unstable"
            },
            a.continuous.tau_cr_text(),
            if unstable { "unstable" } else { "stable" },
        );
        assert_eq!(
            a.stable, !unstable,
            "{} {scheme} at τ = {tau}: the analysis says stable = {}, the virtual test {why}",
            case.name, a.stable
        );
        if a.continuous.stable != a.stable {
            wrong_continuous += 1;
        }
    }
    wrong_continuous
}

#[test]
fn servo_valve_verdicts_are_the_virtual_tests() {
    let mut wrong = 0;
    for scheme in ["hs", "lsc", "nlsc"] {
        wrong += check(&SERVO_VALVE, scheme);
    }
    // Between the sampled and the continuous boundary the continuous idealisation says stable
    // while the test grows (at least at +0.1 ms for LSC and NLSC).
    assert!(wrong >= 2, "{wrong}");
}

#[test]
fn fast_actuator_verdicts_are_the_virtual_tests() {
    // LSC and NLSC at 1 ms: the continuous loop says stable, wrongly (the issue's case).
    let mut wrong = 0;
    for scheme in ["lsc", "nlsc"] {
        wrong += check(&FAST, scheme);
    }
    assert!(wrong >= 2, "{wrong}");
    let mut wrong = 0;
    for scheme in ["lsc", "nlsc"] {
        wrong += check(&FAST_PAPER_LOOP, scheme);
    }
    assert!(wrong >= 2, "{wrong}");
    // HS between its sampled and continuous boundaries at +0.1 ms.
    assert!(check(&FAST_HS_LIGHT, "hs") >= 1);
}

/// The paper's rig with the paper's design at 13.2 ms: the issue's case. The continuous loop says
/// stable (τ_cr 13.65 ms), the sampled loop and the virtual test do not.
#[test]
fn the_paper_rig_at_13_2_ms_is_unstable_as_the_test_is() {
    for scheme in ["lsc", "nlsc"] {
        let cfg = config(scheme, &[], Some(0.0132), FREE_S);
        let a = analysis(&cfg);
        assert!(a.continuous.stable, "{scheme}");
        assert!(!a.stable, "{scheme}");
        let (unstable, why) = virtual_verdict(&cfg);
        assert!(unstable, "{scheme}: {why}");
    }
}

/// Case 1 of the RTHS benchmark (Silva et al. 2020: a three-storey frame on a fifth-order
/// servo-hydraulic plant with control–structure interaction, 4096 Hz) with the block-form NLSC
/// that `dss tune` chose for it (β = 555 1/s, b = 69.4 1/s, corner 5550 rad/s), ideal sensors.
/// Its closed loop has a double pole at z = 1 (the block form's double integrator) and hidden
/// modes the loop cannot move; judged eigenvalue by eigenvalue against 1e-9, round-off made the
/// sampled analysis report τ_cr = 0.039 ms, a gain margin of 0.07 dB and a dozen scattered
/// "stable" delay intervals. The virtual test completes up to 1.6 ms and diverges at 1.9 ms.
const RTHS_CASE_1_NLSC: &str = r#"
sample_time = 0.000244140625
duration = 24.0
title = "RTHS benchmark, case 1, nlsc"
[controller]
b = 69.3781855860408
beta = 555.0254846883264
nlsc_form = "block"
properness_corner = 5550.254846883264
scheme = "nlsc"
[controller.hs]
horizon = 0.0
order = 0
[design.physical]
damping = 114.22086714782024
mass = 29.13
stiffness = 1190000.0
[design.transfer]
den = [29.13, 12590.599867147821, 8421776.502399411, 2328489633.084145, 543546586039.86615, 21675605752000.0]
num = [21838486300000.0]
[limits]
stop_on_rig_limits = true
[numerical]
damping = [[13970.054878152056, -7873.031460913151, 440.4514988426247], [-7873.031460913151, 14943.622937895665, -6348.672096305331], [440.45149884262497, -6348.672096305332, 7223.101316804461]]
interface_dof = 0
interface_ground_mass = 29.13
mass = [[970.87, 0.0, 0.0], [0.0, 1000.0, 0.0], [0.0, 0.0, 1000.0]]
stiffness = [[24864883.879603837, -23133938.877108198, 5937035.463339146], [-23133938.877108198, 32560774.186380334, -14419970.777236981], [5937035.463339146, -14419970.777236985, 9267275.506224312]]
[reference]
enabled = false
[rig]
delay = 0.0
interpolation = "hold"
substeps = 1
[rig.limits]
force = 8900.0
stroke = 0.038
[rig.sensors.load_cell]
bits = 0
noise_std = 0.0
range = 10000.0
[rig.sensors.lvdt]
bits = 0
noise_std = 0.0
range = 0.038
[rig.specimen]
damping = 114.22086714782024
mass = 29.13
stiffness = 1190000.0
[rig.transfer]
a1_beta0 = 21283000000000.0
a2 = 4229700.0
a3 = 3.3
beta1 = 425.0
beta2 = 99976.0
gain = 1.0261
model = "silva2020"
"#;

#[test]
fn a_double_pole_at_z_1_and_hidden_modes_do_not_scatter_the_benchmark_verdict() {
    let cfg = |delay: f64| {
        TestConfig::from_toml(
            RTHS_CASE_1_NLSC,
            "rths-case-1-nlsc",
            Path::new("."),
            &[format!("rig.delay={delay:e}")],
        )
        .unwrap()
    };
    let base = analysis(&cfg(0.0));
    let s = base.sampled.as_ref().unwrap();
    assert!(s.bounded, "{s:?}");
    // One interval from the smallest delay to τ_cr, as the virtual tests below find.
    assert_eq!(s.stable_intervals_s.len(), 1, "{:?}", s.stable_intervals_s);
    let tau_cr = base.tau_cr_s.unwrap();
    assert!(tau_cr > 1.6e-3 && tau_cr < 1.9e-3, "{tau_cr}");
    // A gain margin of the loop's moved modes, not of round-off (LSC's is 11.8 dB here).
    assert!(s.gain_margin.unwrap() > 2.0, "{:?}", s.gain_margin);
    assert!(!s.hidden_modes_z.is_empty());
    for tau in [1e-4, 1e-3, tau_cr - 1e-4, tau_cr + 1e-4, tau_cr + 1e-3] {
        let c = cfg(tau);
        let a = analysis(&c);
        let (unstable, why) = virtual_verdict(&c);
        eprintln!(
            "benchmark case 1 nlsc τ = {:.4} ms: analysis {}, virtual test {} ({why})",
            1e3 * tau,
            if a.stable { "stable" } else { "unstable" },
            if unstable { "unstable" } else { "stable" }
        );
        assert_eq!(a.stable, !unstable, "τ = {tau}: {why}");
    }
}

/// The lower gain margin is where a weaker rig makes the test grow. The linear-rig example's
/// actuator is `F = N_w/D · w + N_x/D · x_p`: scaling `N_w` (the servo-valve's flow gain) scales
/// exactly the command into the rig, the factor the gain margins are defined on. NLSC on it is
/// conditionally stable (its lower gain margin is about ×0.136, −17.4 dB); 20 % below that factor
/// the analysis and the virtual test both say unstable, 25 % above it both say stable.
#[test]
fn the_lower_gain_margin_is_where_a_weaker_rig_grows() {
    const N_W: f64 = 1.49252775e9;
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/linear-rig.toml"),
    )
    .unwrap();
    let cfg = |gain: f64| {
        let o = [
            "numerical.storeys.0.hysteresis={ model = \"linear\", k = 158400.0 }".to_string(),
            "rig.sensors.lvdt={ range = 0.12, bits = 0, noise_std = 0.0, offset = 0.0 }"
                .to_string(),
            "rig.sensors.load_cell={ range = 25000.0, bits = 0, noise_std = 0.0, offset = 0.0 }"
                .to_string(),
            "reference.enabled=false".to_string(),
            // The boundary's mode is the slow one near 1 Hz: at 0.8 × the margin it grows at
            // 0.023 1/s, a factor of about 15 over two minutes of free vibration.
            "duration=120.0".to_string(),
            format!("rig.transfer.num_command=[{:e}]", N_W * gain),
        ];
        TestConfig::from_toml(&text, "linear-rig", Path::new("."), &o).unwrap()
    };
    let base = analysis(&cfg(1.0));
    assert!(base.stable);
    let low = base
        .gain_margin_lower
        .expect("NLSC on this rig is conditionally stable");
    assert!(low > 0.05 && low < 0.5, "{low}");
    assert!((base.gain_margin_lower_db.unwrap() - 20.0 * low.log10()).abs() < 1e-12);
    for (factor, stable) in [(0.8, false), (1.25, true)] {
        let c = cfg(low * factor);
        let a = analysis(&c);
        let (unstable, why) = virtual_verdict(&c);
        let p = a.sampled.as_ref().unwrap().poles_s.iter().copied();
        let top = p.max_by(|x, y| x.re.total_cmp(&y.re)).unwrap();
        eprintln!(
            "linear rig, N_w × {:.4} ({factor} × the lower gain margin): analysis {} (dominant pole \
             {top:.4} 1/s), virtual test {} ({why})",
            low * factor,
            if a.stable { "stable" } else { "unstable" },
            if unstable { "unstable" } else { "stable" }
        );
        assert_eq!(
            a.stable, stable,
            "analysis at {factor} × the lower gain margin"
        );
        assert_eq!(
            !unstable, stable,
            "virtual test at {factor} × the lower margin: {why}"
        );
    }
}
