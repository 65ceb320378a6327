//! The displacement form of the general linear transfer system (`model = "linear"`, `output =
//! "displacement"`): known answers and refusals.
//!
//! * A first-order actuator with a lagged compliance, `x = a/(s+a)·(w − ω_c/(s+ω_c)·f_p/k_c)`,
//!   loaded by the specimen `f_p = Z(s) x`, `Z = m s² + c s + k`, has the closed loop
//!   `x/w = a (s + ω_c) / ((s + a)(s + ω_c) + (a ω_c/k_c) Z(s))` (derived by hand): the rig's
//!   frequency response equals it, as transfer functions and as a state space, and its sampled
//!   response to a held command equals the superposition of the closed form's step responses
//!   (partial fractions at the two poles).
//! * One physical rig (servo-valve, oil column, piston of mass m_a, the specimen) written three
//!   ways gives one virtual test: the displacement form (actuator with the piston, the specimen's
//!   force fed back; tf and ss), the force form (actuator without the piston, whose mass and seal
//!   friction join the specimen's: F = A p) and the named `servo-hydraulic` model.
//! * Improper loops, wrong sizes, keys of the other form and unstable loops are refused naming the
//!   key.

use dss_rig::{
    Interpolation, LinearOutput, LinearSpec, Rig, RigSpec, ServoHydraulicSpec, SpecimenSpec,
    TransferSpec, VirtualRig,
};
use num_complex::Complex64;

const A: f64 = 75.0; // 1/s
const WC: f64 = 200.0; // 1/s
const KC: f64 = 5e6; // N/m
const M: f64 = 114.3;
const C: f64 = 354.6;
const K: f64 = 158.4e3;

fn lagged_tf() -> LinearSpec {
    LinearSpec {
        output: LinearOutput::Displacement,
        den: Some(vec![1.0, A + WC, A * WC]),
        num_command: Some(vec![A, A * WC]),
        num_force: Some(vec![-A * WC / KC]),
        ..LinearSpec::default()
    }
}

/// States [x, f_c]: ẋ = a(w − f_c/k_c − x), ḟ_c = ω_c (f_p − f_c).
fn lagged_ss() -> LinearSpec {
    LinearSpec {
        output: LinearOutput::Displacement,
        a: Some(vec![vec![-A, -A / KC], vec![0.0, -WC]]),
        b: Some(vec![vec![A, 0.0], vec![0.0, WC]]),
        c: Some(vec![vec![1.0, 0.0]]),
        ..LinearSpec::default()
    }
}

/// The closed loop N(s)/D(s): numerator and denominator coefficients (descending).
fn closed_form() -> ([f64; 2], [f64; 3]) {
    let g = A * WC / KC;
    ([A, A * WC], [1.0 + g * M, A + WC + g * C, A * WC + g * K])
}

fn rig_spec(transfer: LinearSpec, interpolation: Interpolation, substeps: usize) -> RigSpec {
    let mut spec = RigSpec::enokida2016().with_ideal_sensors();
    spec.delay = 0.0;
    spec.interpolation = interpolation;
    spec.substeps = substeps;
    spec.transfer = TransferSpec::Linear(transfer);
    spec.specimen = SpecimenSpec::linear(M, C, K);
    spec
}

#[test]
fn the_lagged_compliance_has_the_hand_derived_closed_loop() {
    let (num, den) = closed_form();
    for (form, transfer) in [("tf", lagged_tf()), ("ss", lagged_ss())] {
        let rig = VirtualRig::new(&rig_spec(transfer, Interpolation::Hold, 1)).unwrap();
        for f in [0.0, 0.3, 2.0, 5.9, 20.0, 100.0, 400.0] {
            let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
            let want = (num[0] * s + num[1]) / ((den[0] * s + den[1]) * s + den[2]);
            let got = rig.transfer_frequency_response(f);
            assert!(
                (got - want).norm() < 1e-12 * want.norm(),
                "{form} at {f} Hz: {got} vs {want}"
            );
        }
    }
}

