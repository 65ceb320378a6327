//! The general linear transfer system (`model = "linear"`): the RTHS benchmark's plant written
//! as transfer functions and as a state space gives the named model's virtual test and
//! python-control's frequency response (fixture `fixtures/linear_rig.json`, made by
//! `scripts/linear_rig_fixtures.py`); bad descriptions are refused naming the key.

use dss_rig::{
    Interpolation, LinearSpec, Rig, RigSpec, Silva2020Spec, SpecimenSpec, TransferSpec, VirtualRig,
};
use num_complex::Complex64;
use serde_json::Value;

fn fixture() -> Value {
    serde_json::from_str(include_str!("fixtures/linear_rig.json")).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(floats).collect()
}

fn base(fx: &Value, transfer: TransferSpec) -> RigSpec {
    let f = |k: &str| fx["params"][k].as_f64().unwrap();
    let mut spec = RigSpec::enokida2016().with_ideal_sensors();
    spec.sample_time = 1.0 / 4096.0;
    spec.substeps = 1;
    spec.delay = 0.0;
    spec.interpolation = Interpolation::Hold;
    spec.transfer = transfer;
    spec.specimen = SpecimenSpec::linear(f("m_e"), f("c_e"), f("k_e"));
    spec.limits.stroke = 0.038;
    spec.limits.force = 8900.0;
    spec
}

fn tf_form(fx: &Value) -> TransferSpec {
    TransferSpec::Linear(LinearSpec {
        den: Some(floats(&fx["den"])),
        num_command: Some(floats(&fx["num_command"])),
        num_displacement: Some(floats(&fx["num_displacement"])),
        ..LinearSpec::default()
    })
}

fn ss_form(fx: &Value) -> TransferSpec {
    TransferSpec::Linear(LinearSpec {
        a: Some(rows(&fx["a"])),
        b: Some(rows(&fx["b"])),
        c: Some(rows(&fx["c"])),
        d: Some(rows(&fx["d"])),
        ..LinearSpec::default()
    })
}

fn named(fx: &Value) -> TransferSpec {
    let f = |k: &str| fx["params"][k].as_f64().unwrap();
    TransferSpec::Silva2020(Silva2020Spec {
        gain: f("gain"),
        a1_beta0: f("a1_beta0"),
        a2: f("a2"),
        a3: f("a3"),
        beta1: f("beta1"),
        beta2: f("beta2"),
    })
}

#[test]
fn the_benchmark_plant_as_tf_and_ss_has_python_controls_frequency_response() {
    let fx = fixture();
    let (re, im) = (floats(&fx["re"]), floats(&fx["im"]));
    for (form, transfer) in [
        ("tf", tf_form(&fx)),
        ("ss", ss_form(&fx)),
        ("named", named(&fx)),
    ] {
        let rig = VirtualRig::new(&base(&fx, transfer)).unwrap();
        for (i, f) in floats(&fx["frequency_hz"]).iter().enumerate() {
            let want = Complex64::new(re[i], im[i]);
            let got = rig.transfer_frequency_response(*f);
            assert!(
                (got - want).norm() < 1e-9 * want.norm(),
                "{form} at {f} Hz: {got} vs {want}"
            );
        }
    }
}

#[test]
fn the_benchmark_plant_as_tf_and_ss_gives_the_named_models_virtual_test() {
    let fx = fixture();
    let n = 4096;
    // A chirp-like command with a step: 1 s, amplitude 5 mm.
    let cmd: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / 4096.0;
            0.005 * (2.0 * std::f64::consts::PI * (2.0 + 10.0 * t) * t).sin()
                + if k > 2000 { 0.002 } else { 0.0 }
        })
        .collect();
    let run = |transfer: TransferSpec| {
        let mut rig = VirtualRig::new(&base(&fx, transfer)).unwrap();
        rig.start().unwrap();
        cmd.iter()
            .map(|&u| {
                let m = rig.step(u).unwrap();
                assert!(m.status.is_ok(), "{:?}", m.status);
                let t = rig.truth().unwrap();
                (t.x_p, t.f_p, t.a_p)
            })
            .collect::<Vec<_>>()
    };
    let want = run(named(&fx));
    let peak_x = want.iter().map(|w| w.0.abs()).fold(0.0, f64::max);
    let peak_f = want.iter().map(|w| w.1.abs()).fold(0.0, f64::max);
    assert!(peak_x > 1e-3 && peak_f > 100.0, "{peak_x} {peak_f}");
    for (form, transfer) in [("tf", tf_form(&fx)), ("ss", ss_form(&fx))] {
        let got = run(transfer);
        let (mut ex, mut ef) = (0.0_f64, 0.0_f64);
        for (g, w) in got.iter().zip(&want) {
            ex = ex.max((g.0 - w.0).abs());
            ef = ef.max((g.1 - w.1).abs());
        }
        assert!(ex < 1e-9 * peak_x, "{form}: x_p differs by {ex} m");
        assert!(ef < 1e-8 * peak_f, "{form}: f_p differs by {ef} N");
    }
}

