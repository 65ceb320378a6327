//! Integrators against closed forms: free vibration, harmonic steady state, energy balance,
//! convergence order, stability limits and the equivalences between schemes.

use dss_structure::{
    CentralDifference, Cr, ExplicitNewmark, HysteresisSpec, IntegratorSpec, KrAlpha,
    NewmarkOptions, RealTimeStructure, ShearBuildingSpec, SimulationMethod, StoreySpec,
    StructureError, build_realtime, energy_balance, simulate, simulate_from,
};
use std::f64::consts::PI;

/// SDOF: mass m on a base storey (k, c).
fn sdof(m: f64, k: f64, c: f64) -> ShearBuildingSpec {
    ShearBuildingSpec {
        masses: vec![m],
        base: Some(StoreySpec {
            damping: c,
            hysteresis: HysteresisSpec::Linear { k },
        }),
        storeys: vec![],
        rayleigh: None,
        interface_dof: 0,
        interface_ground_mass: 0.0,
        ground_links: vec![],
    }
}

/// 2 Hz, 5 % damped SDOF of 1000 kg.
fn sdof_2hz(zeta: f64) -> (ShearBuildingSpec, f64, f64) {
    let m = 1000.0;
    let w = 2.0 * PI * 2.0;
    (sdof(m, m * w * w, 2.0 * zeta * m * w), w, zeta)
}

fn all_methods() -> Vec<(&'static str, SimulationMethod)> {
    vec![
        ("CR", IntegratorSpec::Cr.into()),
        (
            "KR-alpha 1",
            IntegratorSpec::KrAlpha { rho_inf: 1.0 }.into(),
        ),
        (
            "KR-alpha 0.8",
            IntegratorSpec::KrAlpha { rho_inf: 0.8 }.into(),
        ),
        (
            "KR-alpha 0.5",
            IntegratorSpec::KrAlpha { rho_inf: 0.5 }.into(),
        ),
        (
            "central difference",
            IntegratorSpec::CentralDifference.into(),
        ),
        ("explicit Newmark", IntegratorSpec::ExplicitNewmark.into()),
        ("implicit Newmark", NewmarkOptions::default().into()),
    ]
}

/// Closed form of the damped free vibration from x0 (v0 = 0).
fn free_vibration(w: f64, zeta: f64, x0: f64, t: f64) -> f64 {
    let wd = w * (1.0 - zeta * zeta).sqrt();
    (-zeta * w * t).exp() * x0 * ((wd * t).cos() + zeta * w / wd * (wd * t).sin())
}