/// Step response of N/D (two simple poles) and its first two derivatives at t > 0.
fn step(t: f64) -> [f64; 3] {
    let (num, den) = closed_form();
    let disc = Complex64::new(den[1] * den[1] - 4.0 * den[0] * den[2], 0.0).sqrt();
    let poles = [
        (-den[1] + disc) / (2.0 * den[0]),
        (-den[1] - disc) / (2.0 * den[0]),
    ];
    let mut y = [
        Complex64::new(num[1] / den[2], 0.0),
        Complex64::default(),
        Complex64::default(),
    ];
    for p in poles {
        // Residue of N/D at p: N(p)/D'(p).
        let r = (num[0] * p + num[1]) / (2.0 * den[0] * p + den[1]);
        let e = (p * t).exp();
        y[0] += r / p * e;
        y[1] += r * e;
        y[2] += r * p * e;
    }
    y.map(|v| v.re)
}

#[test]
fn a_held_command_gives_the_superposed_closed_form_step_responses() {
    let n = 600;
    let t = 1e-3;
    let cmd: Vec<f64> = (0..n)
        .map(|k| {
            let x = k as f64 * t;
            0.004 * (2.0 * std::f64::consts::PI * 3.0 * x).sin()
                + 0.002 * (2.0 * std::f64::consts::PI * 17.0 * x).cos()
                + if k >= 250 { 0.003 } else { 0.0 }
        })
        .collect();
    // x(t_{j+1}) = Σ_{i ≤ j} (u_i − u_{i−1}) s((j + 1 − i) T), and f_p from the same sum.
    let mut want = vec![];
    for j in 0..n {
        let mut acc = [0.0; 3];
        for i in 0..=j {
            let du = cmd[i] - if i > 0 { cmd[i - 1] } else { 0.0 };
            let s = step((j + 1 - i) as f64 * t);
            for q in 0..3 {
                acc[q] += du * s[q];
            }
        }
        want.push((acc[0], M * acc[2] + C * acc[1] + K * acc[0]));
    }
    let peak_x = want.iter().map(|w| w.0.abs()).fold(0.0, f64::max);
    let peak_f = want.iter().map(|w| w.1.abs()).fold(0.0, f64::max);
    assert!(peak_x > 1e-3 && peak_f > 100.0, "{peak_x} {peak_f}");
    for (form, transfer, substeps) in [("tf", lagged_tf(), 1), ("ss", lagged_ss(), 7)] {
        let mut rig = VirtualRig::new(&rig_spec(transfer, Interpolation::Hold, substeps)).unwrap();
        rig.start().unwrap();
        let (mut ex, mut ef) = (0.0_f64, 0.0_f64);
        for (u, w) in cmd.iter().zip(&want) {
            let m = rig.step(*u).unwrap();
            assert!(m.status.is_ok(), "{:?}", m.status);
            let truth = rig.truth().unwrap();
            ex = ex.max((truth.x_p - w.0).abs());
            ef = ef.max((truth.f_p - w.1).abs());
            // The load cell reads the specimen's force of the motion.
            let f = M * truth.a_p + C * truth.v_p + K * truth.x_p;
            assert!(
                (truth.f_p - f).abs() < 1e-9 * peak_f,
                "{form}: {} vs {f}",
                truth.f_p
            );
        }
        eprintln!("{form}: max |Δx| {ex:e} m of {peak_x:e}, max |Δf_p| {ef:e} N of {peak_f:e}");
        assert!(ex < 1e-12 * peak_x, "{form}: x_p differs by {ex} m");
        assert!(ef < 1e-12 * peak_f, "{form}: f_p differs by {ef} N");
    }
}

