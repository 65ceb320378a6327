//! Acceptance of the identification: the paper's white-noise test on the virtual rig with its
//! default sensor noise, identified back to the rig's parameters.

use std::path::Path;

use dss::TestConfig;
use dss::design::{PhysicalModel, TransferModel};
use dss_analysis::identification::record::IdRecord;
use dss_analysis::identification::signal::NoiseOptions;
use dss_analysis::identification::{IdentifyOptions, identify, run_test};
use dss_analysis::reproduce::ACCURATE;
use dss_rig::{Interpolation, RigSpec, ServoValveSpec, TransferSpec};

fn within(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs()
}

#[test]
fn the_paper_rig_is_identified_within_the_acceptance_tolerances() {
    let spec = RigSpec::enokida2016();
    let rec = run_test(&spec, &NoiseOptions::default()).unwrap();
    assert_eq!(rec.len(), 120_000);
    // Through the CSV, as `dss rig identify-test` and `dss identify` exchange it.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("record.csv");
    rec.write(&path).unwrap();
    let rec = IdRecord::read(&path).unwrap();
    assert_eq!(rec.interpolation, Some(spec.interpolation));
    let id = identify(&rec, "record.csv", &IdentifyOptions::default()).unwrap();
    let t = &id.transfer;
    let s = &id.specimen;
    eprintln!("{}", id.text());
    assert!(within(t.a.value, 75.0, 0.02), "a = {}", t.a.value);
    assert!(
        (t.tau_s.value - 6e-3).abs() < 0.5e-3,
        "τ = {}",
        t.tau_s.value
    );
    assert!(within(s.mass.value, 114.3, 0.02), "m_p = {}", s.mass.value);
    assert!(
        within(s.stiffness.value, 158.4e3, 0.02),
        "k_p = {}",
        s.stiffness.value
    );
    assert!(
        within(s.damping.value, 354.6, 0.10),
        "c_p = {}",
        s.damping.value
    );
    // Tighter than the acceptance: the model is the rig's exact sampled structure.
    assert!(within(t.a.value, 75.0, 2e-3) && (t.tau_s.value - 6e-3).abs() < 20e-6);
    // The jackknife errors are small and positive, and a and τ lie within a few of them.
    for e in [t.a, t.tau_s, t.gain, s.mass, s.damping, s.stiffness] {
        assert!(e.std > 0.0 && e.std < 0.01 * e.value.abs(), "{e:?}");
    }
    assert!((t.a.value - 75.0).abs() < 5.0 * t.a.std);
    assert!((t.tau_s.value - 6e-3).abs() < 5.0 * t.tau_s.std);

    // Without the rig's interpolation in the model (a plain zero-order hold) the fit still
    // recovers a and τ: τ is the delay after the hold either way.
    let hold = identify(
        &rec,
        "record.csv",
        &IdentifyOptions {
            interpolation: Some(Interpolation::Hold),
            ..IdentifyOptions::default()
        },
    )
    .unwrap();
    assert!(within(hold.transfer.a.value, 75.0, 0.02));
    assert!((hold.transfer.tau_s.value - 6e-3).abs() < 0.05e-3);

    // The fragment goes into a description that `dss design` accepts.
    let merged = id
        .merge_into(ACCURATE, "merged.toml", Path::new("."))
        .unwrap();
    let cfg = TestConfig::from_toml(&merged, "merged.toml", Path::new("."), &[]).unwrap();
    assert_eq!(
        cfg.design.physical,
        PhysicalModel::Sdof {
            mass: s.mass.value,
            damping: s.damping.value,
            stiffness: s.stiffness.value
        }
    );
    assert_eq!(
        cfg.design.transfer,
        TransferModel::FirstOrder { a: t.a.value }
    );
    assert_eq!(cfg.rig.delay, t.tau_s.value);
    let d = dss::simulation::design(&cfg).unwrap();
    assert_eq!(d.a, t.a.value);
    let frag = id.fragment();
    assert!(frag.contains("[design]") && frag.contains("[rig]") && frag.contains("delay = "));
    let with_overrides =
        TestConfig::from_toml(ACCURATE, "a", Path::new("."), &id.overrides()).unwrap();
    assert_eq!(with_overrides.design.physical, cfg.design.physical);
    // A relative record in the base description is made absolute in the merged one.
    let base = ACCURATE.replace(
        "ground_motion = { builtin = \"default\" }",
        "ground_motion = { file = \"records/kobe.txt\", column = 1, units = \"cm/s2\" }",
    );
    assert_ne!(base, ACCURATE);
    let merged = id
        .merge_into(&base, "b.toml", Path::new("/data/tests"))
        .unwrap();
    let cfg = TestConfig::from_toml(&merged, "merged.toml", Path::new("/elsewhere"), &[]).unwrap();
    let dss_motion::MotionSource::File { path, .. } = &cfg.ground_motion.source else {
        panic!("expected a file source");
    };
    assert_eq!(path, Path::new("/data/tests/records/kobe.txt"));
}

