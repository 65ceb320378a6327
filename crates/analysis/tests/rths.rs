//! The RTHS benchmark port: the reference structure against scipy, the design's plant against
//! python-control (fixtures made by `scripts/rths_benchmark_fixtures.py`). Needs the shared data
//! (`DSS_SHARED_DIR`, with `rths-benchmark/`); skips with a message where it is absent.

use std::path::PathBuf;

use dss_analysis::rths::{self, Case, reference};
use serde_json::Value;

fn shared() -> Option<PathBuf> {
    let dir = PathBuf::from(std::env::var_os("DSS_SHARED_DIR")?);
    if rths::case::folder(&dir).join("case-1.toml").exists() {
        Some(dir)
    } else {
        None
    }
}

#[test]
fn reference_structure_equals_scipy() {
    let Some(dir) = shared() else {
        eprintln!("skipped: DSS_SHARED_DIR (with rths-benchmark/) is not set or absent");
        return;
    };
    let fx: Value = serde_json::from_str(include_str!("fixtures/rths_reference.json")).unwrap();
    let case = Case::load(&dir, 1).unwrap();
    let ts = fx["sample_time_s"].as_f64().unwrap();
    let n = fx["samples"].as_u64().unwrap() as usize;
    let every = fx["every"].as_u64().unwrap() as usize;
    let ag: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * ts;
            0.4 * (2.0 * std::f64::consts::PI * 0.5 * 10.0 * t * t / 5.0).sin()
        })
        .collect();
    let x = reference::response(&case.m, &case.c, &case.k, &ag, ts).unwrap();
    for (j, floor) in fx["x_m"].as_array().unwrap().iter().enumerate() {
        let want: Vec<f64> = floor
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let peak = want.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(peak > 1e-5, "floor {j}: peak {peak}");
        for (i, w) in want.iter().enumerate() {
            let got = x[j][i * every];
            assert!(
                (got - w).abs() < 1e-8 * peak,
                "floor {j}, sample {}: {got} vs {w}",
                i * every
            );
        }
    }
}

