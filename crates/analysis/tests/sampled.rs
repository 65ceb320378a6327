//! The sampled-loop model against what actually runs: the virtual rig, the real-time integrators
//! and the whole engine with the real controllers, sample by sample; and its convergence to the
//! continuous analysis as the sample time shrinks.

use std::path::Path;

use dss::TestConfig;
use dss::clock::VirtualClock;
use dss::engine::{self, ch};
use dss_analysis::loops::{DelayLoop, SchemeKind};
use dss_analysis::models::{Linearisation, TrueSubstructures};
use dss_analysis::pade::closed_loop_poles;
use dss_analysis::plant::{LinearSpecimen, RigPlant};
use dss_analysis::reproduce::ACCURATE;
use dss_analysis::sampled::integrator::IntegratorDiscrete;
use dss_analysis::sampled::rig::RigDiscrete;
use dss_analysis::sampled::{SampledLoop, z_to_s};
use dss_rig::{Interpolation, Rig, RigSpec, VirtualRig};
use dss_structure::{
    HysteresisSpec, IntegratorSpec, RayleighSpec, ShearBuildingSpec, StoreySpec, build_realtime,
};
use nalgebra::DVector;

/// A smooth pseudo-random sequence (xorshift, low-passed).
fn noise(seed: u64, n: usize, scale: f64) -> Vec<f64> {
    let mut s = seed;
    let mut y = 0.0;
    let mut z = 0.0;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let r = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            y = 0.97 * y + r;
            z = 0.9 * z + 0.1 * y;
            scale * z
        })
        .collect()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

fn rig_specs() -> Vec<(&'static str, RigSpec)> {
    let base = RigSpec::enokida2016().with_ideal_sensors();
    let mut v = vec![("paper", base.clone())];
    v.push((
        "fractional delay",
        RigSpec {
            delay: 6.37e-3,
            ..base.clone()
        },
    ));
    v.push((
        "linear interpolation",
        RigSpec {
            delay: 2.3e-3,
            interpolation: Interpolation::Linear,
            ..base.clone()
        },
    ));
    v.push((
        "hold, no delay",
        RigSpec {
            delay: 0.0,
            interpolation: Interpolation::Hold,
            ..base.clone()
        },
    ));
    v.push((
        "hold, 4.5 ms",
        RigSpec {
            delay: 4.5e-3,
            interpolation: Interpolation::Hold,
            substeps: 7,
            ..base.clone()
        },
    ));
    let mut valve = base.clone();
    if let dss_rig::TransferSpec::FirstOrder(f) = &mut valve.transfer {
        f.servo_valve = Some(dss_rig::ServoValveSpec {
            frequency: 150.0,
            damping: 0.7,
        });
    }
    v.push(("servo-valve", valve));
    v.push((
        "servo-hydraulic",
        RigSpec::enokida2016_servo_hydraulic().with_ideal_sensors(),
    ));
    v
}

#[test]
fn the_rig_model_is_the_virtual_rig_sampled() {
    let n = 3000;
    for (name, spec) in rig_specs() {
        let u = noise(3, n, 2e-3);
        let mut rig = VirtualRig::new(&spec).unwrap();
        let mut m = rig.start().unwrap();
        let s = &spec.specimen;
        let plant = RigPlant::new(
            &spec.transfer,
            LinearSpecimen {
                mass: s.mass,
                damping: s.damping,
                stiffness: s.initial_stiffness(),
            },
        )
        .unwrap();
        let model =
            RigDiscrete::new(&plant, spec.sample_time, spec.delay, spec.interpolation).unwrap();
        let mut z = DVector::zeros(model.order());
        let mut hist = vec![0.0; model.depth];
        let (mut ex, mut ef) = (0.0_f64, 0.0_f64);
        let (mut px, mut pf) = (0.0_f64, 0.0_f64);
        for &uk in &u {
            let (x, f) = model.measure(&z, &hist);
            ex = ex.max((x - m.x_p).abs());
            ef = ef.max((f - m.f_p).abs());
            px = px.max(m.x_p.abs());
            pf = pf.max(m.f_p.abs());
            z = model.advance(&z, uk, &hist);
            hist.rotate_right(1);
            if !hist.is_empty() {
                hist[0] = uk;
            }
            m = rig.step(uk).unwrap();
        }
        assert!(px > 1e-4 && pf > 10.0, "{name}: the test drives the rig");
        assert!(ex <= 1e-10 * px, "{name}: max |Δx_p| = {ex:e} of {px:e}");
        assert!(ef <= 1e-9 * pf, "{name}: max |Δf_p| = {ef:e} of {pf:e}");
    }
}

