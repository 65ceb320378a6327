//! The serde specification: TOML round trips, rejected keys, validation errors naming the key,
//! and property tests that no input makes the rig panic.

mod common;

use dss_rig::{
    FlowModel, Interpolation, Rig, RigError, RigSpec, RigStatus, SpecimenSpec, TransferSpec,
    VirtualRig,
};
use dss_structure::HysteresisSpec;
use proptest::prelude::*;

const PAPER: &str = r#"
sample_time = 0.001
substeps = 10
delay = 0.006
interpolation = "quadratic"
seed = 2016

[transfer]
model = "first-order"
a = 75.0

[specimen]
mass = 114.3
damping = 354.6
stiffness = 158.4e3

[limits]
stroke = 0.12
force = 25e3

[sensors.lvdt]
range = 0.12
bits = 16
noise_std = 5e-6
offset = 0.0

[sensors.load_cell]
range = 25e3
bits = 16
noise_std = 2.5
offset = 0.0
"#;

#[test]
fn documented_toml_is_the_paper_rig() {
    assert_eq!(
        RigSpec::from_toml_str(PAPER).unwrap(),
        RigSpec::enokida2016()
    );
    // defaults: substeps, interpolation, seed, limits, sensors may be left out
    let minimal = r#"
        sample_time = 0.001
        delay = 0.006
        transfer = { model = "first-order", a = 75.0 }
        specimen = { mass = 114.3, damping = 354.6, stiffness = 158.4e3 }
    "#;
    assert_eq!(
        RigSpec::from_toml_str(minimal).unwrap(),
        RigSpec::enokida2016()
    );
}

#[test]
fn documented_servo_hydraulic_toml() {
    let text = r#"
        sample_time = 0.001
        delay = 0.00336
        [transfer]
        model = "servo-hydraulic"
        gain = 71.67
        valve = { frequency = 150.0, damping = 0.7 }
        flow_gain = 1.0e-3
        leakage = 1.0e-11
        piston_area = 1.19e-3
        oil_volume = 3.2e-4
        bulk_modulus = 1.4e9
        piston_mass = 10.0
        piston_damping = 0.0
        supply_pressure = 21e6
        flow = "linearised"
        [specimen]
        mass = 114.3
        damping = 354.6
        stiffness = 158.4e3
    "#;
    let spec = RigSpec::from_toml_str(text).unwrap();
    let want = RigSpec::enokida2016_servo_hydraulic();
    assert_eq!(spec.transfer, want.transfer);
    assert!((spec.delay - want.delay).abs() < 1e-15);
    let with_valve = r#"
        sample_time = 0.001
        delay = 0.006
        transfer = { model = "first-order", a = 75.0, servo_valve = { frequency = 150.0, damping = 0.7 } }
        specimen = { mass = 114.3, damping = 354.6, stiffness = 158.4e3 }
    "#;
    let spec = RigSpec::from_toml_str(with_valve).unwrap();
    let TransferSpec::FirstOrder(f) = &spec.transfer else {
        panic!()
    };
    assert_eq!(f.servo_valve.unwrap().frequency, 150.0);
}

#[test]
fn hysteretic_specimen_toml() {
    let text = r#"
        sample_time = 0.001
        delay = 0.006
        transfer = { model = "first-order", a = 75.0 }
        [specimen]
        mass = 114.3
        damping = 354.6
        hysteresis = { model = "trilinear", k0 = 158.4e3, d1 = 0.015, d2 = 0.030, k2_ratio = 0.5, k3_ratio = 0.1 }
    "#;
    let spec = RigSpec::from_toml_str(text).unwrap();
    assert_eq!(
        spec.specimen.hysteresis,
        Some(HysteresisSpec::enokida2016())
    );
    assert_eq!(spec.specimen.stiffness, None);
    let bad = text.replace("k3_ratio = 0.1", "k3_ratio = 0.1, k4 = 1.0");
    assert!(matches!(
        RigSpec::from_toml_str(&bad),
        Err(RigError::Parse(_))
    ));
}

#[test]
fn round_trip_through_toml() {
    let mut orifice = RigSpec::enokida2016_servo_hydraulic();
    if let TransferSpec::ServoHydraulic(s) = &mut orifice.transfer {
        s.flow = FlowModel::Orifice;
    }
    let mut linear = common::with_servo_valve(RigSpec::enokida2016(), 99.0, 0.4);
    linear.interpolation = Interpolation::Linear;
    let mut hyst = RigSpec::enokida2016();
    hyst.specimen = SpecimenSpec::hysteretic(100.0, 300.0, HysteresisSpec::enokida2016());
    for spec in [RigSpec::enokida2016(), orifice, linear, hyst] {
        let text = spec.to_toml_string().unwrap();
        assert_eq!(RigSpec::from_toml_str(&text).unwrap(), spec, "{text}");
    }
}