#[test]
fn design_plant_equals_python_control() {
    let fx: Value =
        serde_json::from_str(include_str!("../../rig/tests/fixtures/silva2020.json")).unwrap();
    let (num, den) = rths::plant_tf(&rths::nominal_plant(), rths::case::K_E).unwrap();
    let want_den: Vec<f64> = fx["nominal"]["den"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let want_num = fx["nominal"]["num"][0].as_f64().unwrap();
    assert_eq!(den.len(), 6, "{den:?}");
    let lead = den[0];
    for (g, w) in den.iter().zip(&want_den) {
        assert!(
            (g / lead - w).abs() < 1e-9 * w.abs(),
            "{den:?} vs {want_den:?}"
        );
    }
    assert_eq!(num.len(), 1, "{num:?}");
    assert!(
        (num[0] / lead - want_num).abs() < 1e-9 * want_num,
        "{num:?} vs {want_num}"
    );
}

#[test]
fn cases_load_and_a_bad_case_is_named() {
    let Some(dir) = shared() else {
        eprintln!("skipped: DSS_SHARED_DIR (with rths-benchmark/) is not set or absent");
        return;
    };
    for n in 1..=4 {
        let c = Case::load(&dir, n).unwrap();
        assert_eq!(c.floors(), 3);
        assert!(c.m[(0, 0)] > rths::case::M_E);
    }
    let e = Case::load(&dir, 9).unwrap_err().to_string();
    assert!(e.contains("case-9.toml"), "{e}");
}

/// Options of a short campaign: case 1, the chirp, fixed loop parameters, the benchmark's noise.
fn short_options(shared: PathBuf, work: &std::path::Path) -> rths::Options {
    rths::Options {
        shared,
        cases: vec![1],
        inputs: vec![rths::Input::Chirp],
        trials: 0,
        schemes: vec![dss::config::Scheme::Lsc],
        noise: true,
        seed: 5,
        // A loop whose command stays within the benchmark's D/A converter (±38 mm) with the
        // noise (docs/validation.md, section 7).
        params: Some(rths::LoopParams {
            beta_per_s: 100.0,
            b_per_s: 25.0,
            corner_rad_s: 1000.0,
        }),
        targets: dss_analysis::tune::Targets::defaults(1.0 / rths::SAMPLE_RATE),
        hs: dss::controller::HsCompensation {
            order: 0,
            horizon: 0.0,
            inverse_actuator: None,
        },
        work_dir: work.to_path_buf(),
    }
}

#[test]
fn the_lean_run_gives_the_criteria_of_dss_simulate_and_clean_figures() {
    let Some(dir) = shared() else {
        eprintln!("skipped: DSS_SHARED_DIR (with rths-benchmark/) is not set or absent");
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let opts = short_options(dir.clone(), work.path());
    let case = Case::load(&dir, 1).unwrap();
    let motion = rths::ground_motion(rths::Input::Chirp, &dir, work.path()).unwrap();
    // dss's noise-blind choice for case 1 (β = 555 1/s, corner 5550 rad/s): its command
    // saturates the D/A converter, which both paths must count alike.
    let saturating = rths::LoopParams {
        beta_per_s: 555.0,
        b_per_s: 69.0,
        corner_rad_s: 5550.0,
    };
    let mut t = rths::description(
        &case,
        &motion,
        dss::config::Scheme::Nlsc,
        &opts,
        Some(&saturating),
        0,
    )
    .unwrap();
    // A perturbed plant (trial 3's draws) and 2 s of the chirp keep the test short.
    t = rths::uncertainty(opts.seed).perturbed(&t, 3).unwrap();
    rths::partition(&mut t, &case).unwrap();
    t.insert("duration".into(), 2.0.into());
    let text = toml::to_string(&t).unwrap();
    let cfg = dss::TestConfig::from_toml(&text, "test", work.path(), &[]).unwrap();
    // The full path, `dss simulate`'s: every channel recorded, the criteria from the record.
    let sim = dss::simulate(&cfg, &mut |_, _| {}).unwrap();
    let ts = cfg.sample_time;
    let ag = &sim.motion.acc;
    let r = reference::response(&case.m, &case.c, &case.k, ag, ts).unwrap();
    let rec = &sim.outcome.record;
    use dss::engine::ch;
    let floors: Vec<&[f64]> = (1..r.len())
        .filter_map(|j| rec.get(&format!("x_{j}_m")))
        .collect();
    let refs: Vec<&[f64]> = r.iter().map(|x| &x[..]).collect();
    let want = dss::criteria::Criteria::evaluate(
        rec.column(ch::X_P),
        rec.column(ch::X_N),
        &floors,
        &refs,
        ts,
    );
    // The lean path over the same motion.
    let (e, kept) = rths::run::run(&cfg, ag, &r).unwrap();
    assert_eq!(e.outcome, sim.outcome.outcome.kind.name());
    assert_eq!(e.criteria, want);
    assert_eq!(kept.len(), rec.len());
    assert_eq!(kept.x_true(), rec.column(ch::X_P_TRUE));
    assert_eq!(kept.floors().len(), 2);
    assert_eq!(
        e.peak_force_n,
        dss::engine::metrics::max_abs(rec.column(ch::F_P_TRUE))
    );
    assert!(e.j2_noise_floor_pct > 0.0 && e.criteria.j2_percent >= e.j2_noise_floor_pct);
    // The benchmark's D/A converter on the command: ±38 mm, 18 bits; the fraction of saturated
    // commands is the one `dss simulate`'s summary counts from the same flags.
    assert_eq!(
        cfg.rig.command_converter,
        Some(dss_rig::CommandConverterSpec {
            range: 0.038,
            bits: 18
        })
    );
    assert_eq!(
        e.command_saturated_fraction,
        sim.summary.command_saturated_fraction
    );
    assert_eq!(
        sim.summary.command_saturated_samples,
        dss::engine::metrics::command_saturated_samples(rec.column(ch::STATUS))
    );
    assert!(
        e.command_saturated_fraction > 0.0 && e.command_saturated_fraction <= 1.0,
        "{}",
        e.command_saturated_fraction
    );
    // The figures of this run, checked on their pixels and SVG.
    let shown = rths::figures::Shown {
        case: 1,
        input: rths::Input::Chirp,
        trial: 3,
        scheme: "nlsc",
        kept,
        reference: std::sync::Arc::new(r),
    };
    for (name, fig) in [
        ("tracking", rths::figures::tracking(&shown)),
        ("floors", rths::figures::floors(&shown)),
    ] {
        let d = dss_plot::inspect::defects(&fig).unwrap();
        assert!(d.is_empty(), "{name}: {d:#?}");
    }
    assert_eq!(rths::figures::floors(&shown).panels.len(), 3);
}

#[test]
fn a_campaign_stops_when_asked_and_writes_its_folder_with_a_manifest() {
    use std::sync::atomic::AtomicBool;
    let Some(dir) = shared() else {
        eprintln!("skipped: DSS_SHARED_DIR (with rths-benchmark/) is not set or absent");
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let out = work.path().join("out");
    let opts = short_options(dir, &out);
    // Set before it starts: no run is made.
    let stopped = rths::into_folder(&opts, false, true, &AtomicBool::new(true)).unwrap();
    assert!(stopped.is_none());
    assert!(!out.join("trials.csv").exists());
    // A real (short) campaign: the CLI's files, the figures, the manifest naming them.
    let mut opts = opts;
    opts.trials = 1;
    let w = rths::into_folder(&opts, false, true, &AtomicBool::new(false))
        .unwrap()
        .unwrap();
    assert_eq!(w.trials.len(), 2);
    let names: Vec<String> = w
        .files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for f in [
        "trials.csv",
        "summary.json",
        "rths-criteria.png",
        "rths-tracking-case-1-chirp-trial-0-lsc.png",
        "rths-floors-case-1-chirp-trial-0-lsc.png",
    ] {
        assert!(names.iter().any(|n| n == f), "{f}: {names:?}");
        assert!(out.join(f).exists(), "{f}");
    }
    let manifest = std::fs::read_to_string(out.join(".dss-run.json")).unwrap();
    assert!(manifest.contains("rths-criteria.png"), "{manifest}");
    let fig = rths::figures::criteria(&w.trials);
    let d = dss_plot::inspect::defects(&fig).unwrap();
    assert!(d.is_empty(), "criteria: {d:#?}");
    assert_eq!(fig.panels.len(), 3);
    assert_eq!(fig.panels[1].series[0].points.len(), 2);
    // A folder with a file dss did not write is refused, naming it, unless forced.
    std::fs::write(out.join("mine.txt"), "x").unwrap();
    let e = rths::into_folder(&opts, false, false, &AtomicBool::new(true)).unwrap_err();
    assert!(e.to_string().contains("mine.txt"), "{e}");
    assert!(
        rths::into_folder(&opts, true, false, &AtomicBool::new(true))
            .unwrap()
            .is_none()
    );
    assert!(out.join("mine.txt").exists());
}
