//! The command's D/A converter (`[rig.command_converter]`): saturation and quantisation where
//! the command enters the rig, the count of saturated samples, and an absent table changing
//! nothing.

use dss_rig::{CommandConverterSpec, Rig, RigSpec, RigStatus, VirtualRig};

/// A command that sweeps ±60 mm with a small ripple (not on the converter's grid).
fn commands(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let t = k as f64 * 1e-3;
            0.06 * (2.0 * std::f64::consts::PI * 2.0 * t).sin() + 1.234_567e-6 * (k as f64).cos()
        })
        .collect()
}

/// Steps `spec`'s rig over `u`: measurements (x_p, f_p, status bits) and truths.
fn run(spec: &RigSpec, u: &[f64]) -> (Vec<(f64, f64, u32)>, Vec<dss_rig::RigTruth>, u64) {
    let mut rig = VirtualRig::new(spec).unwrap();
    rig.start().unwrap();
    let mut m = Vec::new();
    let mut t = Vec::new();
    for &uk in u {
        let r = rig.step(uk).unwrap();
        m.push((r.x_p, r.f_p, r.status.0));
        t.push(rig.truth().unwrap());
    }
    (m, t, rig.saturated_commands())
}

/// The converter's output: clip to ±range, then the mid-tread code of step 2·range/2^bits.
fn dac(u: f64, range: f64, bits: u32) -> f64 {
    let d = 2.0 * range / 2f64.powi(bits as i32);
    let half = 2f64.powi(bits as i32 - 1);
    (u.clamp(-range, range) / d)
        .round()
        .clamp(-half, half - 1.0)
        * d
}

#[test]
fn the_rig_behind_a_converter_is_the_rig_fed_the_converted_command() {
    let u = commands(3000);
    let (range, bits) = (0.038, 12);
    let mut with = RigSpec::enokida2016();
    with.command_converter = Some(CommandConverterSpec { range, bits });
    let converted: Vec<f64> = u.iter().map(|&v| dac(v, range, bits)).collect();
    let (m_with, t_with, saturated) = run(&with, &u);
    let (m_plain, t_plain, none) = run(&RigSpec::enokida2016(), &converted);
    assert_eq!(none, 0);
    let expected = u.iter().filter(|v| v.abs() > range).count() as u64;
    assert!(expected > 500, "{expected}");
    assert_eq!(saturated, expected);
    for k in 0..u.len() {
        // The same motion, sensor readings and noise, bit for bit; the flag on the samples
        // whose command was saturated, and only there.
        assert_eq!(m_with[k].0.to_bits(), m_plain[k].0.to_bits(), "x_p at {k}");
        assert_eq!(m_with[k].1.to_bits(), m_plain[k].1.to_bits(), "f_p at {k}");
        let flagged = RigStatus(m_with[k].2).contains(RigStatus::COMMAND_SATURATION);
        assert_eq!(flagged, u[k].abs() > range, "flag at {k}");
        assert_eq!(m_with[k].2 & !RigStatus::COMMAND_SATURATION.0, m_plain[k].2);
        // The truth's u is the command as applied.
        assert_eq!(t_with[k].u, converted[k]);
        assert_eq!(t_with[k].x_p.to_bits(), t_plain[k].x_p.to_bits());
    }
    // Saturation at ±range (the top code is one step below +range), quantisation on the grid.
    let top = t_with.iter().map(|t| t.u).fold(f64::MIN, f64::max);
    let bottom = t_with.iter().map(|t| t.u).fold(f64::MAX, f64::min);
    let d = 2.0 * range / 4096.0;
    assert_eq!(top, 2047.0 * d);
    assert_eq!(bottom, -range);
    for t in &t_with {
        assert_eq!((t.u / d).round() * d, t.u);
    }
    // A restart counts afresh.
    let mut rig = VirtualRig::new(&with).unwrap();
    rig.start().unwrap();
    let m = rig.step(0.05).unwrap();
    assert!(m.status.contains(RigStatus::COMMAND_SATURATION));
    assert_eq!(rig.saturated_commands(), 1);
    rig.start().unwrap();
    assert_eq!(rig.saturated_commands(), 0);
    assert!(
        !rig.step(0.01)
            .unwrap()
            .status
            .contains(RigStatus::COMMAND_SATURATION)
    );
}

#[test]
fn an_absent_table_is_an_ideal_converter_and_changes_nothing() {
    let text = RigSpec::enokida2016().to_toml_string().unwrap();
    assert!(!text.contains("command_converter"), "{text}");
    assert_eq!(
        RigSpec::from_toml_str(&text).unwrap().command_converter,
        None
    );
    // A converter that neither saturates nor quantises these commands (range 1 m, no bits) is
    // the absent one, bit for bit.
    let u = commands(2000);
    let mut wide = RigSpec::enokida2016();
    wide.command_converter = Some(CommandConverterSpec {
        range: 1.0,
        bits: 0,
    });
    let (a, ta, na) = run(&RigSpec::enokida2016(), &u);
    let (b, tb, nb) = run(&wide, &u);
    assert_eq!((na, nb), (0, 0));
    for k in 0..u.len() {
        assert_eq!(a[k].0.to_bits(), b[k].0.to_bits());
        assert_eq!(a[k].1.to_bits(), b[k].1.to_bits());
        assert_eq!(a[k].2, b[k].2);
        assert_eq!(ta[k].u.to_bits(), u[k].to_bits());
        assert_eq!(
            ta[k].u_interpolated.to_bits(),
            tb[k].u_interpolated.to_bits()
        );
    }
}

#[test]
fn the_keys_are_validated_by_name() {
    let base = RigSpec::enokida2016().to_toml_string().unwrap();
    let with =
        |table: &str| RigSpec::from_toml_str(&format!("{base}\n[command_converter]\n{table}\n"));
    let spec = with("range = 0.038\nbits = 18").unwrap();
    assert_eq!(
        spec.command_converter,
        Some(CommandConverterSpec {
            range: 0.038,
            bits: 18
        })
    );
    for (table, key) in [
        ("range = 0.0\nbits = 18", "rig.command_converter.range"),
        ("range = -0.1\nbits = 18", "rig.command_converter.range"),
        ("range = nan\nbits = 18", "rig.command_converter.range"),
        ("range = inf\nbits = 18", "rig.command_converter.range"),
        ("range = 0.038\nbits = 33", "rig.command_converter.bits"),
        ("range = 0.038\nbits = 1", "rig.command_converter.bits"),
    ] {
        let e = with(table).unwrap_err().to_string();
        assert!(e.contains(key), "{table}: {e}");
    }
    // Both keys are required, unknown ones refused.
    assert!(
        with("range = 0.038")
            .unwrap_err()
            .to_string()
            .contains("bits")
    );
    assert!(
        with("range = 0.038\nbits = 18\nbitz = 3")
            .unwrap_err()
            .to_string()
            .contains("bitz")
    );
    with("range = 0.038\nbits = 0").unwrap();
    with("range = 0.038\nbits = 32").unwrap();
}
