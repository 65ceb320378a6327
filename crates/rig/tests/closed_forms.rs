//! Closed-form checks of the virtual rig: statics, the specimen's force, the energy balance that
//! exposes the negative-damping artefact, limits, errors.

mod common;

use common::*;
use dss_rig::{Interpolation, Measurement, Rig, RigError, RigSpec, RigStatus, VirtualRig};
use num_complex::Complex64;
use std::f64::consts::PI;

const M_P: f64 = 114.3;
const C_P: f64 = 354.6;
const K_P: f64 = 158.4e3;

/// Steady sine of `f` Hz, amplitude `x0`, on `spec`; returns the measurements of `cycles` whole
/// periods after `settle` seconds, with the sample before and after for central differences.
fn sine_run(spec: &RigSpec, f: f64, x0: f64, settle: f64, cycles: usize) -> Vec<Measurement> {
    let t = spec.sample_time;
    let per = (1.0 / (f * t)).round() as usize;
    assert!(
        ((per as f64) * f * t - 1.0).abs() < 1e-12,
        "integer samples per period"
    );
    let n_settle = (settle / t).round() as usize;
    let mut rig = VirtualRig::new(spec).unwrap();
    let mut out = vec![rig.start().unwrap()];
    let w = 2.0 * PI * f;
    for k in 0..(n_settle + cycles * per + 1) {
        out.push(rig.step(x0 * (w * k as f64 * t).sin()).unwrap());
    }
    out.split_off(n_settle)
}

/// Complex amplitude at ω of samples `y[1..=n]` (whole periods).
fn amplitude(y: impl Iterator<Item = f64>, w: f64, t: f64, k0: usize) -> Complex64 {
    let mut s = Complex64::new(0.0, 0.0);
    let mut n = 0;
    for (i, v) in y.enumerate() {
        s += Complex64::from_polar(1.0, -w * (k0 + i) as f64 * t) * v;
        n += 1;
    }
    s * (2.0 / n as f64)
}

#[test]
fn static_response_is_kp_times_x() {
    for spec in [
        RigSpec::enokida2016().with_ideal_sensors(),
        RigSpec::enokida2016_servo_hydraulic().with_ideal_sensors(),
    ] {
        let mut rig = VirtualRig::new(&spec).unwrap();
        rig.start().unwrap();
        let mut m = Measurement::default();
        for _ in 0..3000 {
            m = rig.step(0.02).unwrap();
        }
        let tr = rig.truth().unwrap();
        // first order: x = u; servo-hydraulic: x = u / (1 + K_ce k / (A K_p K_q))
        let gain = rig.transfer_frequency_response(0.0).re;
        assert!((tr.x_p - 0.02 * gain).abs() < 1e-12, "{}", tr.x_p);
        assert!(
            (m.f_p - K_P * tr.x_p).abs() < 1e-6,
            "{} vs {}",
            m.f_p,
            K_P * tr.x_p
        );
        assert!(tr.v_p.abs() < 1e-12 && tr.a_p.abs() < 1e-9);
        assert!(m.status.is_ok());
    }
    // the servo-hydraulic closed form
    let spec = RigSpec::enokida2016_servo_hydraulic();
    let dss_rig::TransferSpec::ServoHydraulic(s) = &spec.transfer else {
        unreachable!()
    };
    let want = 1.0 / (1.0 + s.leakage * K_P / (s.piston_area * s.gain * s.flow_gain));
    let rig = VirtualRig::new(&spec).unwrap();
    assert!((rig.transfer_frequency_response(0.0).re - want).abs() < 1e-12);
}

