//! The cells of a sweep share the parsed description and their designs ([`cell::Base`]): the
//! same descriptions, designs, errors and `sweep.csv` as configuring every cell from the text.

use std::path::Path;
use std::sync::Arc;

use dss::TestConfig;
use dss::config::Scheme;
use dss_analysis::cell::{self, Base};
use dss_analysis::reproduce::ACCURATE;
use dss_analysis::sweep::{SweepOptions, config_text, sweep};

const ORIGIN: &str = "examples/enokida2016.toml";

/// The paper's description as `dss sweep examples/enokida2016.toml` loads it (from the
/// repository's root).
fn paper() -> TestConfig {
    TestConfig::from_toml(ACCURATE, ORIGIN, Path::new("examples"), &[]).unwrap()
}

fn strings(o: &[&str]) -> Vec<String> {
    o.iter().map(|s| s.to_string()).collect()
}

/// `sweep.csv` of two small sweeps, byte for byte that of main before the cells shared their
/// set-up (the fixtures were written by `dss sweep` of main at 7253743):
/// `dss sweep examples/enokida2016.toml --n 3 --delays 0.004,0.006 --no-plots` and
/// `… --param rig.specimen.stiffness,limits.window --range 0.5:2 --range-y 0.0001:1 --n 3
/// --schemes lsc,nlsc,hs --no-plots` (cells stopped at the force limit, lost tracking, and
/// invalid descriptions named by their `--set`).
#[test]
fn sweep_csv_is_byte_identical_to_the_fixtures() {
    let cfg = paper();
    let estimates = SweepOptions {
        n: 3,
        delays: vec![0.004, 0.006],
        ..SweepOptions::default()
    };
    let rig = SweepOptions {
        params: strings(&["rig.specimen.stiffness", "limits.window"]),
        range: (0.5, 2.0),
        range_y: Some((0.0001, 1.0)),
        n: 3,
        schemes: vec![Scheme::Lsc, Scheme::Nlsc, Scheme::Hs],
        ..SweepOptions::default()
    };
    for (opts, fixture) in [
        (estimates, include_str!("fixtures/sweep_estimates.csv")),
        (rig, include_str!("fixtures/sweep_rig_window.csv")),
    ] {
        let r = sweep(&cfg, &opts, &|_, _| {}).unwrap();
        let csv = r.csv();
        for (i, (got, want)) in csv.lines().zip(fixture.lines()).enumerate() {
            assert_eq!(got, want, "line {}", i + 1);
        }
        assert_eq!(csv, fixture);
    }
}

/// Every cell through the shared base is the cell configured alone from the text: the same
/// description, the same design (bit for bit, as printed), the same error.
#[test]
fn a_shared_base_configures_as_the_text_with_the_overrides() {
    let text = config_text(&paper()).unwrap();
    let base = Base::new(&text, ORIGIN, Path::new("examples")).unwrap();
    let cases: [&[&str]; 9] = [
        &[],
        &["design.physical.stiffness=1.7e5", "controller.scheme=lsc"],
        &["rig.specimen.stiffness=1.2e5", "rig.delay=4e-3"],
        &["controller.scheme=hs"],
        &["controller.beta=80", "reference.enabled=false"],
        &["design.numerical.storeys[0].damping=300"],
        &["limits.window=1e-4"],
        &["rig.delay=x"],
        &["nope.key=1", "design.physical.stiffness=1.7e5"],
    ];
    // Twice over: the second pass finds every design computed.
    for _ in 0..2 {
        for o in cases {
            let o = strings(o);
            let shared = base.configure(&o);
            let alone = cell::configure(&text, ORIGIN, Path::new("examples"), &o);
            let direct = TestConfig::from_toml(&text, ORIGIN, Path::new("examples"), &o);
            match (shared, alone, direct) {
                (Ok((c, d)), Ok((c1, d1)), Ok(c2)) => {
                    assert_eq!(c, c1, "{o:?}");
                    assert_eq!(c, c2, "{o:?}");
                    assert_eq!(c.base_dir, c2.base_dir);
                    assert_eq!(c.origin, c2.origin);
                    let printed = |d: Option<&dss::design::Design>| format!("{d:?}");
                    assert_eq!(printed(d.as_deref()), printed(d1.as_ref()), "{o:?}");
                    if c.controller.scheme != Scheme::Hs {
                        let fresh = dss::simulation::design(&c2).unwrap();
                        assert_eq!(printed(d.as_deref()), printed(Some(&fresh)), "{o:?}");
                    } else {
                        assert!(d.is_none());
                    }
                }
                (Err(e), Err(e1), Err(e2)) => {
                    assert_eq!(e.to_string(), e1.to_string(), "{o:?}");
                    let e2 = dss_analysis::error::AnalysisError::from(e2);
                    assert_eq!(e.to_string(), e2.to_string(), "{o:?}");
                }
                (a, b, c) => panic!(
                    "{o:?}: shared {:?}, alone {:?}, from the text {:?}",
                    a.map(|_| ()),
                    b.map(|_| ()),
                    c.map(|_| ())
                ),
            }
        }
    }
}