#[test]
fn parses_from_toml() {
    let text = r#"
sample_time = 0.000244140625
delay = 0.0
interpolation = "hold"
[transfer]
model = "linear"
den = [1.0, 100.0]
num_command = [1e5]
num_displacement = [-1e5]
[specimen]
mass = 10.0
damping = 50.0
stiffness = 1e4
"#;
    let spec = RigSpec::from_toml_str(text).unwrap();
    let rig = VirtualRig::new(&spec).unwrap();
    // At s = 0: G_w/(k − G_x) = 1e3/(1e4 + 1e3).
    let dc = rig.transfer_frequency_response(0.0);
    assert!((dc.re - 1e3 / 1.1e4).abs() < 1e-12, "{dc}");
}

fn refusal(transfer: LinearSpec) -> String {
    let fx = fixture();
    match VirtualRig::new(&base(&fx, TransferSpec::Linear(transfer))) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_descriptions_are_refused_naming_the_key() {
    let tf = |den: Vec<f64>, nw: Vec<f64>, nx: Vec<f64>| LinearSpec {
        den: Some(den),
        num_command: Some(nw),
        num_displacement: Some(nx),
        ..LinearSpec::default()
    };
    let e = refusal(tf(vec![1.0, 3.0], vec![1.0], vec![1.0, 0.0, 0.0]));
    assert!(
        e.contains("rig.transfer.num_displacement") && e.contains("improper"),
        "{e}"
    );
    let e = refusal(tf(vec![1.0, 3.0], vec![1.0, 2.0, 3.0], vec![0.0]));
    assert!(
        e.contains("rig.transfer.num_command") && e.contains("improper"),
        "{e}"
    );
    let e = refusal(tf(vec![0.0, 0.0], vec![1.0], vec![0.0]));
    assert!(e.contains("rig.transfer.den") && e.contains("zero"), "{e}");
    let e = refusal(tf(vec![1.0, f64::NAN], vec![1.0], vec![0.0]));
    assert!(
        e.contains("rig.transfer.den") && e.contains("finite"),
        "{e}"
    );
    let e = refusal(LinearSpec {
        den: Some(vec![1.0, 3.0]),
        num_command: Some(vec![1.0]),
        ..LinearSpec::default()
    });
    assert!(
        e.contains("rig.transfer.num_displacement") && e.contains("missing"),
        "{e}"
    );
    let ss = |a: Vec<Vec<f64>>, b: Vec<Vec<f64>>, c: Vec<Vec<f64>>| LinearSpec {
        a: Some(a),
        b: Some(b),
        c: Some(c),
        ..LinearSpec::default()
    };
    let e = refusal(ss(vec![vec![-1.0]], vec![vec![1.0]], vec![vec![1.0]]));
    assert!(e.contains("rig.transfer.b") && e.contains("1×2"), "{e}");
    let e = refusal(ss(
        vec![vec![-1.0, 0.0], vec![0.0]],
        vec![vec![1.0, 0.0], vec![0.0, 1.0]],
        vec![vec![1.0, 1.0]],
    ));
    assert!(e.contains("rig.transfer.a") && e.contains("2×2"), "{e}");
    let e = refusal(ss(
        vec![vec![-1.0]],
        vec![vec![1.0, f64::INFINITY]],
        vec![vec![1.0]],
    ));
    assert!(e.contains("rig.transfer.b") && e.contains("finite"), "{e}");
    let mut both = tf(vec![1.0, 3.0], vec![1.0], vec![0.0]);
    both.a = Some(vec![vec![-1.0]]);
    assert!(refusal(both).contains("not both"));
    assert!(refusal(LinearSpec::default()).contains("needs the actuator"));
    // Seven actuator states.
    let den = vec![1.0, 7.0, 21.0, 35.0, 35.0, 21.0, 7.0, 1.0];
    let e = refusal(tf(den, vec![1.0], vec![0.0]));
    assert!(e.contains("at most 6 states"), "{e}");
    // A loop with the specimen that runs away by itself: positive displacement feedback
    // stronger than the specimen's spring.
    let e = refusal(tf(vec![1.0, 100.0], vec![1e4], vec![1e9]));
    assert!(e.contains("rig.transfer") && e.contains("unstable"), "{e}");
}

#[test]
fn a_hysteretic_specimen_is_refused() {
    let fx = fixture();
    let mut spec = base(&fx, tf_form(&fx));
    spec.specimen = SpecimenSpec::hysteretic(
        29.13,
        100.0,
        dss_structure::HysteresisSpec::Linear { k: 1.19e6 },
    );
    let e = VirtualRig::new(&spec).unwrap_err().to_string();
    assert!(
        e.contains("rig.specimen.hysteresis") && e.contains("linear"),
        "{e}"
    );
}