/// Sinusoidal motion: the measured force's complex amplitude is F/X = (k − mω²) + jcω; with two
/// frequencies the closed form gives m, c and k back from the measured x_p and f_p alone.
///
/// The damping comes back as c_p + m_p ω² a T²/12: the plate acceleration sampled at the command
/// instants lags the sampled displacement by aT²/12 = 6.25 µs (the residue of the staircase
/// ripple after interpolation, documented in the crate docs; +2.8 N·s/m at 10 Hz).
#[test]
fn specimen_force_identifies_m_c_k() {
    let spec = RigSpec::enokida2016().with_ideal_sensors();
    let t = spec.sample_time;
    let mut fx = vec![];
    for f in [2.0, 10.0] {
        let w = 2.0 * PI * f;
        let m = sine_run(&spec, f, 0.01, 0.5, 4);
        let n = m.len() - 2;
        // measurements m[1..=n] are at t_{k0+1}.. with k0 = settle samples
        let k0 = 500 + 1;
        let x = amplitude(m[1..=n].iter().map(|q| q.x_p), w, t, k0);
        let fp = amplitude(m[1..=n].iter().map(|q| q.f_p), w, t, k0);
        fx.push((w, fp / x));
    }
    let (w1, h1) = fx[0];
    let (w2, h2) = fx[1];
    let m = (h1.re - h2.re) / (w2 * w2 - w1 * w1);
    let k = h1.re + m * w1 * w1;
    let c1 = h1.im / w1;
    let c2 = h2.im / w2;
    let lag = 75.0 * t * t / 12.0;
    assert!((m - M_P).abs() < 5e-4 * M_P, "m = {m}");
    assert!((k - K_P).abs() < 1e-4 * K_P, "k = {k}");
    for (c, w) in [(c1, w1), (c2, w2)] {
        let want = C_P + M_P * w * w * lag;
        assert!(
            (c - want).abs() < 2e-4 * C_P,
            "c({} Hz) = {c} vs {want}",
            w / (2.0 * PI)
        );
    }
    assert!((c1 - C_P).abs() < 1e-3 * C_P);
}

/// Work done on the specimen over whole cycles of a sine (central differences of the measured
/// x_p and f_p): W = π c_p ω X² per cycle. The inertia and spring forces do no net work; a
/// velocity-proportional error in the sampled inertia force would.
fn work_per_cycle(spec: &RigSpec, f: f64) -> (f64, f64) {
    let t = spec.sample_time;
    let w = 2.0 * PI * f;
    let cycles = 3;
    let m = sine_run(spec, f, 0.01, 0.5, cycles);
    let n = m.len() - 2;
    let mut work = 0.0;
    for i in 1..=n {
        work += m[i].f_p * 0.5 * (m[i + 1].x_p - m[i - 1].x_p);
    }
    let x = amplitude(m[1..=n].iter().map(|q| q.x_p), w, t, 501).norm();
    (work / cycles as f64, PI * C_P * w * x * x)
}

#[test]
fn energy_balance_has_no_negative_damping_artefact() {
    for f in [1.0, 2.0, 5.0] {
        // the default rig (quadratic interpolation), with the default noisy sensors too
        let (w, want) = work_per_cycle(&RigSpec::enokida2016().with_ideal_sensors(), f);
        eprintln!("{f} Hz: W/(π c_p ω X²) − 1 = {:+.2e}", w / want - 1.0);
        assert!(
            (w / want - 1.0).abs() < 5e-3,
            "{f} Hz: W = {w}, π c ω X² = {want}"
        );
        let (w, want) = work_per_cycle(&RigSpec::enokida2016(), f);
        assert!(
            (w / want - 1.0).abs() < 0.03,
            "{f} Hz noisy: W = {w} vs {want}"
        );
        // servo-valve cascade and servo-hydraulic model
        let sv = with_servo_valve(RigSpec::enokida2016().with_ideal_sensors(), 150.0, 0.7);
        let (w, want) = work_per_cycle(&sv, f);
        assert!(
            (w / want - 1.0).abs() < 5e-3,
            "{f} Hz servo-valve: {w} vs {want}"
        );
        let csi = RigSpec::enokida2016_servo_hydraulic().with_ideal_sensors();
        let (w, want) = work_per_cycle(&csi, f);
        assert!(
            (w / want - 1.0).abs() < 5e-3,
            "{f} Hz servo-hydraulic: {w} vs {want}"
        );
    }
}