fn buildings() -> Vec<(&'static str, ShearBuildingSpec)> {
    let mut paper = ShearBuildingSpec::enokida2016();
    paper.storeys[0].hysteresis = HysteresisSpec::Linear { k: 158.4e3 };
    let three = ShearBuildingSpec {
        masses: vec![5000.0, 8000.0, 6000.0],
        base: Some(StoreySpec {
            damping: 2000.0,
            hysteresis: HysteresisSpec::Linear { k: 4e5 },
        }),
        storeys: vec![
            StoreySpec {
                damping: 1500.0,
                hysteresis: HysteresisSpec::Linear { k: 9e5 },
            },
            StoreySpec {
                damping: 800.0,
                hysteresis: HysteresisSpec::Linear { k: 6e5 },
            },
        ],
        rayleigh: Some(RayleighSpec::Coefficients {
            alpha: 0.05,
            beta: 0.002,
        }),
        interface_dof: 1,
        interface_ground_mass: 50.0,
        ground_links: vec![],
    };
    vec![("paper", paper), ("three storeys, Rayleigh", three)]
}

#[test]
fn the_integrator_models_are_the_running_integrators() {
    let ts = 1e-3;
    let n = 4000;
    let schemes = [
        IntegratorSpec::Cr,
        IntegratorSpec::KrAlpha { rho_inf: 0.7 },
        IntegratorSpec::CentralDifference,
        IntegratorSpec::ExplicitNewmark,
    ];
    for (name, spec) in buildings() {
        let lm = spec.try_linearize().unwrap();
        let i = lm.interface;
        for integ in &schemes {
            let mut real = build_realtime(&spec, integ, ts).unwrap();
            let model = IntegratorDiscrete::new(&lm, integ, ts).unwrap();
            let mut force = noise(5, n, 2e4);
            let mut ground = noise(9, n, 3.0);
            force[0] = 0.0;
            ground[0] = 0.0;
            let mut nu = DVector::zeros(model.order());
            let (mut worst, mut peak) = ([0.0_f64; 3], [0.0_f64; 3]);
            for k in 0..n {
                real.complete(ground[k], force[k]);
                let kin = real.interface();
                let done = model.complete(&nu, force[k], ground[k]);
                let mine = [nu[i], done.v[i], done.a[i]];
                for (j, (a, b)) in mine.iter().zip([kin.x, kin.v, kin.a]).enumerate() {
                    worst[j] = worst[j].max((a - b).abs());
                    peak[j] = peak[j].max(b.abs());
                }
                nu = model.advance(&nu, &done);
                real.advance();
            }
            for j in 0..3 {
                assert!(
                    worst[j] <= 1e-9 * peak[j],
                    "{name}, {}: channel {j}: {:e} of {:e}",
                    integ.name(),
                    worst[j],
                    peak[j]
                );
            }
        }
    }
}

/// A linear version of the paper's test with ideal sensors (everything the sampled model assumes).
fn linear_config(extra: &[&str]) -> TestConfig {
    let mut o: Vec<String> = vec![
        "numerical.storeys=[{ damping = 354.6, hysteresis = { model = \"linear\", k = 158400.0 } }]"
            .to_string(),
        "rig.sensors.lvdt={ range = 0.12, bits = 0, noise_std = 0.0, offset = 0.0 }".to_string(),
        "rig.sensors.load_cell={ range = 25000.0, bits = 0, noise_std = 0.0, offset = 0.0 }"
            .to_string(),
    ];
    o.extend(extra.iter().map(|s| s.to_string()));
    TestConfig::from_toml(ACCURATE, "linear", Path::new("."), &o).unwrap()
}

