use super::*;

fn examples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn example() -> String {
    std::fs::read_to_string(examples_dir().join("enokida2016.toml")).unwrap()
}

fn parse(text: &str, overrides: &[&str]) -> Result<TestConfig, ConfigError> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    TestConfig::from_toml(text, "test.toml", Path::new("."), &o)
}

#[test]
fn both_examples_load() {
    for name in ["enokida2016.toml", "enokida2016-poor.toml"] {
        let cfg = TestConfig::load(&examples_dir().join(name), &[]).unwrap();
        assert_eq!(cfg.sample_time, 1e-3);
        assert_eq!(cfg.rig.sample_time, 1e-3, "inherited");
        assert_eq!(cfg.controller.scheme, Scheme::Nlsc);
        assert_eq!(
            cfg.numerical.as_shear_building().unwrap().masses,
            vec![9885.0, 10000.0]
        );
    }
    let poor = TestConfig::load(&examples_dir().join("enokida2016-poor.toml"), &[]).unwrap();
    assert_eq!(
        poor.design.physical,
        PhysicalModel::Sdof {
            mass: 114.3,
            damping: 3640.0,
            stiffness: 1600e3
        }
    );
}

#[test]
fn unknown_keys_are_rejected_with_their_line() {
    let text = example().replace("beta = 100.0", "beta = 100.0\nbetta = 3.0");
    let err = parse(&text, &[]).unwrap_err().to_string();
    assert!(err.contains("test.toml"), "{err}");
    assert!(err.contains("betta"), "{err}");
    assert!(err.contains("line"), "{err}");
}

