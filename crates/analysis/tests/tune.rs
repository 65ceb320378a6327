//! `dss_analysis::tune`: the chosen β, b (and corner) meet the stated margins by the sampled
//! analysis's own margins (`stability::analyse`, `margins::gain_margin`, a delay scan) on every
//! plant, and the virtual test runs stably with them; the candidates it rejects do violate a
//! target; bad targets are clear errors.

use std::path::{Path, PathBuf};

use dss::TestConfig;
use dss_analysis::loops::SchemeKind;
use dss_analysis::models::{Linearisation, TrueSubstructures};
use dss_analysis::sampled::{LoopModes, SampledLoop, UNIT_CIRCLE_TOL, judged_radius, margins};
use dss_analysis::tune::{self, Failure, Targets};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn paper() -> TestConfig {
    TestConfig::load(&examples().join("enokida2016.toml"), &[]).unwrap()
}

/// The sampled gain margin and delay margin of `cfg` (its β, b, corner) for `kind`, computed
/// without the tuner: the gain margin by `margins::gain_margin`, the delay margin by a fine scan
/// of the delays from τ to τ + 4 Δ.
fn margins_of(cfg: &TestConfig, kind: SchemeKind, delta: f64) -> (bool, Option<f64>, Option<f64>) {
    let truth = TrueSubstructures::new(cfg, &Linearisation::default()).unwrap();
    let design = dss::simulation::design(cfg).unwrap();
    let hs = &cfg.controller.hs;
    let l = SampledLoop::new(kind, &truth, Some(&design), hs, &cfg.integrator).unwrap();
    let bounded = !margins::grows(l.phi()).unwrap();
    let gm = margins::gain_margin(&l.open).unwrap();
    let scan =
        margins::delay_intervals(truth.delay, truth.delay + 4.0 * delta, 64, 1e-7, &mut |t| {
            let l = SampledLoop::with_delay(kind, &truth, Some(&design), hs, &cfg.integrator, t)?;
            margins::grows(l.phi())
        })
        .unwrap();
    (bounded, gm, scan.margin_at(truth.delay))
}

/// The largest spectral radius of the sampled loop of `cfg` over 33 gain factors in `[1/g, g]`
/// and 17 delays in `[τ, τ + Δ]` (a finer grid than the tuner's eight factors and four delays).
fn worst_radius(cfg: &TestConfig, kind: SchemeKind, g: f64, delta: f64) -> f64 {
    let truth = TrueSubstructures::new(cfg, &Linearisation::default()).unwrap();
    let design = dss::simulation::design(cfg).unwrap();
    let hs = &cfg.controller.hs;
    // The stability analysis's judgement (moved and hidden modes, clusters by their mean).
    let judged = |l: &SampledLoop, k: f64| {
        let modes = LoopModes::of(&l.open).unwrap();
        judged_radius(&modes.closed_poles(k).unwrap()).max(modes.hidden_radius())
    };
    let l = SampledLoop::new(kind, &truth, Some(&design), hs, &cfg.integrator).unwrap();
    let mut worst = 0.0_f64;
    for j in -16..=16 {
        worst = worst.max(judged(&l, g.powf(j as f64 / 16.0)));
    }
    for j in 1..=16 {
        let t = truth.delay + delta * j as f64 / 16.0;
        let l =
            SampledLoop::with_delay(kind, &truth, Some(&design), hs, &cfg.integrator, t).unwrap();
        worst = worst.max(judged(&l, 1.0));
    }
    worst
}

fn with_uncertainty(mut cfg: TestConfig) -> TestConfig {
    let u: toml::Table = toml::from_str(
        "seed = 7\n\"rig.transfer.a\" = 6.0\n\"rig.delay\" = 3e-4\n\"rig.specimen.stiffness\" = 8e3\n",
    )
    .unwrap();
    cfg.uncertainty = Some(u);
    cfg
}