#[test]
fn the_sampled_loop_is_the_engine_sample_by_sample() {
    let cases: Vec<(SchemeKind, Vec<&str>)> = vec![
        (SchemeKind::Hs, vec!["controller.scheme=hs"]),
        (
            SchemeKind::HsCompensated,
            vec![
                "controller.scheme=hs",
                "controller.hs={ order = 2, horizon = 0.0185 }",
            ],
        ),
        (SchemeKind::Lsc, vec!["controller.scheme=lsc"]),
        (
            SchemeKind::Lsc,
            vec![
                "controller.scheme=lsc",
                "integrator={ method = \"kr-alpha\", rho_inf = 0.8 }",
            ],
        ),
        (SchemeKind::NlscReduced, vec!["controller.scheme=nlsc"]),
        (
            SchemeKind::NlscBlock,
            vec!["controller.scheme=nlsc", "controller.nlsc_form=block"],
        ),
        (
            SchemeKind::NlscReduced,
            vec!["controller.scheme=nlsc", "rig.delay=0.00737"],
        ),
    ];
    let n = 6000;
    let mut ground = noise(21, n, 0.05);
    for g in ground.iter_mut().take(20) {
        *g = 0.0;
    }
    for (kind, extra) in cases {
        let cfg = linear_config(&extra);
        let design = dss::simulation::design(&cfg).ok();
        let truth = TrueSubstructures::new(&cfg, &Linearisation::default()).unwrap();
        let model = SampledLoop::new(
            kind,
            &truth,
            design.as_ref(),
            &cfg.controller.hs,
            &cfg.integrator,
        )
        .unwrap();
        let predicted = model.simulate(&ground);
        let mut controller = dss::simulation::build_controller(&cfg, design.as_ref()).unwrap();
        let mut numerical =
            build_realtime(&cfg.numerical, &cfg.integrator, cfg.sample_time).unwrap();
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
        assert_eq!(out.steps, n, "{kind:?} {extra:?}: {:?}", out.outcome);
        for (col, row, what) in [(ch::X_N, 0, "x_n"), (ch::X_P, 1, "x_p"), (ch::U, 2, "u")] {
            let got = out.record.column(col);
            let want: Vec<f64> = predicted.iter().map(|r| r[row]).collect();
            let peak = max_abs(&want);
            let worst = got
                .iter()
                .zip(&want)
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(
                peak > 1e-6,
                "{kind:?}: the test moves ({what} peak {peak:e})"
            );
            assert!(
                worst <= 1e-8 * peak,
                "{kind:?} {extra:?}: {what}: max |engine − model| = {worst:e} of {peak:e}"
            );
        }
    }
}

/// As T → 0 the sampled loop's dominant poles approach the continuous loop's (the hold's half
/// sample of extra delay and the integrator's discretisation vanish): the discrepancy at 0.1 ms is
/// about a tenth of that at 1 ms.
#[test]
fn sampled_poles_converge_to_the_continuous_poles() {
    let dominant_gap = |ts: f64| -> f64 {
        let cfg = linear_config(
            &[
                "controller.scheme=lsc",
                &format!("sample_time={ts}"),
                "rig.sample_time=",
            ]
            .iter()
            .filter(|s| !s.ends_with('='))
            .copied()
            .collect::<Vec<_>>(),
        );
        let truth = TrueSubstructures::new(&cfg, &Linearisation::default()).unwrap();
        let design = dss::simulation::design(&cfg).unwrap();
        let lp =
            DelayLoop::new(SchemeKind::Lsc, &truth, Some(&design), &cfg.controller.hs).unwrap();
        let cont = closed_loop_poles(&lp, lp.tau, 10).unwrap();
        let sl = SampledLoop::new(
            SchemeKind::Lsc,
            &truth,
            Some(&design),
            &cfg.controller.hs,
            &cfg.integrator,
        )
        .unwrap();
        let samp: Vec<_> = sl
            .poles_z()
            .unwrap()
            .iter()
            .map(|z| z_to_s(*z, ts))
            .collect();
        // The closed-loop error pole near −23.6 and the pair near −106 ± 142j (the delay's).
        let mut worst = 0.0_f64;
        for target in cont.iter().filter(|p| p.norm() > 20.0 && p.norm() < 200.0) {
            let d = samp
                .iter()
                .map(|s| (s - target).norm())
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(d / target.norm());
        }
        worst
    };
    let g1 = dominant_gap(1e-3);
    let g2 = dominant_gap(1e-4);
    eprintln!("relative gap of the dominant poles: {g1:.2e} at 1 ms, {g2:.2e} at 0.1 ms");
    assert!(g1 < 0.1, "{g1}");
    assert!(g2 < 0.2 * g1, "{g2} vs {g1}");
}