/// Ramp response `R(t) = ∫₀ᵗ s` of N/D with the step response and its rate: `[R, s, ṡ]`, zero for
/// `t ≤ 0` (the left limit at the knots).
fn ramp(t: f64) -> [f64; 3] {
    if t <= 0.0 {
        return [0.0; 3];
    }
    let (num, den) = closed_form();
    let disc = Complex64::new(den[1] * den[1] - 4.0 * den[0] * den[2], 0.0).sqrt();
    let g0 = num[1] / den[2];
    let mut y = [
        Complex64::new(g0 * t, 0.0),
        Complex64::new(g0, 0.0),
        Complex64::default(),
    ];
    for p in [
        (-den[1] + disc) / (2.0 * den[0]),
        (-den[1] - disc) / (2.0 * den[0]),
    ] {
        let r = (num[0] * p + num[1]) / (2.0 * den[0] * p + den[1]);
        let e = (p * t).exp();
        y[0] += r / (p * p) * (e - 1.0);
        y[1] += r / p * e;
        y[2] += r * e;
    }
    y.map(|v| v.re)
}

/// With `interpolation = "linear"` and τ = T/2 (the interpolator's own delay) the rig is driven by
/// the piecewise-linear `w(t) = Σ_i Δu_i ramp((t − t_i)/T)`: a command with a rate, which `x/w` of
/// relative degree 1 passes to the state (the loop's `ẇ` term). The exact solution is the
/// superposition of the closed form's ramp responses.
#[test]
fn a_linearly_interpolated_command_gives_the_superposed_closed_form_ramp_responses() {
    let n = 500;
    let t = 1e-3;
    let cmd: Vec<f64> = (0..n)
        .map(|k| {
            let x = k as f64 * t;
            0.004 * (2.0 * std::f64::consts::PI * 4.0 * x).sin()
                + if k >= 200 { 0.002 } else { 0.0 }
        })
        .collect();
    let mut want = vec![];
    for j in 0..n {
        let mut acc = [0.0; 3];
        for i in 0..=j {
            let du = cmd[i] - if i > 0 { cmd[i - 1] } else { 0.0 };
            // Whole samples: the knot at t_{j+1} is exactly 0 (its left limit), not round-off.
            let (r0, r1) = (ramp((j + 1 - i) as f64 * t), ramp((j - i) as f64 * t));
            for q in 0..3 {
                acc[q] += du * (r0[q] - r1[q]) / t;
            }
        }
        want.push((acc[0], M * acc[2] + C * acc[1] + K * acc[0]));
    }
    let peak_x = want.iter().map(|w| w.0.abs()).fold(0.0, f64::max);
    let peak_f = want.iter().map(|w| w.1.abs()).fold(0.0, f64::max);
    for (form, transfer) in [("tf", lagged_tf()), ("ss", lagged_ss())] {
        let mut spec = rig_spec(transfer, Interpolation::Linear, 4);
        spec.delay = 0.5 * t;
        let mut rig = VirtualRig::new(&spec).unwrap();
        rig.start().unwrap();
        let (mut ex, mut ef) = (0.0_f64, 0.0_f64);
        for (u, w) in cmd.iter().zip(&want) {
            rig.step(*u).unwrap();
            let truth = rig.truth().unwrap();
            ex = ex.max((truth.x_p - w.0).abs());
            ef = ef.max((truth.f_p - w.1).abs());
        }
        eprintln!("{form}: max |Δx| {ex:e} m of {peak_x:e}, max |Δf_p| {ef:e} N of {peak_f:e}");
        assert!(ex < 1e-12 * peak_x, "{form}: x_p differs by {ex} m");
        assert!(ef < 1e-12 * peak_f, "{form}: f_p differs by {ef} N");
    }
}

// ---- one physical rig, three descriptions -------------------------------------------------

/// Polynomial product (descending coefficients).
fn mul(p: &[f64], q: &[f64]) -> Vec<f64> {
    let mut r = vec![0.0; p.len() + q.len() - 1];
    for (i, a) in p.iter().enumerate() {
        for (j, b) in q.iter().enumerate() {
            r[i + j] += a * b;
        }
    }
    r
}

/// Polynomial sum (descending coefficients, aligned at the constant term).
fn add(p: &[f64], q: &[f64]) -> Vec<f64> {
    let n = p.len().max(q.len());
    let at = |v: &[f64], i: usize| {
        if i + v.len() >= n {
            v[i + v.len() - n]
        } else {
            0.0
        }
    };
    (0..n).map(|i| at(p, i) + at(q, i)).collect()
}