#[test]
fn unknown_and_misspelt_keys_are_rejected() {
    for (bad, needle) in [
        (PAPER.replace("substeps", "sub_steps"), "sub_steps"),
        (PAPER.replace("a = 75.0", "a = 75.0\ntau = 1.0"), "tau"),
        (
            PAPER.replace("damping = 354.6", "damping = 354.6\ncolour = 1"),
            "colour",
        ),
        (
            PAPER.replace("bits = 16\nnoise_std = 2.5", "bits = 16\nnoise = 2.5"),
            "noise",
        ),
        (PAPER.replace("first-order", "second-order"), "second-order"),
        (PAPER.replace("\"quadratic\"", "\"cubic\""), "cubic"),
    ] {
        match RigSpec::from_toml_str(&bad) {
            Err(RigError::Parse(msg)) => assert!(msg.contains(needle), "{needle}: {msg}"),
            other => panic!("{needle}: expected a parse error, got {other:?}"),
        }
    }
}

#[test]
fn non_physical_values_name_their_key() {
    type Change = Box<dyn Fn(&mut RigSpec)>;
    let cases: Vec<(&str, Change)> = vec![
        ("rig.specimen.mass", Box::new(|s| s.specimen.mass = 0.0)),
        (
            "rig.specimen.mass",
            Box::new(|s| s.specimen.mass = f64::NAN),
        ),
        (
            "rig.specimen.damping",
            Box::new(|s| s.specimen.damping = -1.0),
        ),
        (
            "rig.specimen.stiffness",
            Box::new(|s| s.specimen.stiffness = Some(-5.0)),
        ),
        (
            "rig.specimen.stiffness",
            Box::new(|s| s.specimen.stiffness = None),
        ),
        ("rig.sample_time", Box::new(|s| s.sample_time = -1e-3)),
        ("rig.substeps", Box::new(|s| s.substeps = 0)),
        ("rig.substeps", Box::new(|s| s.substeps = 5000)),
        ("rig.delay", Box::new(|s| s.delay = 0.5e-3)), // < T with quadratic
        ("rig.delay", Box::new(|s| s.delay = f64::INFINITY)),
        (
            "rig.transfer.a",
            Box::new(|s| {
                s.transfer = TransferSpec::FirstOrder(dss_rig::FirstOrderSpec {
                    a: 0.0,
                    servo_valve: None,
                })
            }),
        ),
        ("rig.limits.stroke", Box::new(|s| s.limits.stroke = 0.0)),
        ("rig.limits.force", Box::new(|s| s.limits.force = -1.0)),
        (
            "rig.sensors.lvdt.bits",
            Box::new(|s| s.sensors.lvdt.bits = 1),
        ),
        (
            "rig.sensors.load_cell.bits",
            Box::new(|s| s.sensors.load_cell.bits = 40),
        ),
        (
            "rig.sensors.lvdt.noise_std",
            Box::new(|s| s.sensors.lvdt.noise_std = -1.0),
        ),
        (
            "rig.sensors.load_cell.range",
            Box::new(|s| s.sensors.load_cell.range = 0.0),
        ),
        (
            "rig.sensors.lvdt.offset",
            Box::new(|s| s.sensors.lvdt.offset = f64::NAN),
        ),
    ];
    for (key, change) in cases {
        let mut spec = RigSpec::enokida2016();
        change(&mut spec);
        let err = VirtualRig::new(&spec).unwrap_err();
        match &err {
            RigError::InvalidSpec { key: k, .. } => assert_eq!(k, key),
            other => panic!("{key}: {other:?}"),
        }
        assert!(err.to_string().starts_with(&format!("{key}: ")), "{err}");
    }
    // servo-hydraulic keys
    let mut spec = RigSpec::enokida2016_servo_hydraulic();
    if let TransferSpec::ServoHydraulic(s) = &mut spec.transfer {
        s.valve.damping = 0.0;
    }
    let err = spec.validate().unwrap_err().to_string();
    assert!(
        err.starts_with("rig.transfer.valve.damping: must be a positive finite number, got 0"),
        "{err}"
    );
    let mut spec = RigSpec::enokida2016_servo_hydraulic();
    if let TransferSpec::ServoHydraulic(s) = &mut spec.transfer {
        s.oil_volume = -1.0;
    }
    let err = spec.validate().unwrap_err().to_string();
    assert!(err.starts_with("rig.transfer.oil_volume"), "{err}");
    // the interpolator's own delay is explained
    let mut spec = RigSpec::enokida2016();
    spec.delay = 0.4e-3;
    let err = spec.validate().unwrap_err().to_string();
    assert!(err.contains("quadratic") && err.contains("linear"), "{err}");
    spec.interpolation = Interpolation::Hold;
    assert!(spec.validate().is_ok());
    spec.delay = 0.0;
    assert!(VirtualRig::new(&spec).is_ok());
}