#[test]
fn non_physical_values_name_the_key() {
    let text = example().replace("sample_time = 0.001 ", "sample_time = 0.0 ");
    let err = parse(&text, &[]).unwrap_err().to_string();
    assert!(err.contains("sample_time"), "{err}");
    let err = parse(&example(), &["numerical.masses=[-1.0, 10000.0]"])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("numerical") && err.contains("masses[0]"),
        "{err}"
    );
    let err = parse(&example(), &["controller.beta=-5"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("controller.beta"), "{err}");
    let err = parse(&example(), &["design.transfer.a=0"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("design.transfer"), "{err}");
}

#[test]
fn missing_sections_are_reported() {
    let text = "sample_time = 0.001\n";
    let err = parse(text, &[]).unwrap_err().to_string();
    assert!(err.contains("missing field"), "{err}");
}

#[test]
fn overrides_set_any_value_by_path() {
    let cfg = parse(
        &example(),
        &[
            "controller.scheme=lsc",
            "controller.beta=80",
            "rig.delay=0.004",
            "design.physical.stiffness=1.6e6",
            "title=\"swept\"",
            "controller.hs.order=3",
        ],
    )
    .unwrap();
    assert_eq!(cfg.controller.scheme, Scheme::Lsc);
    assert_eq!(cfg.controller.beta, 80.0);
    assert_eq!(cfg.rig.delay, 0.004);
    assert_eq!(cfg.title.as_deref(), Some("swept"));
    assert_eq!(cfg.controller.hs.order, 3);
    match cfg.design.physical {
        PhysicalModel::Sdof { stiffness, .. } => assert_eq!(stiffness, 1.6e6),
        ref other => panic!("{other:?}"),
    }
    let err = parse(&example(), &["controller"]).unwrap_err().to_string();
    assert!(err.contains("key.path=value"), "{err}");
    let err = parse(&example(), &["sample_time.x=1"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("not a table"), "{err}");
}

#[test]
fn bare_strings_are_accepted_in_overrides() {
    let cfg = parse(&example(), &["controller.nlsc_form=block"]).unwrap();
    assert_eq!(cfg.controller.nlsc_form, NlscForm::Block);
}

#[test]
fn a_rig_sample_time_that_disagrees_is_an_error() {
    let err = parse(&example(), &["rig.sample_time=0.002"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("rig.sample_time"), "{err}");
}

#[test]
fn physical_and_transfer_models_accept_transfer_functions() {
    let cfg = parse(
        &example(),
        &[
            "design.physical={ num = [114.3, 364.0, 160e3], den = [1.0] }",
            "design.transfer={ num = [75.0], den = [1.0, 75.0] }",
        ],
    )
    .unwrap();
    assert!(matches!(cfg.design.physical, PhysicalModel::Tf { .. }));
    assert!(matches!(cfg.design.transfer, TransferModel::Tf { .. }));
    let err = parse(&example(), &["design.physical={ mass = 1.0, a = 3.0 }"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("expected either"), "{err}");
}

#[test]
fn every_example_loads_and_designs() {
    let mut n = 0;
    for entry in std::fs::read_dir(examples_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let cfg =
            TestConfig::load(&path, &[]).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // HS needs no design; an FE-size example (examples/fe-frame.toml, 72 DOF) is designed
        // from a reduced interface model (design::reduction).
        if cfg.controller.scheme != crate::config::Scheme::Hs {
            crate::simulation::design(&cfg).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        }
        n += 1;
    }
    assert!(n >= 3, "examples found: {n}");
}

#[test]
fn errors_keep_the_files_line_numbers() {
    // The rig inherits sample_time, the text is parsed as it is: the line of the bad key is the
    // file's own.
    let text = example().replace("delay = 0.006 ", "delay = \"six\" ");
    let line = text
        .lines()
        .position(|l| l.contains("delay = \"six\""))
        .unwrap()
        + 1;
    let err = parse(&text, &[]).unwrap_err().to_string();
    assert!(err.contains(&format!("line {line}")), "line {line}: {err}");
}

#[test]
fn real_time_tables_are_accepted_and_kept() {
    let text = format!(
        "{}\n[safety]\nstroke = 0.1\n[realtime]\npriority = 50\n",
        example()
    );
    let cfg = parse(&text, &[]).unwrap();
    assert_eq!(cfg.safety.unwrap()["stroke"].as_float(), Some(0.1));
    assert!(cfg.realtime.is_some() && cfg.faults.is_none());
}

/// Every numeric key refuses NaN, infinities, the wrong sign and values out of range, naming
/// itself (and the `--set` it came from).
#[test]
fn every_numeric_key_is_checked_and_named() {
    let cases: &[(&str, &str)] = &[
        ("sample_time=nan", "sample_time"),
        ("sample_time=-0.001", "sample_time"),
        ("sample_time=0.5", "sample_time"),
        ("duration=nan", "duration"),
        ("duration=-1", "duration"),
        ("duration=inf", "duration"),
        ("duration=1e9", "duration"),
        ("duration=0.001", "duration"),
        ("limits.max_error=nan", "limits.max_error"),
        ("limits.max_error=0", "limits.max_error"),
        ("limits.max_displacement=-1", "limits.max_displacement"),
        ("limits.max_relative_error=nan", "limits.max_relative_error"),
        (
            "limits.max_relative_error=-0.5",
            "limits.max_relative_error",
        ),
        ("limits.max_relative_error=inf", "limits.max_relative_error"),
        ("limits.window=-1", "limits.window"),
        ("limits.window=nan", "limits.window"),
        ("limits.window=0.0001", "limits.window"),
        ("limits.error_floor=-1e-3", "limits.error_floor"),
        ("limits.error_floor=nan", "limits.error_floor"),
        ("limits.max_growth_rate=nan", "limits.max_growth_rate"),
        ("limits.max_growth_rate=-0.1", "limits.max_growth_rate"),
        ("controller.beta=nan", "controller.beta"),
        ("controller.beta=0", "controller.beta"),
        ("controller.b=-1", "controller.b"),
        ("controller.b=inf", "controller.b"),
        (
            "controller.properness_corner=0",
            "controller.properness_corner",
        ),
        ("controller.hs.order=7", "controller.hs.order"),
        ("controller.hs.horizon=-0.006", "controller.hs.horizon"),
        (
            "controller.hs.inverse_actuator=nan",
            "controller.hs.inverse_actuator",
        ),
        ("rig.delay=nan", "rig.delay"),
        ("rig.delay=11", "rig.delay"),
        ("rig.substeps=0", "rig.substeps"),
        ("rig.transfer.a=nan", "rig.transfer.a"),
        ("rig.transfer.a=-75", "rig.transfer.a"),
        ("rig.specimen.mass=-1", "rig.specimen.mass"),
        ("rig.specimen.damping=nan", "rig.specimen.damping"),
        ("rig.specimen.stiffness=-inf", "rig.specimen.stiffness"),
        ("rig.limits.stroke=0", "rig.limits.stroke"),
        ("rig.limits.force=nan", "rig.limits.force"),
        (
            "rig.sensors={ lvdt = { range = 0.12, bits = 16, noise_std = -1.0, offset = 0.0 }, load_cell = { range = 25e3, bits = 16, noise_std = 2.5, offset = 0.0 } }",
            "rig.sensors.lvdt.noise_std",
        ),
        ("numerical.masses.0=nan", "numerical.masses[0]"),
        ("numerical.masses[1]=-1", "numerical.masses[1]"),
        (
            "numerical.storeys.0.damping=-1",
            "numerical.storeys[0].damping",
        ),
        (
            "numerical.storeys.0.hysteresis.k0=nan",
            "numerical.storeys[0].hysteresis.k0",
        ),
        (
            "numerical.storeys[0].hysteresis.d2=0.01",
            "numerical.storeys[0].hysteresis.d2",
        ),
        (
            "numerical.interface_ground_mass=-1",
            "numerical.interface_ground_mass",
        ),
        ("numerical.interface_dof=2", "numerical.interface_dof"),
        ("design.numerical.masses.0=0", "design.numerical.masses[0]"),
        ("design.physical.mass=nan", "design.physical.mass"),
        ("design.physical.stiffness=-1", "design.physical.stiffness"),
        ("design.physical.mass=0", "design.physical.mass"),
        ("design.physical.damping=0", "design.physical.damping"),
        ("design.physical.stiffness=0", "design.physical.stiffness"),
        ("design.physical.damping=-364", "design.physical.damping"),
        ("design.transfer.a=-1", "design.transfer.a"),
        ("ground_motion.scale=nan", "ground_motion.scale"),
        ("ground_motion.scale=0", "ground_motion.scale"),
        ("ground_motion.pga=-1", "ground_motion.pga"),
        ("ground_motion.duration=-1", "ground_motion.duration"),
        (
            "integrator={ method = \"kr-alpha\", rho_inf = 2.0 }",
            "integrator.rho_inf",
        ),
    ];
    for (set, key) in cases {
        let err = match parse(&example(), &[set]) {
            Ok(_) => panic!("--set {set} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(err.contains(key), "--set {set}: no `{key}` in: {err}");
        assert!(
            err.contains("--set"),
            "--set {set}: the --set is not named: {err}"
        );
    }
}

#[test]
fn a_bad_value_in_the_file_names_its_line() {
    let text = example().replace("max_error = 0.05 ", "max_error = 0.05\nwindow = -1.0 ");
    let line = text.lines().position(|l| l.starts_with("window")).unwrap() + 1;
    let err = parse(&text, &[]).unwrap_err().to_string();
    assert!(err.contains(&format!("line {line}")), "line {line}: {err}");
    assert!(err.contains("limits.window"), "{err}");
    // The same file with an unrelated override: still the file's line.
    let err = parse(&text, &["controller.beta=80"])
        .unwrap_err()
        .to_string();
    assert!(err.contains(&format!("line {line}")), "line {line}: {err}");
}

#[test]
fn a_long_test_is_refused_before_anything_is_allocated() {
    let err = parse(&example(), &["duration=1e9"])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("duration") && err.contains(&dss_check::MAX_SAMPLES.to_string()),
        "{err}"
    );
    // 10⁴ s at 1 ms is the limit itself, and accepted.
    assert!(parse(&example(), &["duration=1e4"]).is_ok());
}

#[test]
fn overrides_reach_array_elements() {
    let cfg = parse(&example(), &["numerical.storeys.0.damping=400"]).unwrap();
    assert_eq!(
        cfg.numerical.as_shear_building().unwrap().storeys[0].damping,
        400.0
    );
    let cfg = parse(
        &example(),
        &[
            "numerical.storeys[0].damping=401",
            "numerical.masses.1=9000",
        ],
    )
    .unwrap();
    assert_eq!(
        cfg.numerical.as_shear_building().unwrap().storeys[0].damping,
        401.0
    );
    assert_eq!(
        cfg.numerical.as_shear_building().unwrap().masses,
        vec![9885.0, 9000.0]
    );
    let cfg = parse(
        &example(),
        &["numerical.storeys.0.hysteresis={ model = \"linear\", k = 1e5 }"],
    )
    .unwrap();
    assert_eq!(
        cfg.numerical.as_shear_building().unwrap().storeys[0].hysteresis,
        dss_structure::HysteresisSpec::Linear { k: 1e5 }
    );
    // A whole element as an inline table.
    let cfg = parse(
        &example(),
        &["numerical.storeys.0={ damping = 5.0, hysteresis = { model = \"linear\", k = 2e5 } }"],
    )
    .unwrap();
    assert_eq!(
        cfg.numerical.as_shear_building().unwrap().storeys[0].damping,
        5.0
    );
    let err = parse(&example(), &["numerical.storeys.3.damping=1"]).unwrap_err();
    assert!(!err.is_usage());
    assert!(err.to_string().contains("1 element"), "{err}");
}

#[test]
fn errors_after_overrides_keep_the_files_line_numbers() {
    let text = example().replace("delay = 0.006 ", "delay = \"six\" ");
    let line = text
        .lines()
        .position(|l| l.contains("delay = \"six\""))
        .unwrap()
        + 1;
    // Overrides that replace values and ones that insert keys (and tables) before the error.
    for sets in [
        &["controller.beta=80"][..],
        &["numerical.rayleigh={ type = \"coefficients\", alpha = 0.1, beta = 0.0 }"],
        &[
            "title=\"a\"",
            "description=\"b\"",
            "numerical.storeys.0.damping=400",
        ],
        &["reference.enabled=false", "limits.window=3.0"],
    ] {
        let err = parse(&text, sets).unwrap_err().to_string();
        assert!(
            err.contains(&format!("line {line}")),
            "{sets:?}: line {line}: {err}"
        );
        assert!(err.contains("delay = \"six\""), "{sets:?}: {err}");
    }
}

#[test]
fn a_bad_value_given_by_set_names_its_set() {
    let err = parse(&example(), &["rig.delay=six"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("--set rig.delay=six"), "{err}");
    // An unknown key, in an existing table and in a new one.
    for set in ["controller.betta=3", "limits.windoe=2", "nonsense.x=1"] {
        let err = parse(&example(), &[set]).unwrap_err().to_string();
        let key = set
            .split('=')
            .next()
            .unwrap()
            .rsplit('.')
            .nth(if set.starts_with("nonsense") { 1 } else { 0 })
            .unwrap();
        assert!(err.contains(key), "--set {set}: {err}");
        assert!(err.contains("unknown field"), "--set {set}: {err}");
    }
}

#[test]
fn malformed_overrides_are_usage_errors() {
    for set in [
        "foo",
        "=3",
        " =3",
        "a..b=1",
        "a b=1",
        "a[x]=1",
        "a[0=1",
        "0.a=1",
        "a.\"b\"=1",
        "a[0]b=1",
    ] {
        let err = parse(&example(), &[set]).unwrap_err();
        assert!(err.is_usage(), "--set {set}: {err}");
        assert!(err.to_string().contains("--set"), "{err}");
    }
    for set in [
        "sample_time.x=1",
        "numerical.masses.x=1",
        "controller.beta.0=1",
        "numerical.storeys.0=3",
    ] {
        let err = parse(&example(), &[set]).unwrap_err();
        assert!(!err.is_usage(), "--set {set}: {err}");
    }
}

#[test]
fn key_paths_have_one_canonical_form() {
    for p in [
        "numerical.storeys.0.damping",
        "numerical.storeys[0].damping",
    ] {
        assert_eq!(
            KeyPath::parse(p).unwrap().to_string(),
            "numerical.storeys[0].damping"
        );
    }
    assert_eq!(KeyPath::parse("a[1][2].b").unwrap().0.len(), 4);
}

#[test]
fn apply_override_on_a_table_reaches_array_elements() {
    let mut t: toml::Table = example().parse().unwrap();
    apply_override(&mut t, "numerical.storeys.0.damping=400.5").unwrap();
    assert_eq!(
        t["numerical"]["storeys"][0]["damping"].as_float(),
        Some(400.5)
    );
    assert!(apply_override(&mut t, "numerical.storeys.2.damping=1").is_err());
    assert!(apply_override(&mut t, "foo").unwrap_err().is_usage());
}

#[test]
fn the_reference_table_reads_and_checks_its_keys() {
    let cfg = parse(&example(), &[]).unwrap();
    assert_eq!(cfg.reference, ReferenceConfig::default());
    assert_eq!(
        cfg.reference.newmark_options(),
        dss_structure::NewmarkOptions::default()
    );
    let text = format!(
        "{}\n[reference]\nenabled = true\ntolerance = 1e-8\nmax_iterations = 20\nmax_halvings = 2\n",
        example()
    );
    let r = parse(&text, &[]).unwrap().reference;
    assert_eq!(
        (r.tolerance, r.max_iterations, r.max_halvings),
        (1e-8, 20, 2)
    );
    for (set, key) in [
        ("reference.tolerance=inf", "reference.tolerance"),
        ("reference.tolerance=0.5", "reference.tolerance"),
        ("reference.max_iterations=0", "reference.max_iterations"),
        ("reference.max_halvings=21", "reference.max_halvings"),
        ("reference.max_iterations=-3", "max_iterations"),
        ("reference.iterations=3", "iterations"),
    ] {
        let err = parse(&example(), &[set]).unwrap_err().to_string();
        assert!(err.contains(key), "{set}: {err}");
    }
}

#[test]
fn output_csv_digits_is_checked() {
    assert_eq!(parse(&example(), &[]).unwrap().output.csv_digits, None);
    let cfg = parse(&example(), &["output.csv_digits=7"]).unwrap();
    assert_eq!(cfg.output.csv_digits, Some(7));
    let text = format!("{}\n[output]\ncsv_digits = 9\n", example());
    assert_eq!(parse(&text, &[]).unwrap().output.csv_digits, Some(9));
    for set in [
        "output.csv_digits=0",
        "output.csv_digits=18",
        "output.csv_digits=300",
        "output.csv_digits=-1",
        "output.digits=7",
    ] {
        let err = parse(&example(), &[set]).unwrap_err().to_string();
        assert!(err.contains("digits"), "{set}: {err}");
    }
}

/// A description parsed once and overridden per use (a sweep's cells) is the description parsed
/// with all the overrides: the same text, the same values, the same errors and locations.
#[test]
fn overriding_a_parsed_description_is_parsing_with_the_overrides() {
    let text = example();
    let base = Description::parse(&text, "test.toml", &[]).unwrap();
    let first = base.overridden(&["rig.delay=4e-3".to_string()]).unwrap();
    let cases: [&[&str]; 7] = [
        &[],
        &["controller.beta=80"],
        &[
            "design.physical.stiffness=1.7e5",
            "numerical.storeys[0].damping=300",
        ],
        &["rig.delay=six"],
        &["limits.window=1e-5"],
        &["controller.betta=3"],
        &["rig.delay.x=1"],
    ];
    for o in cases {
        let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
        for (from, before) in [
            (&base, vec![]),
            (&first, vec!["rig.delay=4e-3".to_string()]),
        ] {
            let all: Vec<String> = before.iter().chain(&o).cloned().collect();
            let direct = Description::parse(&text, "test.toml", &all);
            let over = from.overridden(&o);
            match (over, direct) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a.text(), b.text(), "{all:?}");
                    for key in ["rig.delay", "controller.beta", "limits.window", "title"] {
                        assert_eq!(a.locate(key), b.locate(key), "{all:?}: {key}");
                    }
                    let ca = TestConfig::from_description(&a, Path::new("."));
                    let cb = TestConfig::from_description(&b, Path::new("."));
                    match (ca, cb) {
                        (Ok(x), Ok(y)) => assert_eq!(x, y, "{all:?}"),
                        (Err(x), Err(y)) => assert_eq!(x.to_string(), y.to_string(), "{all:?}"),
                        (x, y) => panic!("{all:?}: {:?} vs {:?}", x.is_ok(), y.is_ok()),
                    }
                }
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{all:?}"),
                (a, b) => panic!("{all:?}: {:?} vs {:?}", a.is_ok(), b.is_ok()),
            }
        }
    }
    // A bad value is named by its line in the file or by its --set, as parsed directly.
    let err = TestConfig::from_description(
        &base.overridden(&["rig.delay=six".to_string()]).unwrap(),
        Path::new("."),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("--set rig.delay=six"), "{err}");
}