fn max_free_vibration_error(method: SimulationMethod, dt: f64, t_end: f64) -> f64 {
    let (spec, w, zeta) = sdof_2hz(0.05);
    let n = (t_end / dt).round() as usize + 1;
    let ground = vec![0.0; n];
    let x0 = 0.01;
    let r = simulate_from(&spec, method, dt, &ground, None, &[x0], &[0.0]).expect("simulate");
    (0..n)
        .map(|k| (r.x[k][0] - free_vibration(w, zeta, x0, k as f64 * dt)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn free_vibration_of_a_damped_sdof() {
    // Period and amplitude errors of these second-order schemes are O((ωΔt)²): with
    // ωΔt = 0.0126 at 1 ms the phase error after 5 s (10 cycles) is ~ 2π·10·(ωΔt)²/12 ≈ 8e-4 rad,
    // i.e. < 1e-3 of the 10 mm amplitude; the numerical damping of KR-α at this ωΔt is
    // negligible (O((ωΔt)³)). Tolerance 2e-3 x0 = 20 µm.
    //
    // CR and KR-α are different: started from a state that is not at rest (here x0 ≠ 0, so
    // a0 ≠ 0) their first step, `x1 = x0 + Δt v0 + Δt² α a0` with `α ≈ I` instead of ½, puts an
    // O(Δt) error into the velocity that then persists (their poles are those of the trapezoidal
    // rule, so it does not grow): ~ ½ ωΔt x0 = 63 µm at 1 ms. From rest with loads that start
    // at zero — every real-time test — they are second order (see `second_order_convergence`).
    for (name, m) in all_methods() {
        let e = max_free_vibration_error(m, 1e-3, 5.0);
        // The start-up error scales with α2 - ½ = γ (KR-α: γ = (3-ρ∞)/(2(1+ρ∞)), ½ for CR).
        let gamma = match m {
            SimulationMethod::Explicit(IntegratorSpec::KrAlpha { rho_inf }) => {
                (3.0 - rho_inf) / (2.0 * (1.0 + rho_inf))
            }
            _ => 0.5,
        };
        let tol = if name.starts_with("CR") || name.starts_with("KR") {
            (gamma + 0.1) * 2.0 * PI * 2.0 * 1e-3 * 0.01
        } else {
            2e-5
        };
        assert!(e < tol, "{name}: max error {e} m (tolerance {tol})");
    }
}

/// Closed form from rest of `m ẍ + c ẋ + k x = -m A sin Ωt` (particular + homogeneous parts
/// fitted to x(0) = v(0) = 0).
fn harmonic_from_rest(w: f64, zeta: f64, amp: f64, om: f64, t: f64) -> f64 {
    let r = om / w;
    let f_over_k = -amp / (w * w);
    let den = (1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2);
    let c = f_over_k * (1.0 - r * r) / den;
    let d = f_over_k * (-2.0 * zeta * r) / den;
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let a = -d;
    let b = (zeta * w * a - om * c) / wd;
    (-zeta * w * t).exp() * (a * (wd * t).cos() + b * (wd * t).sin())
        + c * (om * t).sin()
        + d * (om * t).cos()
}

fn max_forced_error(method: SimulationMethod, dt: f64, t_end: f64) -> f64 {
    let (spec, w, zeta) = sdof_2hz(0.05);
    let (amp, om) = (2.0, 2.0 * PI * 1.3);
    let n = (t_end / dt).round() as usize + 1;
    let ground: Vec<f64> = (0..n).map(|k| amp * (om * k as f64 * dt).sin()).collect();
    let r = simulate(&spec, method, dt, &ground, None).expect("simulate");
    (0..n)
        .map(|k| (r.x[k][0] - harmonic_from_rest(w, zeta, amp, om, k as f64 * dt)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn second_order_convergence() {
    // Forced response from rest (the real-time situation) against its closed form: max error
    // over 2 s at Δt and Δt/2; order = log2(e(Δt)/e(Δt/2)) must be 2 (within ±0.15).
    for (name, m) in all_methods() {
        let dts = [8e-3, 4e-3, 2e-3];
        let errs: Vec<f64> = dts.iter().map(|&dt| max_forced_error(m, dt, 2.0)).collect();
        for q in 0..2 {
            let order = (errs[q] / errs[q + 1]).log2();
            assert!(
                (order - 2.0).abs() < 0.15,
                "{name}: order {order} between dt = {} and {} (errors {errs:?})",
                dts[q],
                dts[q + 1]
            );
        }
    }
}

#[test]
fn second_order_free_vibration_for_the_non_alpha_schemes() {
    for (name, m) in all_methods() {
        if name.starts_with("CR") || name.starts_with("KR") {
            continue;
        }
        let e1 = max_free_vibration_error(m, 4e-3, 2.0);
        let e2 = max_free_vibration_error(m, 2e-3, 2.0);
        let order = (e1 / e2).log2();
        assert!((order - 2.0).abs() < 0.15, "{name}: order {order}");
    }
}

#[test]
fn harmonic_steady_state_amplitude_and_phase() {
    // m ẍ + c ẋ + k x = -m A sin Ωt  =>  x = X sin(Ωt - φ) with X = A/sqrt((ω²-Ω²)² + (2ζωΩ)²)
    // and φ = π + atan2(2ζωΩ, ω² - Ω²). After 20 s (30 decay times 1/(ζω)) the transient is
    // below 1e-12 of X; the amplitude and phase errors are O((ΩΔt)²) ≈ 1e-4.
    let (spec, w, zeta) = sdof_2hz(0.05);
    let (amp, om) = (1.0, 2.0 * PI * 1.5);
    let dt = 1e-3;
    let n = 22_000;
    let ground: Vec<f64> = (0..n).map(|k| amp * (om * k as f64 * dt).sin()).collect();
    let x_amp = amp / ((w * w - om * om).powi(2) + (2.0 * zeta * w * om).powi(2)).sqrt();
    let phi = PI + (2.0 * zeta * w * om).atan2(w * w - om * om);
    for (name, m) in all_methods() {
        let r = simulate(&spec, m, dt, &ground, None).expect("simulate");
        // Least squares fit of a sin + b cos over the last 2 s (3 whole periods).
        let (mut ss, mut sc, mut cc, mut xs, mut xc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 20_000..n {
            let t = k as f64 * dt;
            let (s, c) = ((om * t).sin(), (om * t).cos());
            let x = r.x[k][0];
            ss += s * s;
            sc += s * c;
            cc += c * c;
            xs += x * s;
            xc += x * c;
        }
        let det = ss * cc - sc * sc;
        let a = (xs * cc - xc * sc) / det;
        let b = (xc * ss - xs * sc) / det;
        // x = X sin(Ωt - φ) = X cos φ sin Ωt - X sin φ cos Ωt
        let amp_fit = a.hypot(b);
        let phi_fit = (-b).atan2(a);
        let dphi = (phi_fit - phi + PI).rem_euclid(2.0 * PI) - PI;
        assert!(
            (amp_fit - x_amp).abs() < 1e-3 * x_amp,
            "{name}: amplitude {amp_fit} vs {x_amp}"
        );
        assert!(dphi.abs() < 2e-3, "{name}: phase error {dphi} rad");
    }
}

/// A 3-storey building with trilinear storeys, fixed base.
fn three_storey_trilinear() -> ShearBuildingSpec {
    let st = |k0: f64, c: f64| StoreySpec {
        damping: c,
        hysteresis: HysteresisSpec::Trilinear {
            k0,
            d1: 0.005,
            d2: 0.015,
            k2_ratio: 0.4,
            k3_ratio: 0.05,
        },
    };
    ShearBuildingSpec {
        masses: vec![2.0e4, 2.0e4, 1.5e4],
        base: Some(st(4.0e7, 2.0e4)),
        storeys: vec![st(3.0e7, 1.5e4), st(2.0e7, 1.0e4)],
        rayleigh: Some(dss_structure::RayleighSpec::Coefficients {
            alpha: 0.1,
            beta: 1e-4,
        }),
        interface_dof: 0,
        interface_ground_mass: 0.0,
        ground_links: vec![],
    }
}

/// A deterministic, strong, broad-band synthetic motion (sum of sines with a ramp envelope).
fn synthetic_motion(n: usize, dt: f64, peak: f64) -> Vec<f64> {
    let comps = [(0.7, 0.3), (1.3, 1.1), (2.1, 2.3), (3.4, 0.7), (5.5, 1.9)];
    let raw: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let env = (t / 2.0).min(1.0) * (-(t - 6.0).max(0.0) / 3.0).exp();
            env * comps
                .iter()
                .map(|(f, ph)| (2.0 * PI * f * t + ph).sin())
                .sum::<f64>()
        })
        .collect();
    let max = raw.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    raw.iter().map(|a| a * peak / max).collect()
}

#[test]
fn energy_balance_of_a_yielding_building() {
    let spec = three_storey_trilinear();
    let dt = 1e-3;
    let ground = synthetic_motion(10_000, dt, 6.0);
    let force: Vec<f64> = (0..ground.len())
        .map(|k| 2.0e4 * (k as f64 * dt * 3.0).sin())
        .collect();
    for (name, m) in all_methods() {
        let r = simulate(&spec, m, dt, &ground, Some(&force)).expect("simulate");
        // The storeys must yield for the test to mean something.
        let max_drift = r
            .drift
            .iter()
            .flatten()
            .fold(0.0_f64, |a, b| a.max(b.abs()));
        assert!(max_drift > 0.015, "{name}: drift {max_drift}");
        let e = energy_balance(&spec, &r, &ground, Some(&force)).expect("energy");
        let scale = e.input.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        let worst = e.residual.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        // Implicit Newmark: the trapezoidal energy balance holds exactly up to the Newton
        // tolerance (1e-10 relative). Explicit schemes: the balance is violated by O(Δt²)
        // terms (and at each yield kink); 0.5 % of the input energy is a stated bound.
        let tol = if name == "implicit Newmark" {
            1e-7
        } else {
            5e-3
        };
        assert!(
            worst <= tol * scale,
            "{name}: energy residual {worst} J of {scale} J"
        );
        // Hysteretic dissipation is positive and significant.
        let last = e.hysteretic.len() - 1;
        assert!(e.hysteretic[last] > 0.05 * scale, "{name}");
    }
}

#[test]
fn central_difference_refuses_a_step_beyond_its_limit() {
    // ω = 2π·20 rad/s: limit Δt = 2/ω = 15.9 ms.
    let m = 100.0;
    let w = 2.0 * PI * 20.0;
    let spec = sdof(m, m * w * w, 10.0);
    let limit = 2.0 / w;
    for integ in [
        IntegratorSpec::CentralDifference,
        IntegratorSpec::ExplicitNewmark,
    ] {
        assert!(build_realtime(&spec, &integ, 0.99 * limit).is_ok());
        match build_realtime(&spec, &integ, 1.01 * limit) {
            Err(StructureError::UnstableTimeStep {
                dt_max, omega_max, ..
            }) => {
                assert!((dt_max - limit).abs() < 1e-9 * limit);
                assert!((omega_max - w).abs() < 1e-9 * w);
            }
            Err(e) => panic!("wrong error {e}"),
            Ok(_) => panic!("{integ:?} accepted dt beyond its limit"),
        }
        let msg = build_realtime(&spec, &integ, 0.02)
            .err()
            .map(|e| e.to_string());
        assert!(msg.is_some_and(|m| m.contains("omega_max * dt <= 2")));
    }
    // CR and KR-α are unconditionally stable for linear and softening structures.
    for integ in [IntegratorSpec::Cr, IntegratorSpec::KrAlpha { rho_inf: 0.6 }] {
        let mut s = build_realtime(&spec, &integ, 1.0).expect("unconditionally stable");
        // And indeed bounded at ωΔt = 126.
        let mut peak: f64 = 0.0;
        for k in 0..1000 {
            s.complete(if k == 0 { 1.0 } else { 0.0 }, 0.0);
            peak = peak.max(s.displacements()[0].abs());
            s.advance();
        }
        assert!(peak.is_finite() && peak < 1.0, "{integ:?}: {peak}");
    }
    // The limit uses the largest tangent: Bouc–Wen with β > γ stiffens on unloading to
    // k0 (α + (1-α) 2β/(β+γ)) = 1.5 k0 here, so the CD limit shrinks by sqrt(1.5).
    let bw = ShearBuildingSpec {
        base: Some(StoreySpec {
            damping: 10.0,
            hysteresis: HysteresisSpec::BoucWen {
                k0: m * w * w,
                dy: 0.01,
                alpha: 0.0,
                n: 1.0,
                beta: 0.75,
                gamma: 0.25,
                a: 1.0,
            },
        }),
        ..spec.clone()
    };
    let lim_bw = limit / 1.5_f64.sqrt();
    assert!(build_realtime(&bw, &IntegratorSpec::CentralDifference, 0.99 * lim_bw).is_ok());
    assert!(build_realtime(&bw, &IntegratorSpec::CentralDifference, 1.01 * lim_bw).is_err());
    // And CR loses its unconditional stability for stiffening: Ω0² (r - 1) ≤ 4 with r = 1.5,
    // i.e. Ω0 ≤ 2.83, Δt ≤ 2.83/ω = 22.5 ms.
    let lim_cr = 2.0 / (0.5_f64.sqrt() * w);
    assert!(build_realtime(&bw, &IntegratorSpec::Cr, 0.99 * lim_cr).is_ok());
    assert!(matches!(
        build_realtime(&bw, &IntegratorSpec::Cr, 1.01 * lim_cr),
        Err(StructureError::UnstableTimeStep { .. })
    ));
    // Invalid steps.
    assert!(matches!(
        build_realtime(&spec, &IntegratorSpec::Cr, 0.0),
        Err(StructureError::InvalidTimeStep(_))
    ));
    assert!(build_realtime(&spec, &IntegratorSpec::KrAlpha { rho_inf: 1.5 }, 1e-3).is_err());
}

fn run(s: &mut dyn RealTimeStructure, ground: &[f64], force: &[f64]) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    for (k, &g) in ground.iter().enumerate() {
        s.complete(g, force[k]);
        let mut row = s.displacements().to_vec();
        row.extend_from_slice(s.velocities());
        row.extend_from_slice(s.accelerations());
        row.extend_from_slice(s.storey_forces());
        out.push(row);
        s.advance();
    }
    out
}

fn max_rel_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let scale = a.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn scheme_equivalences() {
    let spec = three_storey_trilinear();
    let dt = 1e-3;
    let ground = synthetic_motion(6000, dt, 5.0);
    let force = vec![0.0; ground.len()];
    // KR-α with ρ∞ = 1 is the CR algorithm (α3 = I/2, the weighted equation of motion is the
    // average of two exact ones): same histories to round-off.
    let a = run(&mut Cr::new(&spec, dt).unwrap(), &ground, &force);
    let b = run(&mut KrAlpha::new(&spec, dt, 1.0).unwrap(), &ground, &force);
    assert!(max_rel_diff(&a, &b) < 1e-9, "{}", max_rel_diff(&a, &b));
    // Central difference and explicit Newmark give the same displacements, velocities,
    // accelerations and forces (two algebraic forms of one scheme).
    let c = run(
        &mut CentralDifference::new(&spec, dt).unwrap(),
        &ground,
        &force,
    );
    let d = run(
        &mut ExplicitNewmark::new(&spec, dt).unwrap(),
        &ground,
        &force,
    );
    assert!(max_rel_diff(&c, &d) < 1e-9, "{}", max_rel_diff(&c, &d));
    // Different schemes agree with each other to O(Δt²) on the same yielding problem.
    assert!(max_rel_diff(&a, &c) < 1e-2, "{}", max_rel_diff(&a, &c));
}

#[test]
fn kr_alpha_damps_high_frequencies_with_rho_inf() {
    // An SDOF at ωΔt = 1e5: per-step amplitude ratio → ρ∞ (Kolay & Ricles: the spectral radius
    // tends to ρ∞ as ωΔt → ∞; the approach is O(1/ωΔt), 3e-4 here), within 3e-3.
    let m = 1.0;
    let w: f64 = 1e5;
    let spec = sdof(m, m * w * w, 0.0);
    for rho in [0.0, 0.3, 0.6, 0.9] {
        let mut s = KrAlpha::new(&spec, 1.0, rho).unwrap();
        s.set_initial_state(&[1.0], &[0.0]).unwrap();
        let mut xs = Vec::new();
        for _ in 0..220 {
            s.complete(0.0, 0.0);
            xs.push(s.displacements()[0]);
            s.advance();
        }
        // Geometric decay between two windows 100 steps apart; the root at infinity is double
        // (x_n ~ n ρ∞^n), so the factor (n2/n1)^(1/100) is divided out.
        let peak = |r: std::ops::Range<usize>| xs[r].iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        let (a, b) = (peak(100..105), peak(200..205));
        if rho == 0.0 {
            assert!(b < 1e-12, "rho 0: {b}");
        } else {
            // Remove the factor n of the double root: (200/100)^(1/100).
            let ratio = (b / a).powf(1.0 / 100.0) / 2.0_f64.powf(1.0 / 100.0);
            assert!((ratio - rho).abs() < 3e-3, "rho {rho}: {ratio}");
        }
    }
}

#[test]
fn interface_equilibrium_and_ground_mass() {
    // The paper's numerical substructure: at every completed step, with F the storey force,
    //   m_1 a_1 = -m_1 d̈ - F   and   m_0 a_0 = -(m_0 + m_g) d̈ + f_ext + F   (eq. 13).
    let spec = ShearBuildingSpec::enokida2016();
    let dt = 1e-3;
    let ground = synthetic_motion(3000, dt, 2.5);
    for integ in [
        IntegratorSpec::Cr,
        IntegratorSpec::KrAlpha { rho_inf: 1.0 },
        IntegratorSpec::ExplicitNewmark,
        IntegratorSpec::CentralDifference,
    ] {
        let mut s = build_realtime(&spec, &integ, dt).unwrap();
        for (k, &g) in ground.iter().enumerate() {
            // A bearing-like restoring force from the interface displacement.
            let x0 = s.interface().x;
            let f_ext = -158.4e3 * x0;
            s.complete(g, f_ext);
            let a = s.accelerations();
            let f = s.storey_forces()[0];
            let r1 = 10000.0 * a[1] + 10000.0 * g + f;
            let r0 = 9885.0 * a[0] + 9999.3 * g - f_ext - f;
            let scale = 1e-9 * (1e4 * g.abs() + f.abs() + f_ext.abs() + 1.0);
            assert!(r1.abs() < scale, "{integ:?} step {k}: top residual {r1}");
            assert!(r0.abs() < scale, "{integ:?} step {k}: bottom residual {r0}");
            assert_eq!(s.interface().a, a[0]);
            s.advance();
        }
    }
}

#[test]
fn reset_reproduces_the_run_bitwise() {
    let spec = three_storey_trilinear();
    let dt = 1e-3;
    let ground = synthetic_motion(2000, dt, 6.0);
    let force = vec![0.0; ground.len()];
    for integ in [
        IntegratorSpec::Cr,
        IntegratorSpec::KrAlpha { rho_inf: 0.7 },
        IntegratorSpec::ExplicitNewmark,
        IntegratorSpec::CentralDifference,
    ] {
        let mut s = build_realtime(&spec, &integ, dt).unwrap();
        let a = run(s.as_mut(), &ground, &force);
        s.reset();
        let b = run(s.as_mut(), &ground, &force);
        assert!(
            a.iter()
                .flatten()
                .zip(b.iter().flatten())
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{integ:?}"
        );
        assert_eq!(s.dofs(), 3);
        assert_eq!(s.dt(), dt);
        assert_eq!(s.storey_drifts().len(), 3);
    }
}

#[test]
fn simulate_checks_its_inputs() {
    let spec = ShearBuildingSpec::enokida2016();
    let g = vec![0.0; 10];
    assert!(matches!(
        simulate(&spec, IntegratorSpec::Cr, 1e-3, &g, Some(&[0.0; 3])),
        Err(StructureError::LengthMismatch { .. })
    ));
    let mut bad = g.clone();
    bad[4] = f64::NAN;
    assert!(matches!(
        simulate(&spec, IntegratorSpec::Cr, 1e-3, &bad, None),
        Err(StructureError::NonFiniteInput { index: 4, .. })
    ));
    // An iteration cap of 1 cannot converge on a yielding step.
    let big: Vec<f64> = (0..200).map(|k| 30.0 * (k as f64 * 0.05).sin()).collect();
    let opts = NewmarkOptions {
        tolerance: 1e-12,
        max_iterations: 1,
        ..NewmarkOptions::default()
    };
    assert!(matches!(
        simulate(&spec, opts, 1e-3, &big, None),
        Err(StructureError::NoConvergence { .. })
    ));
}

#[test]
fn integrator_spec_serde() {
    for (text, spec) in [
        ("method = \"cr\"", IntegratorSpec::Cr),
        (
            "method = \"kr-alpha\"\nrho_inf = 0.8",
            IntegratorSpec::KrAlpha { rho_inf: 0.8 },
        ),
        (
            "method = \"central-difference\"",
            IntegratorSpec::CentralDifference,
        ),
        (
            "method = \"explicit-newmark\"",
            IntegratorSpec::ExplicitNewmark,
        ),
    ] {
        let parsed: IntegratorSpec = toml::from_str(text).expect(text);
        assert_eq!(parsed, spec);
        let back: IntegratorSpec = toml::from_str(&toml::to_string(&spec).unwrap()).unwrap();
        assert_eq!(back, spec);
    }
    assert!(toml::from_str::<IntegratorSpec>("method = \"kr-alpha\"\nrho = 0.8").is_err());
    assert!(toml::from_str::<IntegratorSpec>("method = \"cr\"\nrho_inf = 0.8").is_err());
    assert!(
        IntegratorSpec::KrAlpha { rho_inf: -0.1 }
            .validate()
            .is_err()
    );
    let o: NewmarkOptions = toml::from_str("max_iterations = 20").unwrap();
    assert_eq!(o.max_iterations, 20);
    assert_eq!(o.tolerance, 1e-10);
    assert_eq!(o.max_halvings, 4);
    for bad in [
        "tolerance = 0.0",
        "tolerance = -1e-10",
        "tolerance = nan",
        "tolerance = inf",
        "tolerance = 1e-16",
        "max_iterations = 0",
        "max_halvings = 21",
    ] {
        let o: NewmarkOptions = toml::from_str(bad).unwrap();
        let e = o.validate().expect_err(bad).to_string();
        let key = bad.split(' ').next().unwrap();
        assert!(e.starts_with(key), "{bad}: {e}");
    }
}