/// The shared data folder with the RTHS benchmark (`DSS_SHARED_DIR` with `rths-benchmark/`), or
/// `None`, saying that the test skips.
fn benchmark_shared() -> Option<PathBuf> {
    let shared = std::env::var_os("DSS_SHARED_DIR")
        .map(PathBuf::from)
        .filter(|d| {
            dss_analysis::rths::case::folder(d)
                .join("case-1.toml")
                .exists()
        });
    if shared.is_none() {
        eprintln!("skipped: DSS_SHARED_DIR (with rths-benchmark/) is not set or absent");
    }
    shared
}

/// A campaign of the benchmark's case 1 over El Centro (seed 123) of `schemes`, `trials` perturbed
/// trials after the nominal one, with or without the sensors' `noise`, working in `work`.
fn case_1_options(
    shared: &std::path::Path,
    work: &std::path::Path,
    schemes: Vec<dss::Scheme>,
    trials: u64,
    noise: bool,
    targets: Targets,
) -> dss_analysis::rths::Options {
    dss_analysis::rths::Options {
        shared: shared.to_path_buf(),
        cases: vec![1],
        inputs: vec![dss_analysis::rths::Input::Elcentro],
        trials,
        schemes,
        noise,
        seed: 123,
        params: None,
        targets,
        hs: Default::default(),
        work_dir: work.to_path_buf(),
    }
}

/// The block-form NLSC of the benchmark's `case` on its nominal plant (El Centro, with or without
/// the sensors' `noise`) with β, b and the corner `params`, working in `work`: the campaign's
/// options for that one run, its description, its design and its sampled loop.
fn benchmark_nlsc(
    shared: &std::path::Path,
    work: &std::path::Path,
    case: u8,
    noise: bool,
    (beta, b, corner): (f64, f64, f64),
) -> (
    dss_analysis::rths::Options,
    TestConfig,
    dss::design::Design,
    SampledLoop,
) {
    use dss_analysis::rths::{self, Case, Input, LoopParams};
    let params = LoopParams {
        beta_per_s: beta,
        b_per_s: b,
        corner_rad_s: corner,
    };
    let mut opts = case_1_options(
        shared,
        work,
        vec![dss::Scheme::Nlsc],
        0,
        noise,
        Targets::defaults(1.0 / rths::SAMPLE_RATE),
    );
    opts.cases = vec![case];
    let motion = rths::ground_motion(Input::Elcentro, shared, work).unwrap();
    let cfg = rths::plants(
        &Case::load(shared, case).unwrap(),
        &motion,
        dss::Scheme::Nlsc,
        &opts,
        Some(&params),
        0,
    )
    .unwrap()
    .remove(0);
    opts.params = Some(params);
    let truth = TrueSubstructures::new(&cfg, &Linearisation::default()).unwrap();
    let design = dss::simulation::design(&cfg).unwrap();
    let kind = tune::kind_for(&cfg, Some(dss::Scheme::Nlsc));
    assert_eq!(kind, SchemeKind::NlscBlock);
    let l = SampledLoop::new(
        kind,
        &truth,
        Some(&design),
        &cfg.controller.hs,
        &cfg.integrator,
    )
    .unwrap();
    (opts, cfg, design, l)
}

