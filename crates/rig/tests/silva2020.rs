//! The RTHS benchmark's transfer system (`model = "silva2020"`) against python-control's
//! `feedback` of the benchmark's blocks and scipy's zero-order-hold step response
//! (fixture `fixtures/silva2020.json`, made by `scripts/rths_benchmark_fixtures.py`).

use dss_rig::{Interpolation, Rig, RigSpec, Silva2020Spec, SpecimenSpec, TransferSpec, VirtualRig};
use serde_json::Value;

fn fixture() -> Value {
    serde_json::from_str(include_str!("fixtures/silva2020.json")).unwrap()
}

fn rig_for(p: &Value) -> VirtualRig {
    let f = |k: &str| p["params"][k].as_f64().unwrap();
    let mut spec = RigSpec::enokida2016().with_ideal_sensors();
    spec.sample_time = 1.0 / 4096.0;
    spec.substeps = 1;
    spec.delay = 0.0;
    spec.interpolation = Interpolation::Hold;
    spec.transfer = TransferSpec::Silva2020(Silva2020Spec {
        gain: f("gain"),
        a1_beta0: f("a1_beta0"),
        a2: f("a2"),
        a3: f("a3"),
        beta1: f("beta1"),
        beta2: f("beta2"),
    });
    spec.specimen = SpecimenSpec::linear(f("m_e"), f("c_e"), f("k_e"));
    VirtualRig::new(&spec).unwrap()
}

#[test]
fn silva2020_matches_the_benchmark_closed_form() {
    let fx = fixture();
    for case in ["nominal", "perturbed"] {
        let p = &fx[case];
        let rig = rig_for(p);
        let freqs = p["frequency_hz"].as_array().unwrap();
        for (i, f) in freqs.iter().enumerate() {
            let f = f.as_f64().unwrap();
            let want = num_complex::Complex64::new(
                p["re"][i].as_f64().unwrap(),
                p["im"][i].as_f64().unwrap(),
            );
            let got = rig.transfer_frequency_response(f);
            assert!(
                (got - want).norm() < 1e-8 * want.norm(),
                "{case} {f} Hz: {got} vs python-control {want}"
            );
        }
    }
}

#[test]
fn silva2020_sampled_step_response_is_the_zoh_discretisation() {
    let fx = fixture();
    for case in ["nominal", "perturbed"] {
        let p = &fx[case];
        let mut rig = rig_for(p);
        let u = p["step_amplitude_m"].as_f64().unwrap();
        let want: Vec<f64> = p["step_x_m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        rig.start().unwrap();
        let mut worst: f64 = 0.0;
        for w in want.iter().skip(1) {
            let m = rig.step(u).unwrap();
            assert!(m.status.is_ok(), "{case}: {:?}", m.status);
            worst = worst.max((m.x_p - w).abs());
            // The load cell measures the actuator's force on the specimen: at rest k_e·x.
        }
        assert!(worst < 1e-9 * u, "{case}: worst {worst} m");
        let k_e = p["params"]["k_e"].as_f64().unwrap();
        let t = rig.truth().unwrap();
        assert!(
            (t.f_p - k_e * t.x_p).abs() < 0.05 * k_e * u,
            "{case}: {t:?}"
        );
    }
}

#[test]
fn silva2020_refuses_a_hysteretic_specimen() {
    let mut spec = RigSpec::enokida2016();
    spec.transfer = TransferSpec::Silva2020(Silva2020Spec::nominal());
    spec.specimen = SpecimenSpec::hysteretic(
        29.13,
        100.0,
        dss_structure::HysteresisSpec::Linear { k: 1.19e6 },
    );
    let e = VirtualRig::new(&spec).unwrap_err().to_string();
    assert!(
        e.contains("rig.specimen.hysteresis") && e.contains("silva2020"),
        "{e}"
    );
}

#[test]
fn silva2020_parses_from_toml_with_defaults() {
    let text = r#"
sample_time = 0.000244140625
delay = 0.0
interpolation = "hold"
[transfer]
model = "silva2020"
a3 = 4.0
[specimen]
mass = 29.13
damping = 3.6
stiffness = 1190e3
"#;
    let spec = RigSpec::from_toml_str(text).unwrap();
    let TransferSpec::Silva2020(p) = &spec.transfer else {
        panic!("{spec:?}")
    };
    assert_eq!(p.a3, 4.0);
    assert_eq!(p.beta2, Silva2020Spec::nominal().beta2);
}