/// Cells whose overrides leave the design's inputs alone share one design; a cell whose
/// overrides touch them (the estimates, the controller's β, the numerical model the design
/// linearises) gets its own.
#[test]
fn cells_share_a_design_only_where_its_inputs_are_equal() {
    let cfg = paper();
    let text = config_text(&cfg).unwrap();
    let base = Base::new(&text, ORIGIN, Path::new("examples")).unwrap();
    let design = |o: &[&str]| base.configure(&strings(o)).unwrap().1.unwrap();
    let nominal = design(&[]);
    for same in [
        &["rig.specimen.stiffness=1.2e5", "rig.delay=4e-3"][..],
        &["controller.scheme=lsc"],
        &["rig.specimen.damping=300", "limits.max_error=0.1"],
        // The paper's description has a [design.numerical]: the design does not read [numerical].
        &["numerical.storeys[0].damping=300"],
        &["sample_time=5e-4", "rig.sample_time=5e-4", "duration=10"],
    ] {
        assert!(Arc::ptr_eq(&nominal, &design(same)), "{same:?}");
    }
    let printed = |d: &Arc<dss::design::Design>| format!("{d:?}");
    for own in [
        &["design.physical.stiffness=1.7e5"][..],
        &["design.physical.damping=400", "rig.delay=4e-3"],
        &["design.transfer.a=60"],
        &["controller.beta=80"],
        &["controller.b=20"],
        &["design.numerical.storeys[0].damping=300"],
    ] {
        let d = design(own);
        assert!(!Arc::ptr_eq(&nominal, &d), "{own:?}");
        assert_ne!(printed(&nominal), printed(&d), "{own:?}");
        // ... and shares it with the next cell of the same inputs.
        assert!(Arc::ptr_eq(&d, &design(own)), "{own:?}");
    }
    // Without a [design.numerical] the design linearises [numerical]: a cell that changes it
    // gets its own design.
    let mut plain = cfg.clone();
    plain.design.numerical = None;
    let text = config_text(&plain).unwrap();
    let base = Base::new(&text, ORIGIN, Path::new("examples")).unwrap();
    let design = |o: &[&str]| base.configure(&strings(o)).unwrap().1.unwrap();
    let nominal = design(&[]);
    assert!(Arc::ptr_eq(&nominal, &design(&["rig.delay=4e-3"])));
    let d = design(&["numerical.storeys[0].damping=300"]);
    assert!(!Arc::ptr_eq(&nominal, &d));
    assert_ne!(printed(&nominal), printed(&d));
}

/// Cells whose overrides leave the motion, the sample time and the duration alone share one
/// prepared motion, the one `prepare_motion` gives; a cell that changes any of them gets its
/// own, prepared from its own description (before the cells shared their motion, a sweep ran
/// every cell over the description's motion).
#[test]
fn cells_share_a_motion_only_where_its_inputs_are_equal() {
    let cfg = paper();
    let text = config_text(&cfg).unwrap();
    let base = Base::new(&text, ORIGIN, Path::new("examples")).unwrap();
    let motion = |o: &[&str]| {
        let (c, _) = base.configure(&strings(o)).unwrap();
        let m = base.motion(&c).unwrap();
        let fresh = dss::simulation::prepare_motion(
            &c.ground_motion,
            &c.base_dir,
            c.sample_time,
            c.duration,
        )
        .unwrap();
        let bits = |v: &[f64]| v.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&m.acc), bits(&fresh.acc), "{o:?}");
        assert_eq!((m.dt, &m.name), (fresh.dt, &fresh.name), "{o:?}");
        m
    };
    let nominal = motion(&[]);
    assert!(Arc::ptr_eq(&nominal, &base.motion(&cfg).unwrap()));
    for same in [
        &["rig.specimen.stiffness=1.2e5", "rig.delay=4e-3"][..],
        &["controller.scheme=lsc", "design.physical.damping=400"],
        &["limits.window=1"],
    ] {
        assert!(Arc::ptr_eq(&nominal, &motion(same)), "{same:?}");
    }
    for own in [
        &["ground_motion.scale=0.5"][..],
        &["ground_motion.seed=7"],
        &["sample_time=5e-4", "rig.sample_time=5e-4"],
        &["duration=10"],
    ] {
        let m = motion(own);
        assert!(!Arc::ptr_eq(&nominal, &m), "{own:?}");
        assert_ne!(nominal.acc, m.acc, "{own:?}");
        assert!(Arc::ptr_eq(&m, &motion(own)), "{own:?}");
    }
}