struct Physical {
    s: ServoHydraulicSpec,
}

impl Physical {
    fn symbols(&self) -> (f64, f64, f64, f64, f64, f64, f64, f64, f64) {
        let s = &self.s;
        let w = s.valve.omega();
        (
            w,
            2.0 * s.valve.damping * w,
            s.gain,
            s.flow_gain,
            s.leakage,
            s.piston_area,
            4.0 * s.bulk_modulus / s.oil_volume,
            s.piston_mass,
            s.piston_damping,
        )
    }

    /// Valve + oil column + piston: x from [w, f_p].
    fn displacement_tf(&self) -> LinearSpec {
        let (w, dw, kp, kq, kce, area, ch, ma, ca) = self.symbols();
        let sv = [1.0, dw, w * w];
        let l = [1.0, ch * kce];
        let g = area * ch * kq * kp * w * w;
        // D = (m_a s² + c_a s) L S_v + A² c_h s S_v + g,  N_w = g,  N_f = −L S_v.
        let den = add(
            &add(
                &mul(&mul(&[ma, ca, 0.0], &l), &sv),
                &mul(&[area * area * ch, 0.0], &sv),
            ),
            &[g],
        );
        LinearSpec {
            output: LinearOutput::Displacement,
            den: Some(den),
            num_command: Some(vec![g]),
            num_force: Some(mul(&l, &sv).iter().map(|v| -v).collect()),
            ..LinearSpec::default()
        }
    }

    /// The same in its physical states [x_v, ẋ_v, p, x, ẋ].
    fn displacement_ss(&self) -> LinearSpec {
        let (w, dw, kp, kq, kce, area, ch, ma, ca) = self.symbols();
        LinearSpec {
            output: LinearOutput::Displacement,
            a: Some(vec![
                vec![0.0, 1.0, 0.0, 0.0, 0.0],
                vec![-w * w, -dw, 0.0, -w * w * kp, 0.0],
                vec![ch * kq, 0.0, -ch * kce, 0.0, -ch * area],
                vec![0.0, 0.0, 0.0, 0.0, 1.0],
                vec![0.0, 0.0, area / ma, 0.0, -ca / ma],
            ]),
            b: Some(vec![
                vec![0.0, 0.0],
                vec![w * w * kp, 0.0],
                vec![0.0, 0.0],
                vec![0.0, 0.0],
                vec![0.0, -1.0 / ma],
            ]),
            c: Some(vec![vec![0.0, 0.0, 0.0, 1.0, 0.0]]),
            d: Some(vec![vec![0.0, 0.0]]),
            ..LinearSpec::default()
        }
    }

    /// Valve + oil column: F = A p from [w, x_p] (the piston joins the specimen).
    fn force_tf(&self) -> LinearSpec {
        let (w, dw, kp, kq, kce, area, ch, _, _) = self.symbols();
        let sv = [1.0, dw, w * w];
        let g = area * ch * kq * kp * w * w;
        // F L S_v = g (w − x) − A² c_h s S_v x.
        let nx = add(&mul(&[area * area * ch, 0.0], &sv), &[g]);
        LinearSpec {
            den: Some(mul(&[1.0, ch * kce], &sv)),
            num_command: Some(vec![g]),
            num_displacement: Some(nx.iter().map(|v| -v).collect()),
            ..LinearSpec::default()
        }
    }
}