#[test]
fn specimen_needs_a_restoring_force() {
    let mut spec = RigSpec::enokida2016();
    spec.specimen.stiffness = None;
    assert!(
        matches!(spec.validate(), Err(RigError::InvalidSpec { key, .. }) if key == "rig.specimen.stiffness")
    );
    // not both
    spec.specimen = SpecimenSpec::enokida2016();
    spec.specimen.hysteresis = Some(HysteresisSpec::enokida2016());
    assert!(
        matches!(spec.validate(), Err(RigError::InvalidSpec { key, .. }) if key == "rig.specimen.hysteresis")
    );
    // the law's own errors are prefixed with the specimen's key
    spec.specimen = SpecimenSpec::hysteretic(
        114.3,
        354.6,
        HysteresisSpec::Trilinear {
            k0: 158.4e3,
            d1: 0.03,
            d2: 0.015,
            k2_ratio: 0.5,
            k3_ratio: 0.1,
        },
    );
    let err = VirtualRig::new(&spec).unwrap_err();
    assert!(
        err.to_string().starts_with("rig.specimen.hysteresis.d2: "),
        "{err}"
    );
    // the restoring law seen from outside
    assert_eq!(
        SpecimenSpec::enokida2016().restoring_law(),
        Some(HysteresisSpec::Linear { k: 158.4e3 })
    );
    assert_eq!(
        SpecimenSpec::hysteretic(1.0, 0.0, HysteresisSpec::enokida2016()).initial_stiffness(),
        158.4e3
    );
}

fn arb_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-1.0),
        Just(0.0),
        1e-6f64..1e6,
        -1e6f64..1e6,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Any value in any field either validates or is rejected with InvalidSpec; never a panic,
    /// and a spec that validates builds a rig that can be stepped.
    #[test]
    fn arbitrary_values_never_panic(
        field in 0usize..9,
        value in arb_value(),
        substeps in 0usize..40,
        u in prop::collection::vec(-1.0f64..1.0, 1..40),
    ) {
        let mut spec = RigSpec::enokida2016();
        spec.substeps = substeps;
        match field {
            0 => spec.specimen.mass = value,
            1 => spec.specimen.damping = value,
            2 => spec.specimen.stiffness = Some(value),
            3 => spec.delay = value,
            4 => spec.sample_time = value.abs().min(1.0),
            5 => spec.limits.stroke = value,
            6 => spec.sensors.lvdt.noise_std = value,
            7 => spec.sensors.load_cell.offset = value,
            _ => if let TransferSpec::FirstOrder(f) = &mut spec.transfer { f.a = value },
        }
        match VirtualRig::new(&spec) {
            Err(RigError::InvalidSpec { key, .. }) => prop_assert!(key.starts_with("rig.")),
            Err(other) => prop_assert!(false, "unexpected error {other:?}"),
            Ok(mut rig) => {
                rig.start().unwrap();
                for uk in u {
                    let m = rig.step(uk).unwrap();
                    prop_assert!(m.x_p.is_finite() && m.f_p.is_finite());
                    let tr = rig.truth().unwrap();
                    prop_assert!(tr.x_p.abs() <= spec.limits.stroke);
                }
            }
        }
    }

    /// Arbitrary finite commands (including absurd ones) give finite readings and flags, never a
    /// panic or an error; the stroke never exceeds its limit.
    #[test]
    fn arbitrary_commands_are_handled(
        u in prop::collection::vec(prop_oneof![-1e3f64..1e3, -0.2f64..0.2], 1..200),
        servo_hydraulic in any::<bool>(),
    ) {
        let spec = if servo_hydraulic {
            RigSpec::enokida2016_servo_hydraulic()
        } else {
            RigSpec::enokida2016()
        };
        let mut rig = VirtualRig::new(&spec).unwrap();
        rig.start().unwrap();
        for uk in u {
            let m = rig.step(uk).unwrap();
            prop_assert!(m.x_p.is_finite() && m.f_p.is_finite());
            prop_assert!(m.x_p.abs() <= 0.12 + 1e-9);
            let tr = rig.truth().unwrap();
            prop_assert!(tr.x_p.abs() <= 0.12);
            if tr.x_p.abs() >= 0.12 {
                prop_assert!(m.status.contains(RigStatus::STROKE_LIMIT));
            }
        }
    }
}