#[test]
fn paper_plant_choice_meets_the_margins_and_runs_stably() {
    let cfg = with_uncertainty(paper());
    let mut t = Targets::defaults(cfg.sample_time);
    t.trials = 4;
    t.points = 12;
    let plants = tune::plants(&cfg, t.trials).unwrap();
    assert_eq!(plants.len(), 5);
    // The perturbed plants differ from the nominal one.
    assert_ne!(plants[1].rig.delay, plants[0].rig.delay);
    let r = tune::tune(&plants, SchemeKind::Lsc, &t).unwrap();
    let c = r.choice().expect("a choice").clone();
    assert!(c.feasible());
    assert!(r.binding.is_some());
    // Independent check of the margins on every plant.
    for (i, p) in plants.iter().enumerate() {
        let mut p = p.clone();
        p.controller.beta = c.beta_per_s;
        p.controller.b = Some(c.b_per_s);
        let (bounded, gm, dm) = margins_of(&p, SchemeKind::Lsc, t.delay_margin_s);
        assert!(bounded, "plant {i}");
        assert!(
            gm.is_none_or(|g| g >= t.gain_margin),
            "plant {i}: gm {gm:?}"
        );
        assert!(
            dm.is_none_or(|d| d >= t.delay_margin_s),
            "plant {i}: delay margin {dm:?}"
        );
    }
    // A rejected candidate with a gain-margin failure does violate it.
    if let Some(x) = r
        .candidates
        .iter()
        .find(|x| matches!(x.nominal, Some(Failure::GainMargin { factor }) if factor > 1.0))
    {
        let mut p = plants[0].clone();
        p.controller.beta = x.beta_per_s;
        p.controller.b = Some(x.b_per_s);
        let (bounded, gm, _) = margins_of(&p, SchemeKind::Lsc, t.delay_margin_s);
        assert!(
            bounded && gm.is_some_and(|g| g < t.gain_margin),
            "{x:?}: {gm:?}"
        );
    }
    // Faster candidates exist and fail: the choice is not the grid's end by default.
    assert!(
        r.candidates
            .iter()
            .any(|x| x.beta_per_s > c.beta_per_s && x.nominal.is_some()),
        "{}",
        tune::report_text(&r)
    );
    // The virtual test with the choice completes and tracks (10 s of the built-in motion).
    let mut run = paper();
    tune::apply(&mut run, &r).unwrap();
    run.duration = Some(10.0);
    run.controller.scheme = dss::Scheme::Lsc;
    let sim = dss::simulation::simulate(&run, &mut |_, _| {}).unwrap();
    assert_eq!(sim.outcome.outcome.kind.name(), "completed");
}

#[test]
fn beta_auto_is_read_and_resolved() {
    let text = std::fs::read_to_string(examples().join("enokida2016.toml")).unwrap();
    let cfg = TestConfig::from_toml(
        &text,
        "enokida2016.toml",
        &examples(),
        &[
            "controller.beta=auto".into(),
            "tune.trials=0".into(),
            "tune.points=8".into(),
        ],
    )
    .unwrap();
    assert!(cfg.controller.beta_auto());
    // Unresolved, the design refuses it by name.
    let e = dss::simulation::design(&cfg).unwrap_err().to_string();
    assert!(e.contains("controller.beta") && e.contains("auto"), "{e}");
    let mut cfg = cfg;
    let r = tune::resolve(&mut cfg).unwrap().expect("tuned");
    assert!(!cfg.controller.beta_auto());
    assert_eq!(cfg.controller.beta, r.choice().unwrap().beta_per_s);
    assert!(dss::simulation::design(&cfg).is_ok());
    // A word other than "auto" is refused, naming the key.
    let e = TestConfig::from_toml(
        &text,
        "x.toml",
        &examples(),
        &["controller.beta=fast".into()],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("beta") && e.contains("auto"), "{e}");
}

#[test]
fn bad_targets_are_clear_errors() {
    for (toml_text, key) in [
        ("gain_margin = 0.5", "tune.gain_margin"),
        ("delay_margin = -1e-3", "tune.delay_margin"),
        ("beta_min = 100.0\nbeta_max = 10.0", "tune.beta_max"),
        ("b_ratios = []", "tune.b_ratios"),
        ("points = 0", "tune.points"),
        ("trials = -1", "tune.trials"),
        ("gain = 2.0", "tune.gain"),
        ("corner_ratios = [1.0, \"x\"]", "tune.corner_ratios"),
        (
            "command_noise_fraction = 0.0",
            "tune.command_noise_fraction",
        ),
        (
            "command_noise_fraction = nan",
            "tune.command_noise_fraction",
        ),
        (
            "command_noise_fraction = \"a lot\"",
            "tune.command_noise_fraction",
        ),
        ("objective = \"fastest\"", "tune.objective"),
        ("objective = 1.0", "tune.objective"),
        ("tie_tolerance = -0.1", "tune.tie_tolerance"),
    ] {
        let t: toml::Table = toml::from_str(toml_text).unwrap();
        let e = Targets::from_table(Some(&t), 1e-3).unwrap_err().to_string();
        assert!(e.starts_with(key), "{toml_text}: {e}");
    }
    // HS has no error loop.
    let cfg = paper();
    let e = tune::tune(&[cfg], SchemeKind::Hs, &Targets::defaults(1e-3))
        .unwrap_err()
        .to_string();
    assert!(e.contains("HS"), "{e}");
}

