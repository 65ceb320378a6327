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
        assert_eq!(cfg.numerical.masses, vec![9885.0, 10000.0]);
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
        crate::simulation::design(&cfg).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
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