/// The artefact the interpolation removes, demonstrated: with `hold` the first-order actuator's
/// velocity jumps at every command step and the sampled acceleration is −a ẋ_p, so the
/// measured force carries −m_p a ẋ_p: the work per cycle is π (c_p − m_p a) ω X² ρ < 0, where
/// ρ = aT/(e^{aT} − 1) is the ratio of the sampled (end-of-interval) velocity to the interval's
/// mean velocity (the velocity decays as e^{−at} between the command steps).
#[test]
fn hold_interpolation_shows_the_documented_negative_damping() {
    let spec = ideal_first_order(75.0, 6e-3, Interpolation::Hold, 10);
    let at: f64 = 75.0 * 1e-3;
    let rho = at / at.exp_m1();
    for f in [1.0, 2.0] {
        let (w, want) = work_per_cycle(&spec, f);
        let artefact = want * (C_P - M_P * 75.0) / C_P * rho;
        assert!(artefact < 0.0);
        assert!(
            (w / artefact - 1.0).abs() < 2e-3,
            "{f} Hz: {w} vs {artefact}"
        );
    }
}

#[test]
fn stroke_limit_saturates_and_flags() {
    let spec = RigSpec::enokida2016().with_ideal_sensors();
    for model in [
        spec.clone(),
        with_servo_valve(spec.clone(), 150.0, 0.7),
        RigSpec::enokida2016_servo_hydraulic().with_ideal_sensors(),
    ] {
        let mut rig = VirtualRig::new(&model).unwrap();
        rig.start().unwrap();
        let mut hit = false;
        let mut m = Measurement::default();
        for k in 0..3000 {
            // ramp to 0.2 m at 0.1 m/s, beyond the 0.12 m stroke
            let u = (k as f64 * 1e-4).min(0.2);
            m = rig.step(u).unwrap();
            let tr = rig.truth().unwrap();
            assert!(tr.x_p.abs() <= 0.12 + 1e-15, "x = {}", tr.x_p);
            if m.status.contains(RigStatus::STROKE_LIMIT) {
                hit = true;
            }
        }
        assert!(hit);
        let tr = rig.truth().unwrap();
        assert_eq!(tr.x_p, 0.12);
        assert_eq!(tr.v_p, 0.0);
        assert!((m.x_p - 0.12).abs() < 1e-15);
        assert!(
            (m.f_p - K_P * 0.12).abs() < 1e-6,
            "{} {:?}",
            m.f_p,
            rig.truth()
        );
        // back inside: the flag clears and the rig follows again
        for _ in 0..2000 {
            m = rig.step(0.05).unwrap();
        }
        assert!(!m.status.contains(RigStatus::STROKE_LIMIT));
        let gain = rig.transfer_frequency_response(0.0).re;
        assert!((rig.truth().unwrap().x_p - 0.05 * gain).abs() < 1e-9);
    }
}

#[test]
fn force_limit_flags_without_saturating() {
    let mut rig = VirtualRig::new(&RigSpec::enokida2016().with_ideal_sensors()).unwrap();
    rig.start().unwrap();
    // a 50 mm step: the plate inertia alone needs far more than 25 kN
    let mut flagged = 0;
    let mut peak: f64 = 0.0;
    for _ in 0..200 {
        let m = rig.step(0.05).unwrap();
        let f = rig.truth().unwrap().f_p;
        peak = peak.max(f.abs());
        // latched over the sub-steps: set whenever the force at the sample instant exceeds it
        if f.abs() > 25e3 {
            assert!(m.status.contains(RigStatus::FORCE_LIMIT));
        }
        if m.status.contains(RigStatus::FORCE_LIMIT) {
            flagged += 1;
            // the load cell (±25 kN) clips too
            assert!(m.status.contains(RigStatus::SENSOR_FAULT) || f.abs() <= 25e3);
        }
    }
    assert!(flagged > 0 && peak > 25e3, "flagged {flagged}, peak {peak}");
    // the motion is not limited by the force rating: it settles on the command
    assert!((rig.truth().unwrap().x_p - 0.05).abs() < 1e-6);
    // a slow motion within the rating never raises it
    let mut rig = VirtualRig::new(&RigSpec::enokida2016()).unwrap();
    rig.start().unwrap();
    for k in 0..2000 {
        let m = rig
            .step(0.05 * (2.0 * PI * 0.5 * k as f64 * 1e-3).sin())
            .unwrap();
        assert!(m.status.is_ok(), "k = {k}: {}", m.status);
    }
}