#[test]
fn one_physical_rig_in_displacement_force_and_named_form_gives_one_test() {
    let phys = Physical {
        s: ServoHydraulicSpec {
            piston_damping: 150.0,
            ..ServoHydraulicSpec::enokida2016()
        },
    };
    let (ma, ca) = (phys.s.piston_mass, phys.s.piston_damping);
    let base = RigSpec::enokida2016().with_ideal_sensors();
    let with = |transfer: TransferSpec, mass: f64, damping: f64| RigSpec {
        transfer,
        specimen: SpecimenSpec::linear(mass, damping, K),
        ..base.clone()
    };
    let cases = [
        (
            "displacement tf",
            with(TransferSpec::Linear(phys.displacement_tf()), M, C),
            false,
        ),
        (
            "displacement ss",
            with(TransferSpec::Linear(phys.displacement_ss()), M, C),
            false,
        ),
        (
            "force tf",
            with(TransferSpec::Linear(phys.force_tf()), M + ma, C + ca),
            true,
        ),
    ];
    let named = with(TransferSpec::ServoHydraulic(phys.s.clone()), M, C);
    let n = 3000;
    let cmd: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * 1e-3;
            0.003 * (2.0 * std::f64::consts::PI * (1.0 + 6.0 * t) * t).sin()
        })
        .collect();
    let run = |spec: &RigSpec| {
        let mut rig = VirtualRig::new(spec).unwrap();
        rig.start().unwrap();
        cmd.iter()
            .map(|&u| {
                let m = rig.step(u).unwrap();
                assert!(m.status.is_ok(), "{:?}", m.status);
                rig.truth().unwrap()
            })
            .collect::<Vec<_>>()
    };
    let want = run(&named);
    let peak_x = want.iter().map(|w| w.x_p.abs()).fold(0.0, f64::max);
    let peak_f = want.iter().map(|w| w.f_p.abs()).fold(0.0, f64::max);
    assert!(peak_x > 1e-3 && peak_f > 100.0, "{peak_x} {peak_f}");
    let named_rig = VirtualRig::new(&named).unwrap();
    for (form, spec, force_form) in &cases {
        let rig = VirtualRig::new(spec).unwrap();
        for f in [0.5, 5.9, 30.0, 150.0] {
            let (got, want) = (
                rig.transfer_frequency_response(f),
                named_rig.transfer_frequency_response(f),
            );
            assert!(
                (got - want).norm() < 1e-9 * want.norm(),
                "{form} at {f} Hz: {got} vs {want}"
            );
        }
        let got = run(spec);
        let (mut ex, mut ef) = (0.0_f64, 0.0_f64);
        for (g, w) in got.iter().zip(&want) {
            ex = ex.max((g.x_p - w.x_p).abs());
            // The force form's load cell sits behind the piston: it reads A p, the piston's
            // inertia and seal friction included.
            let f = if *force_form {
                g.f_p - ma * g.a_p - ca * g.v_p
            } else {
                g.f_p
            };
            ef = ef.max((f - w.f_p).abs());
        }
        eprintln!("{form}: max |Δx_p| {ex:e} m of {peak_x:e}, max |Δf_p| {ef:e} N of {peak_f:e}");
        assert!(ex < 1e-12 * peak_x, "{form}: x_p differs by {ex} m");
        assert!(ef < 1e-12 * peak_f, "{form}: f_p differs by {ef} N");
    }
}

/// A state space in physical coordinates keeps them: x and ẋ are the states the end stops clamp,
/// so a test that runs into the stops is the named model's to round-off.
#[test]
fn the_end_stops_clamp_the_physical_states_of_a_state_space() {
    let phys = Physical {
        s: ServoHydraulicSpec::enokida2016(),
    };
    let mut base = RigSpec::enokida2016().with_ideal_sensors();
    base.limits.stroke = 0.002;
    base.sensors.allow_clipping = true;
    let named = RigSpec {
        transfer: TransferSpec::ServoHydraulic(phys.s.clone()),
        ..base.clone()
    };
    let linear = RigSpec {
        transfer: TransferSpec::Linear(phys.displacement_ss()),
        ..base
    };
    let (mut a, mut b) = (
        VirtualRig::new(&named).unwrap(),
        VirtualRig::new(&linear).unwrap(),
    );
    a.start().unwrap();
    b.start().unwrap();
    let (mut pinned, mut ex, mut ef) = (0, 0.0_f64, 0.0_f64);
    for k in 0..1500 {
        let u = 0.004 * (2.0 * std::f64::consts::PI * 2.0 * k as f64 * 1e-3).sin();
        let (ma, mb) = (a.step(u).unwrap(), b.step(u).unwrap());
        use dss_rig::RigStatus;
        assert_eq!(
            ma.status.contains(RigStatus::STROKE_LIMIT),
            mb.status.contains(RigStatus::STROKE_LIMIT),
            "sample {k}"
        );
        pinned += usize::from(mb.status.contains(RigStatus::STROKE_LIMIT));
        let (ta, tb) = (a.truth().unwrap(), b.truth().unwrap());
        ex = ex.max((ta.x_p - tb.x_p).abs());
        ef = ef.max((ta.f_p - tb.f_p).abs());
    }
    eprintln!("{pinned} samples at the stops; max |Δx_p| {ex:e} m, max |Δf_p| {ef:e} N");
    assert!(pinned > 100, "{pinned}");
    assert!(ex < 1e-12 * 0.002 && ef < 1e-9, "{ex} {ef}");
}