#[test]
fn a_servo_valve_stage_is_identified_when_present() {
    let mut spec = RigSpec::enokida2016();
    spec.transfer = TransferSpec::FirstOrder(dss_rig::FirstOrderSpec {
        a: 75.0,
        servo_valve: Some(ServoValveSpec {
            frequency: 60.0,
            damping: 0.7,
        }),
    });
    let rec = run_test(&spec, &NoiseOptions::default()).unwrap();
    let id = identify(
        &rec,
        "valve",
        &IdentifyOptions {
            servo_valve: true,
            band_transfer: (0.5, 80.0),
            ..IdentifyOptions::default()
        },
    )
    .unwrap();
    let t = &id.transfer;
    eprintln!("{}", id.text());
    assert!(within(t.a.value, 75.0, 0.02), "a = {}", t.a.value);
    assert!(
        (t.tau_s.value - 6e-3).abs() < 0.5e-3,
        "τ = {}",
        t.tau_s.value
    );
    assert!(within(t.valve_hz.unwrap().value, 60.0, 0.05));
    assert!(within(t.valve_zeta.unwrap().value, 0.7, 0.1));
    // The design keeps the first-order model (the paper's structure cannot invert a relative
    // degree of 3); the cascade is in the fragment as a comment, and `dss design` refuses it
    // with its reason if one puts it in.
    let merged = id.merge_into(ACCURATE, "m.toml", Path::new(".")).unwrap();
    let cfg = TestConfig::from_toml(&merged, "m.toml", Path::new("."), &[]).unwrap();
    assert_eq!(
        cfg.design.transfer,
        TransferModel::FirstOrder { a: t.a.value }
    );
    assert!(dss::simulation::design(&cfg).is_ok());
    let cascade = id.cascade_toml().unwrap();
    assert!(id.fragment().contains(&cascade));
    let with = TestConfig::from_toml(
        ACCURATE,
        "c",
        Path::new("."),
        &[format!("design.transfer={cascade}")],
    )
    .unwrap();
    let TransferModel::Tf { num, den } = &with.design.transfer else {
        panic!(
            "expected a transfer function, got {:?}",
            with.design.transfer
        );
    };
    assert_eq!((num.len(), den.len()), (1, 4));
    let g = with.design.transfer.zpk().unwrap();
    let w = 2.0 * std::f64::consts::PI * 20.0;
    let s = num_complex::Complex64::new(0.0, w);
    let wv = 2.0 * std::f64::consts::PI * t.valve_hz.unwrap().value;
    let zv = t.valve_zeta.unwrap().value;
    let want = t.a.value / (s + t.a.value) * wv * wv / (s * s + 2.0 * zv * wv * s + wv * wv);
    assert!((g.eval(s) - want).norm() < 1e-9 * want.norm());
    // The cascade (relative degree 3) designs too, with two properness stages on K_e.
    let d = dss::simulation::design(&with).unwrap();
    assert_eq!(d.properness_stages, 2);
}

#[test]
fn bad_records_are_refused_with_the_reason() {
    let too_loud = NoiseOptions {
        rms: 5e-3,
        duration: 10.0,
        ..NoiseOptions::default()
    };
    let e = run_test(&RigSpec::enokida2016(), &too_loud)
        .unwrap_err()
        .to_string();
    assert!(e.contains("force limit") && e.contains("RMS"), "{e}");
    let rec = run_test(
        &RigSpec::enokida2016(),
        &NoiseOptions {
            duration: 10.0,
            ..NoiseOptions::default()
        },
    )
    .unwrap();
    let e = identify(
        &rec,
        "short",
        &IdentifyOptions {
            band_transfer: (30.0, 30.05),
            ..IdentifyOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("band-transfer"), "{e}");
}