/// Targets no loop can meet: no choice, and `resolve` says which constraint failed.
#[test]
fn unreachable_targets_name_the_failure() {
    let text = std::fs::read_to_string(examples().join("enokida2016.toml")).unwrap();
    let mut cfg = TestConfig::from_toml(
        &text,
        "enokida2016.toml",
        &examples(),
        &[
            "controller.beta=auto".into(),
            "tune.trials=0".into(),
            "tune.points=4".into(),
            "tune.gain_margin=1000".into(),
        ],
    )
    .unwrap();
    let e = tune::resolve(&mut cfg).unwrap_err().to_string();
    assert!(
        e.contains("controller.beta") && e.contains("gain margin"),
        "{e}"
    );
}

/// On the RTHS benchmark's plant (case 1; LSC and the block-form NLSC the benchmark runs; the
/// nominal and four perturbed plants): the choice meets the margins on every plant by the
/// independent computation. Needs `DSS_SHARED_DIR` with `rths-benchmark/`.
#[test]
fn benchmark_plant_choice_meets_the_margins() {
    use dss_analysis::rths::{self, Case, Input};
    let Some(shared) = benchmark_shared() else {
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let mut targets = Targets::defaults(1.0 / rths::SAMPLE_RATE);
    targets.trials = 4;
    targets.points = 10;
    targets.corner_ratios = vec![10.0];
    let opts = case_1_options(
        &shared,
        work.path(),
        vec![dss::Scheme::Lsc, dss::Scheme::Nlsc],
        4,
        false,
        targets.clone(),
    );
    let case = Case::load(&shared, 1).unwrap();
    let motion = rths::ground_motion(Input::Elcentro, &shared, work.path()).unwrap();
    for (scheme, kind) in [
        (dss::Scheme::Lsc, SchemeKind::Lsc),
        (dss::Scheme::Nlsc, SchemeKind::NlscBlock),
    ] {
        let (p, r) = rths::tune_case(&case, &motion, scheme, &opts).unwrap();
        assert_eq!(r.plants, 5);
        let plants = rths::plants(&case, &motion, scheme, &opts, Some(&p), 4).unwrap();
        for (i, cfg) in plants.iter().enumerate() {
            assert_eq!(cfg.controller.beta, p.beta_per_s);
            let worst = worst_radius(cfg, kind, 2.0, 1e-3);
            assert!(
                worst <= 1.0 + UNIT_CIRCLE_TOL,
                "{scheme:?} plant {i}: spectral radius {worst} within the margins\n{}",
                tune::report_text(&r)
            );
        }
    }
}

/// On the RTHS benchmark's case 1 with its sensor noise and D/A converter (LSC, nominal plant):
/// the candidates whose predicted RMS command noise exceeds a tenth of the converter's ±38 mm are
/// refused for it (among them β = 555 1/s, the noise-blind choice, predicted at metres), the
/// choice is within the limit, and the engine running the chosen loop with the benchmark's noisy
/// sensors and no ground motion (200,000 samples, 49 s) has that RMS command within 10 % (the
/// loop's slowest mode, |z| = 0.99972, correlates u over about 3,600 samples). Needs
/// `DSS_SHARED_DIR` with `rths-benchmark/`.
#[test]
fn benchmark_choice_keeps_the_command_noise_within_the_limit() {
    use dss::clock::VirtualClock;
    use dss::engine::{self, ch};
    use dss_analysis::rths::{self, Case, Input};
    use dss_rig::VirtualRig;
    let Some(shared) = benchmark_shared() else {
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let mut targets = Targets::defaults(1.0 / rths::SAMPLE_RATE);
    targets.trials = 0;
    let opts = case_1_options(
        &shared,
        work.path(),
        vec![dss::Scheme::Lsc],
        0,
        true,
        targets,
    );
    let case = Case::load(&shared, 1).unwrap();
    let motion = rths::ground_motion(Input::Elcentro, &shared, work.path()).unwrap();
    let (p, r) = rths::tune_case(&case, &motion, dss::Scheme::Lsc, &opts).unwrap();
    let limit = r
        .command_noise_limit_m
        .expect("active with the D/A converter and noise");
    assert!(
        (limit - 0.1 * rths::COMMAND_RANGE_M).abs() < 1e-12,
        "{limit}"
    );
    let c = r.choice().unwrap();
    let predicted = c.command_noise_rms_m.unwrap();
    assert!(predicted > 0.0 && predicted <= limit, "{predicted}");
    let refused: Vec<_> = r
        .candidates
        .iter()
        .filter(|c| matches!(c.nominal, Some(Failure::CommandNoise { .. })))
        .collect();
    assert!(
        refused.iter().any(|c| (c.beta_per_s - 555.0).abs() < 1.0
            && c.command_noise_rms_m.is_some_and(|u| u > 0.1)),
        "{}",
        tune::report_text(&r)
    );
    for c in &refused {
        assert!(!c.command_noise_rms_m.is_some_and(|u| u <= limit));
    }
    // The engine with the chosen loop, the benchmark's sensors and no ground motion.
    let cfg = rths::plants(&case, &motion, dss::Scheme::Lsc, &opts, Some(&p), 0)
        .unwrap()
        .remove(0);
    let design = dss::simulation::design(&cfg).unwrap();
    let n = 200_000;
    let skip = 20_000;
    let mut controller = dss::simulation::build_controller(&cfg, Some(&design)).unwrap();
    let mut numerical =
        dss_structure::build_realtime(&cfg.numerical, &cfg.integrator, cfg.sample_time).unwrap();
    let mut rig = VirtualRig::new(&cfg.rig).unwrap();
    let out = engine::run(
        numerical.as_mut(),
        controller.as_mut(),
        &mut rig,
        &mut VirtualClock::new(),
        &vec![0.0; n],
        &cfg.limits,
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(out.steps, n, "{:?}", out.outcome);
    let u = out.record.column(ch::U);
    let tail = &u[skip..];
    let rms = (tail.iter().map(|v| v * v).sum::<f64>() / tail.len() as f64).sqrt();
    assert!(
        (rms / predicted - 1.0).abs() < 0.1,
        "engine RMS u {rms:e} m, predicted {predicted:e} m"
    );
}

/// The verdict agrees with the virtual test on a small-β block-form NLSC (RTHS benchmark case
/// 1, β = 10 1/s, b = 2.5 1/s, corner 50 rad/s): its closed loop keeps the double eigenvalue at
/// z = 1 of K_e's and K_σ̈'s double integrators, which round-off splits into 1 ± 1.1e-5 (beyond
/// the cluster tolerance); that pair cancels in the loop (`LoopModes::cancelled`), so the loop
/// does not grow — and the engine running it with the benchmark's noisy sensors for 49 s keeps
/// its command stationary (the RMS of the last quarter within 30 % of the second's). Before
/// the fix the tuner refused it as growing (spectral radius 1.000011). Needs `DSS_SHARED_DIR`.
#[test]
fn a_cancelled_pair_at_z_1_is_not_growth_and_the_engine_agrees() {
    use dss::clock::VirtualClock;
    use dss::engine::{self, ch};
    let Some(shared) = benchmark_shared() else {
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let (_, cfg, design, l) = benchmark_nlsc(&shared, work.path(), 1, true, (10.0, 2.5, 50.0));
    let modes = LoopModes::of(&l.open).unwrap();
    let raw = modes.closed_poles(1.0).unwrap();
    assert!(
        raw.iter().any(|z| z.norm() > 1.0 + 1e-6),
        "the split pair is there: {:?}",
        &raw[..4]
    );
    assert_eq!(modes.cancelled.len(), 2, "{:?}", modes.cancelled);
    assert!(!tune::grows(&l, 1.0).unwrap());
    let (_, bounded, rho) = modes.verdict().unwrap();
    assert!(bounded && rho < 1.0, "{rho}");
    // The engine with the benchmark's noisy sensors and no ground motion.
    let n = 200_000;
    let mut controller = dss::simulation::build_controller(&cfg, Some(&design)).unwrap();
    let mut numerical =
        dss_structure::build_realtime(&cfg.numerical, &cfg.integrator, cfg.sample_time).unwrap();
    let mut rig = dss_rig::VirtualRig::new(&cfg.rig).unwrap();
    let out = engine::run(
        numerical.as_mut(),
        controller.as_mut(),
        &mut rig,
        &mut VirtualClock::new(),
        &vec![0.0; n],
        &cfg.limits,
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(out.steps, n, "{:?}", out.outcome);
    let u = out.record.column(ch::U);
    let rms = |a: &[f64]| (a.iter().map(|v| v * v).sum::<f64>() / a.len() as f64).sqrt();
    let q = n / 4;
    let (second, last) = (rms(&u[q..2 * q]), rms(&u[3 * q..]));
    assert!(
        last > 0.0 && (last / second - 1.0).abs() < 0.3,
        "RMS u {second:e} then {last:e}"
    );
}

/// The same pair in case 2 (β = 10 1/s, b = 1.25 1/s, corner 50 rad/s), split into a complex pair
/// 1 ± 2.1e-5 i whose nearest other eigenvalue is 3.5e-4 away: cancelled. Its residue of round-off
/// is 3e-8 of the loop's response on the balanced loop, under the limit of 1e-6; on a Hessenberg
/// form of the loop it came out at 1.2e-5, and the loop was called growing (tried and dropped).
/// Needs `DSS_SHARED_DIR`.
#[test]
fn a_cancelled_complex_split_pair_at_z_1_is_not_growth() {
    let Some(shared) = benchmark_shared() else {
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let (_, _, _, l) = benchmark_nlsc(&shared, work.path(), 2, true, (10.0, 1.25, 50.0));
    let modes = LoopModes::of(&l.open).unwrap();
    let raw = modes.closed_poles(1.0).unwrap();
    assert!(
        raw.iter().any(|z| z.norm() > 1.0 + 1e-8 && z.im != 0.0),
        "the split pair is there: {:?}",
        &raw[..4]
    );
    assert_eq!(modes.cancelled.len(), 2, "{:?}", modes.cancelled);
    let (_, bounded, rho) = modes.verdict().unwrap();
    assert!(bounded && rho < 1.0, "{rho}");
}

/// The tracking objective on the RTHS benchmark's case 1 (LSC, the benchmark's noise, four
/// perturbed plants): the choice meets every target on every plant and has the least predicted
/// command noise among the candidates whose worst-case predicted J2 − floor is within the tie
/// tolerance of the best; no candidate left unchecked could have beaten it (its nominal excess is
/// above the best widened by the tolerance); and the engine's nominal run of the choice (the
/// campaign with the same seed) has the J2 − floor the tuner predicted to 0.05 points. Needs
/// `DSS_SHARED_DIR` with `rths-benchmark/`.
#[test]
fn benchmark_tracking_choice_has_the_smallest_worst_case_and_the_engine_agrees() {
    use dss_analysis::rths::{self, Case, Input};
    let Some(shared) = benchmark_shared() else {
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let mut targets = Targets::defaults(1.0 / rths::SAMPLE_RATE);
    targets.trials = 4;
    assert_eq!(targets.objective, tune::Objective::Tracking);
    let mut opts = case_1_options(
        &shared,
        work.path(),
        vec![dss::Scheme::Lsc],
        0,
        true,
        targets,
    );
    let case = Case::load(&shared, 1).unwrap();
    let motion = rths::ground_motion(Input::Elcentro, &shared, work.path()).unwrap();
    let (p, r) = rths::tune_case(&case, &motion, dss::Scheme::Lsc, &opts).unwrap();
    let text = tune::report_text(&r);
    let c = r.choice().unwrap();
    assert!(c.feasible(), "{text}");
    let worst = c.worst_excess_pts.unwrap();
    let nominal = c.excess_pts.unwrap();
    assert!(worst >= nominal && nominal > 0.0, "{text}");
    let best = r
        .candidates
        .iter()
        .filter(|x| x.feasible())
        .filter_map(|x| x.worst_excess_pts)
        .fold(f64::INFINITY, f64::min);
    let tol = 1.0 + r.targets.tie_tolerance;
    assert!(worst <= best * tol, "{text}");
    for x in &r.candidates {
        if x.feasible() && x.worst_excess_pts.is_some_and(|w| w <= best * tol) {
            assert!(
                x.command_noise_rms_m.unwrap() >= c.command_noise_rms_m.unwrap(),
                "{text}"
            );
        }
        if x.nominal.is_none() && x.perturbed.is_none() {
            assert!(x.excess_pts.is_none_or(|e| e > best * tol), "{text}");
        }
    }
    assert!(
        text.contains("predicted J2 − floor") && text.contains("why:"),
        "{text}"
    );
    // The engine on the nominal plant with the choice.
    opts.params = Some(p);
    let trials = rths::campaign(&opts).unwrap();
    assert_eq!(trials.len(), 1);
    let t = &trials[0];
    let measured = t.criteria.j2_percent - t.j2_noise_floor_pct;
    assert!(
        (measured - nominal).abs() < 0.05,
        "measured J2 − floor {measured}, predicted {nominal}\n{text}"
    );
}

/// The tracking prediction of the block-form NLSC on the RTHS benchmark's case 3 (ideal sensors,
/// El Centro) is the engine's J2 to 12 %, at a small β and at a large one. The closed loop has 63
/// states of scales from 1e-6 to 1e10 (`‖A‖ ≈ 1e14`); before its frequency response was balanced
/// ([`dss_analysis::sampled::margins::FreqResponse`]) it predicted 0.118 % at β = 555 1/s where the
/// engine measures 0.024 %, and the tuner stopped at β = 158 1/s. Needs `DSS_SHARED_DIR` with
/// `rths-benchmark/`.
#[test]
fn benchmark_nlsc_tracking_prediction_is_the_engine_s() {
    use dss_analysis::rths;
    use dss_analysis::sampled::noise::rig_noise_variances;
    use dss_analysis::sampled::tracking::{self, GroundSpectrum};
    let Some(shared) = benchmark_shared() else {
        return;
    };
    let work = tempfile::tempdir().unwrap();
    for params in [
        (158.2032, 39.5508, 791.0158),
        (555.0255, 69.3782, 2775.1274),
    ] {
        let (opts, cfg, _, l) = benchmark_nlsc(&shared, work.path(), 3, false, params);
        let acc = dss::simulation::prepare_motion(
            &cfg.ground_motion,
            &cfg.base_dir,
            cfg.sample_time,
            cfg.duration,
        )
        .unwrap()
        .acc;
        let g = GroundSpectrum::of(&acc, cfg.sample_time);
        let predicted = tracking::predict(&l, &g, rig_noise_variances(&cfg.rig))
            .unwrap()
            .unwrap()
            .j2_pct;
        let trials = rths::campaign(&opts).unwrap();
        let measured = trials[0].criteria.j2_percent;
        assert!(
            (predicted / measured - 1.0).abs() < 0.12,
            "β {}: predicted J2 {predicted} %, the engine {measured} %",
            params.0
        );
    }
}