#[test]
fn parses_from_toml_and_round_trips() {
    let text = r#"
sample_time = 0.001
delay = 0.0
interpolation = "hold"
[transfer]
model = "linear"
output = "displacement"
den = [1.0, 275.0, 15000.0]
num_command = [75.0, 15000.0]
num_force = [-3.0e-3]
[specimen]
mass = 114.3
damping = 354.6
stiffness = 158.4e3
"#;
    let spec = RigSpec::from_toml_str(text).unwrap();
    assert_eq!(spec.transfer, TransferSpec::Linear(lagged_tf()));
    let back = RigSpec::from_toml_str(&spec.to_toml_string().unwrap()).unwrap();
    assert_eq!(back, spec);
    // At s = 0: x/w = a ω_c / (a ω_c + (a ω_c/k_c) k) = 1/(1 + k/k_c).
    let dc = VirtualRig::new(&spec)
        .unwrap()
        .transfer_frequency_response(0.0);
    assert!((dc.re - 1.0 / (1.0 + K / KC)).abs() < 1e-14, "{dc}");
    // The force form is still the default, and is written without `output`.
    let force = text
        .replace("output = \"displacement\"\n", "")
        .replace("num_force = [-3.0e-3]", "num_displacement = [0.0]");
    let spec = RigSpec::from_toml_str(&force).unwrap();
    let TransferSpec::Linear(l) = &spec.transfer else {
        panic!("linear")
    };
    assert_eq!(l.output, LinearOutput::Force);
    assert!(!spec.to_toml_string().unwrap().contains("output"));
}