/// The predicted RMS of the command's response to the sensors' noise (an H2 norm of the sampled
/// loop, `sampled::noise`) against the engine running the real controller, integrator and virtual
/// rig with seeded noisy sensors and no ground motion, six seeds of 400,000 samples pooled: within
/// 4 % for the LVDT's noise alone, the load cell's alone and both, with and without the
/// converters' quantisation. The numerical storey is damped more (c = 60 kN·s/m) and still the
/// load cell's noise reaches u through slow modes (one at 2.5 rad/s, |z| = 0.99999): one seed's
/// RMS scatters by ±5 % about the prediction (±20 % at the example's damping), hence the pool.
/// The converters (16 bits) have steps below the noise: the quantisation's Δ²/12 adds to the
/// noise's variance only where the noise dithers it (σ ≳ Δ; at 12 bits, Δ = 59 µm against 10 µm
/// of noise, the engine's RMS was 0.83 of the prediction: the prediction is then an upper bound).
#[test]
fn the_predicted_command_noise_is_the_engine_s() {
    use dss_analysis::sampled::noise::{command_noise, rig_noise_variances};
    let n = 400_000;
    let skip = 5_000;
    let ground = vec![0.0; n];
    let sensors = |x: f64, f: f64, bits: u32| {
        [
            format!(
                "rig.sensors.lvdt={{ range = 0.12, bits = {bits}, noise_std = {x:e}, offset = 0.0 }}"
            ),
            format!(
                "rig.sensors.load_cell={{ range = 25000.0, bits = {bits}, noise_std = {f:e}, offset = 0.0 }}"
            ),
        ]
    };
    let cases: Vec<(SchemeKind, &str, [String; 2])> = vec![
        (
            SchemeKind::Lsc,
            "controller.scheme=lsc",
            sensors(2e-5, 0.0, 0),
        ),
        (
            SchemeKind::Lsc,
            "controller.scheme=lsc",
            sensors(0.0, 50.0, 0),
        ),
        (
            SchemeKind::Lsc,
            "controller.scheme=lsc",
            sensors(1e-5, 20.0, 16),
        ),
        (
            SchemeKind::NlscReduced,
            "controller.scheme=nlsc",
            sensors(1e-5, 20.0, 0),
        ),
        (
            SchemeKind::NlscBlock,
            "controller.nlsc_form=block",
            sensors(1e-5, 20.0, 16),
        ),
    ];
    for (kind, scheme, s) in cases {
        let mut extra = vec![
            scheme,
            s[0].as_str(),
            s[1].as_str(),
            "numerical.storeys.0.damping=60000.0",
        ];
        if kind == SchemeKind::NlscBlock {
            extra.push("controller.scheme=nlsc");
        }
        let cfg = linear_config(&extra);
        let design = dss::simulation::design(&cfg).ok();
        let truth = TrueSubstructures::new(&cfg, &Linearisation::default()).unwrap();
        let model = SampledLoop::new(
            kind,
            &truth,
            design.as_ref(),
            &cfg.controller.hs,
            &cfg.integrator,
        )
        .unwrap();
        let predicted = command_noise(&model, rig_noise_variances(&cfg.rig))
            .unwrap()
            .unwrap_or_else(|| panic!("{kind:?} {s:?}: predicted unbounded"));
        let mut sum = 0.0;
        let mut count = 0;
        for seed in 1..=6u64 {
            let mut rig_spec = cfg.rig.clone();
            rig_spec.seed = seed;
            let mut controller = dss::simulation::build_controller(&cfg, design.as_ref()).unwrap();
            let mut numerical =
                build_realtime(&cfg.numerical, &cfg.integrator, cfg.sample_time).unwrap();
            let mut rig = VirtualRig::new(&rig_spec).unwrap();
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
            assert_eq!(out.steps, n, "{kind:?} {s:?}: {:?}", out.outcome);
            let u = out.record.column(ch::U);
            sum += u[skip..].iter().map(|v| v * v).sum::<f64>();
            count += n - skip;
        }
        let rms = (sum / count as f64).sqrt();
        assert!(predicted > 0.0, "{kind:?} {s:?}");
        assert!(
            (rms / predicted - 1.0).abs() < 0.04,
            "{kind:?} {s:?}: engine RMS u {rms:e} m, predicted {predicted:e} m"
        );
    }
}