#[test]
fn sensor_range_clips_and_flags() {
    let mut spec = RigSpec::enokida2016();
    spec.sensors.load_cell.range = 1e3;
    spec.sensors.allow_clipping = true;
    let mut rig = VirtualRig::new(&spec).unwrap();
    rig.start().unwrap();
    let mut m = Measurement::default();
    for _ in 0..2000 {
        m = rig.step(0.01).unwrap(); // 1584 N > 1 kN
    }
    assert!(m.status.contains(RigStatus::SENSOR_FAULT));
    let step = spec.sensors.load_cell.step().unwrap();
    assert!((m.f_p - (1e3 - step)).abs() < 1e-9, "{}", m.f_p);
}

#[test]
fn non_finite_command_is_an_error_and_leaves_the_rig_unchanged() {
    let spec = RigSpec::enokida2016();
    let mut a = VirtualRig::new(&spec).unwrap();
    let mut b = VirtualRig::new(&spec).unwrap();
    a.start().unwrap();
    b.start().unwrap();
    for k in 0..100 {
        let u = 1e-4 * k as f64;
        if k == 50 {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                match a.step(bad) {
                    Err(RigError::NonFiniteCommand { sample, value }) => {
                        assert_eq!(sample, 50);
                        assert!(value.is_nan() || value.is_infinite());
                    }
                    other => panic!("expected NonFiniteCommand, got {other:?}"),
                }
            }
        }
        assert_eq!(a.step(u).unwrap(), b.step(u).unwrap());
    }
    let msg = a.step(f64::NAN).unwrap_err().to_string();
    assert!(
        msg.contains("not finite") && msg.contains("metres"),
        "{msg}"
    );
}

#[test]
fn stepping_a_stopped_rig_is_an_error() {
    let mut rig = VirtualRig::new(&RigSpec::enokida2016()).unwrap();
    assert_eq!(rig.step(0.0), Err(RigError::NotStarted));
    rig.start().unwrap();
    rig.step(0.0).unwrap();
    rig.stop().unwrap();
    assert_eq!(rig.step(0.0), Err(RigError::NotStarted));
    // and it restarts from rest
    let m0 = rig.start().unwrap();
    assert_eq!(rig.sample_index(), 0);
    assert!(m0.x_p.abs() < 1e-4);
}

#[test]
fn quantisation_step_and_error() {
    let mut spec = RigSpec::enokida2016();
    spec.sensors.lvdt.noise_std = 0.0;
    spec.sensors.load_cell.noise_std = 0.0;
    let dx = spec.sensors.lvdt.step().unwrap();
    let df = spec.sensors.load_cell.step().unwrap();
    assert!((dx - 0.24 / 65536.0).abs() < 1e-20);
    assert!((df - 50e3 / 65536.0).abs() < 1e-12);
    let mut rig = VirtualRig::new(&spec).unwrap();
    rig.start().unwrap();
    let mut levels = std::collections::BTreeSet::new();
    for k in 0..3000 {
        let m = rig.step(2e-6 * k as f64).unwrap();
        let tr = rig.truth().unwrap();
        let cx = m.x_p / dx;
        let cf = m.f_p / df;
        assert!((cx - cx.round()).abs() < 1e-9 && (cf - cf.round()).abs() < 1e-6);
        assert!((m.x_p - tr.x_p).abs() <= 0.5 * dx + 1e-15);
        assert!((m.f_p - tr.f_p).abs() <= 0.5 * df + 1e-9);
        levels.insert(cx.round() as i64);
    }
    // a 6 mm ramp crosses ~1640 LVDT levels, each visited
    let (lo, hi) = (*levels.first().unwrap(), *levels.last().unwrap());
    assert_eq!(levels.len() as i64, hi - lo + 1);
    assert!(hi - lo > 1500);
}