fn refusal(transfer: LinearSpec) -> String {
    match VirtualRig::new(&rig_spec(transfer, Interpolation::Hold, 1)) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_displacement_descriptions_are_refused_naming_the_key() {
    let tf = |den: Vec<f64>, nw: Vec<f64>, nf: Vec<f64>| LinearSpec {
        output: LinearOutput::Displacement,
        den: Some(den),
        num_command: Some(nw),
        num_force: Some(nf),
        ..LinearSpec::default()
    };
    // A force path of relative degree 1 (a compliance that moves ẋ directly).
    let e = refusal(tf(vec![1.0, 3.0, 2.0], vec![1.0], vec![1e-6, 0.0]));
    assert!(
        e.contains("rig.transfer.num_force") && e.contains("improper") && e.contains("<= 0"),
        "{e}"
    );
    // A static compliance (relative degree 0).
    let e = refusal(tf(vec![1.0, 3.0], vec![3.0], vec![-1e-6]));
    assert!(
        e.contains("rig.transfer.num_force") && e.contains("relative degree"),
        "{e}"
    );
    // The displacement follows the command without lag.
    let e = refusal(tf(vec![1.0, 3.0], vec![1.0, 3.0], vec![0.0]));
    assert!(
        e.contains("rig.transfer.num_command") && e.contains("strictly proper"),
        "{e}"
    );
    // The force path's leading coefficient cancels the specimen's mass: d₀ − m_p n_f0 = 0.
    let e = refusal(tf(vec![1.0, 30.0, 200.0], vec![200.0], vec![1.0 / M]));
    assert!(
        e.contains("rig.transfer.num_force") && e.contains("improper") && e.contains("m_p"),
        "{e}"
    );
    // The wrong form's feedback key.
    let mut wrong = lagged_tf();
    wrong.num_displacement = Some(vec![0.0]);
    let e = refusal(wrong);
    assert!(
        e.contains("rig.transfer.num_displacement") && e.contains("output = \"force\""),
        "{e}"
    );
    let mut missing = lagged_tf();
    missing.num_force = None;
    let e = refusal(missing);
    assert!(
        e.contains("rig.transfer.num_force") && e.contains("missing"),
        "{e}"
    );
    // Positive force feedback stronger than the actuator: the loop runs away.
    let e = refusal(tf(vec![1.0, 10.0, 100.0], vec![100.0], vec![0.01]));
    assert!(e.contains("rig.transfer") && e.contains("unstable"), "{e}");
    // State space: sizes, direct terms, a force path of relative degree 1.
    let ss = |a: Vec<Vec<f64>>, b: Vec<Vec<f64>>, c: Vec<Vec<f64>>, d: Option<Vec<Vec<f64>>>| {
        LinearSpec {
            output: LinearOutput::Displacement,
            a: Some(a),
            b: Some(b),
            c: Some(c),
            d,
            ..LinearSpec::default()
        }
    };
    let e = refusal(ss(vec![vec![-1.0]], vec![vec![1.0]], vec![vec![1.0]], None));
    assert!(
        e.contains("rig.transfer.b") && e.contains("1×2") && e.contains("f_p"),
        "{e}"
    );
    let e = refusal(ss(
        vec![vec![-1.0]],
        vec![vec![1.0, 0.0]],
        vec![vec![1.0]],
        Some(vec![vec![0.5, 0.0]]),
    ));
    assert!(
        e.contains("rig.transfer.d") && e.contains("strictly proper"),
        "{e}"
    );
    let e = refusal(ss(
        vec![vec![-1.0]],
        vec![vec![1.0, 0.0]],
        vec![vec![1.0]],
        Some(vec![vec![0.0, -1e-7]]),
    ));
    assert!(
        e.contains("rig.transfer.d") && e.contains("relative degree"),
        "{e}"
    );
    let e = refusal(ss(
        vec![vec![-1.0]],
        vec![vec![1.0, -1e-7]],
        vec![vec![1.0]],
        None,
    ));
    assert!(
        e.contains("rig.transfer.b") && e.contains("relative degree"),
        "{e}"
    );
    let e = refusal(ss(
        vec![vec![-1.0, 0.0], vec![0.0, -2.0]],
        vec![vec![1.0, 0.0], vec![0.0, 1.0]],
        vec![vec![0.0, 0.0]],
        None,
    ));
    assert!(e.contains("rig.transfer.c") && e.contains("zero"), "{e}");
    // A piston of mass −m_p: 1 − m_p·c·a·b_f = 0.
    let e = refusal(ss(
        vec![vec![0.0, 1.0], vec![0.0, -1.0]],
        vec![vec![0.0, 0.0], vec![1.0, 1.0 / M]],
        vec![vec![1.0, 0.0]],
        None,
    ));
    assert!(
        e.contains("rig.transfer.b") && e.contains("improper"),
        "{e}"
    );
    // Nine states.
    let mut den = vec![1.0];
    for _ in 0..9 {
        den = mul(&den, &[1.0, 10.0]);
    }
    let e = refusal(tf(den, vec![1.0], vec![0.0]));
    assert!(e.contains("at most 8 states"), "{e}");
}

#[test]
fn a_force_form_refuses_the_displacement_forms_key() {
    let spec = LinearSpec {
        den: Some(vec![1.0, 100.0]),
        num_command: Some(vec![1e5]),
        num_force: Some(vec![0.0]),
        ..LinearSpec::default()
    };
    let e = refusal(spec);
    assert!(
        e.contains("rig.transfer.num_force") && e.contains("output = \"displacement\""),
        "{e}"
    );
}