#[test]
fn seeded_noise_is_reproducible_and_has_the_configured_std() {
    let spec = RigSpec::enokida2016();
    let run = |spec: &RigSpec| {
        let mut rig = VirtualRig::new(spec).unwrap();
        let mut out = vec![rig.start().unwrap()];
        let mut err = vec![];
        for k in 0..4000 {
            out.push(rig.step(0.01 * (k as f64 * 0.01).sin()).unwrap());
            let tr = rig.truth().unwrap();
            err.push((
                out.last().unwrap().x_p - tr.x_p,
                out.last().unwrap().f_p - tr.f_p,
            ));
        }
        (out, err)
    };
    let (a, err) = run(&spec);
    let (b, _) = run(&spec);
    assert_eq!(a, b);
    let mut other = spec.clone();
    other.seed += 1;
    let (c, _) = run(&other);
    assert_ne!(a, c);
    // restarting the same rig restarts the noise
    let mut rig = VirtualRig::new(&spec).unwrap();
    let first = rig.start().unwrap();
    for _ in 0..10 {
        rig.step(0.001).unwrap();
    }
    assert_eq!(rig.start().unwrap(), first);
    // statistics: std of (measured − true) ≈ sqrt(σ² + Δ²/12)
    let n = err.len() as f64;
    let (sx, sf) = err
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, f)| (a + x * x, b + f * f));
    let lsb_x = spec.sensors.lvdt.step().unwrap();
    let lsb_f = spec.sensors.load_cell.step().unwrap();
    let want_x = (25e-12 + lsb_x * lsb_x / 12.0).sqrt();
    let want_f = (6.25 + lsb_f * lsb_f / 12.0).sqrt();
    assert!(((sx / n).sqrt() / want_x - 1.0).abs() < 0.05);
    assert!(((sf / n).sqrt() / want_f - 1.0).abs() < 0.05);
    // the streams are independent: turning the LVDT noise off leaves the load cell's unchanged
    let mut quiet = spec.clone();
    quiet.sensors.lvdt.noise_std = 0.0;
    let (q, _) = run(&quiet);
    assert!(q.iter().zip(&a).all(|(p, r)| p.f_p == r.f_p));
    assert!(q.iter().zip(&a).any(|(p, r)| p.x_p != r.x_p));
}

#[test]
fn offsets_are_added() {
    let mut spec = RigSpec::enokida2016().with_ideal_sensors();
    spec.sensors.lvdt.range = 0.13;
    spec.sensors.load_cell.range = 25.1e3;
    spec.sensors.lvdt.offset = 1e-3;
    spec.sensors.load_cell.offset = -20.0;
    let mut rig = VirtualRig::new(&spec).unwrap();
    let m = rig.start().unwrap();
    assert_eq!((m.x_p, m.f_p), (1e-3, -20.0));
}

#[test]
fn rig_is_usable_as_a_trait_object() {
    let mut rig: Box<dyn Rig> = Box::new(VirtualRig::new(&RigSpec::enokida2016()).unwrap());
    assert_eq!(rig.sample_time(), 1e-3);
    rig.start().unwrap();
    rig.step(0.001).unwrap();
    assert!(rig.truth().is_some());
    rig.stop().unwrap();
    fn assert_send<T: Send>(_: &T) {}
    assert_send(&rig);
}

#[test]
fn a_clone_is_an_independent_rig_in_the_same_state() {
    let mut spec = RigSpec::enokida2016();
    spec.specimen = dss_rig::SpecimenSpec::hysteretic(
        114.3,
        354.6,
        dss_structure::HysteresisSpec::enokida2016(),
    );
    let mut a = VirtualRig::new(&spec).unwrap();
    a.start().unwrap();
    for k in 0..500 {
        a.step(0.03 * (k as f64 * 0.01).sin()).unwrap();
    }
    let mut b = a.clone();
    for k in 500..800 {
        let u = 0.03 * (k as f64 * 0.01).sin();
        assert_eq!(a.step(u).unwrap(), b.step(u).unwrap());
        assert_eq!(a.truth(), b.truth());
    }
    let before = a.truth();
    b.step(0.05).unwrap();
    assert_eq!(a.truth(), before);
}
