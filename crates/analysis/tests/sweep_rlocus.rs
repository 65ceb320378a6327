//! Robustness sweeps and root loci of the paper's description.

use std::path::Path;

use dss::TestConfig;
use dss::config::Scheme;
use dss_analysis::reproduce::ACCURATE;
use dss_analysis::rlocus::{RlocusOptions, root_loci};
use dss_analysis::stability::{StabilityOptions, analyse};
use dss_analysis::sweep::{SweepOptions, config_text, log_space, sweep, value_at};
use num_complex::Complex64;

fn cfg(overrides: &[&str]) -> TestConfig {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    TestConfig::from_toml(ACCURATE, "paper", Path::new("."), &o).unwrap()
}

#[test]
fn a_description_round_trips_through_its_toml_text() {
    let c = cfg(&[]);
    let text = config_text(&c).unwrap();
    let back = TestConfig::from_toml(&text, "paper", Path::new("."), &[]).unwrap();
    assert_eq!(back, c);
    let table: toml::Table = text.parse().unwrap();
    assert_eq!(value_at(&table, "design.physical.stiffness"), Some(160e3));
    assert_eq!(value_at(&table, "rig.delay"), Some(0.006));
    assert_eq!(value_at(&table, "design.nope"), None);
    let v = log_space(0.1, 10.0, 5);
    assert!((v[2] - 1.0).abs() < 1e-12 && (v[4] - 10.0).abs() < 1e-12);
}

#[test]
fn the_paper_map_lsc_fails_with_stiff_estimates_nlsc_never() {
    let opts = SweepOptions {
        n: 3,
        ..SweepOptions::default()
    };
    let c = cfg(&[]);
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let r = sweep(&c, &opts, &|_, total| {
        assert_eq!(total, 18);
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(calls.into_inner(), 18);
    assert_eq!(r.cells.len(), 18);
    assert_eq!(r.virtual_tests, 18);
    let get = |s: &str, ix: usize, iy: usize| {
        r.cells
            .iter()
            .find(|c| c.scheme == s && c.ix == ix && c.iy == iy)
            .unwrap()
    };
    for c in r.cells.iter().filter(|c| c.scheme == "nlsc") {
        assert_eq!(c.virtual_stable, Some(true), "{c:?}");
        assert!(c.max_abs_error_m.unwrap() < 1e-3);
        assert_eq!(c.linear_stable, Some(true));
    }
    // The paper's two LSC tests: accurate estimates stable, ten times too large unstable.
    let acc = get("lsc", 1, 1);
    assert_eq!((acc.x_multiplier, acc.y_multiplier), (1.0, 1.0));
    assert_eq!(acc.virtual_stable, Some(true));
    let poor = get("lsc", 2, 2);
    assert!((poor.x_value - 3640.0).abs() < 1e-9 && (poor.y_value - 1.6e6).abs() < 1e-6);
    assert_eq!(poor.virtual_stable, Some(false), "{poor:?}");
    // ...while its elastic linearisation is stable: the storey's softening does it.
    assert_eq!(poor.linear_stable, Some(true));
    // sweep.csv: read strictly, a header and one row per cell, no comment line.
    let csv = dss::table::StrictCsv::parse(r.csv().as_bytes()).unwrap();
    assert_eq!(csv.names, dss_analysis::sweep::CSV_COLUMNS);
    assert_eq!(csv.rows.len(), 18);
    let e = csv.column("max_abs_error_m").unwrap();
    for (row, cell) in csv.rows.iter().zip(&r.cells) {
        assert_eq!(row[0], cell.scheme);
        let v: f64 = row[e].parse().unwrap();
        assert_eq!(
            Some(v),
            cell.max_abs_error_m,
            "round trip of the shortest decimal"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let files = r.write(dir.path(), true).unwrap();
    assert!(files.iter().any(|f| f.ends_with("sweep-lsc.png")));
    assert!(files.iter().all(|f| f.exists()));
}

#[test]
fn the_linear_verdict_with_the_softened_storey_predicts_the_lsc_failure() {
    let opts = SweepOptions {
        n: 3,
        virtual_tests: false,
        schemes: vec![Scheme::Lsc],
        linearisation: dss_analysis::models::Linearisation {
            numerical_stiffness: 0.5,
            specimen_stiffness: 1.0,
        },
        delays: vec![0.006, 0.010],
        ..SweepOptions::default()
    };
    let r = sweep(&cfg(&[]), &opts, &|_, _| {}).unwrap();
    assert_eq!(r.cells.len(), 18);
    assert_eq!(r.virtual_tests, 0);
    let poor = r
        .cells
        .iter()
        .find(|c| c.ix == 2 && c.iy == 2 && c.delay_s == 0.006)
        .unwrap();
    assert_eq!(poor.linear_stable, Some(false));
    assert_eq!(poor.sampled_stable, Some(false));
    let acc = r
        .cells
        .iter()
        .find(|c| c.ix == 1 && c.iy == 1 && c.delay_s == 0.006)
        .unwrap();
    assert_eq!(acc.linear_stable, Some(true));
    let fig = r.figure("lsc").unwrap();
    assert_eq!(fig.panels.len(), 2);
}

#[test]
fn sweep_options_are_checked() {
    let c = cfg(&[]);
    let bad = SweepOptions {
        params: vec!["design.physical.colour".to_string()],
        ..SweepOptions::default()
    };
    let e = sweep(&c, &bad, &|_, _| {}).unwrap_err().to_string();
    assert!(
        e.contains("design.physical.colour") && e.contains("not a number"),
        "{e}"
    );
    let bad = SweepOptions {
        range: (0.0, 10.0),
        ..SweepOptions::default()
    };
    assert!(sweep(&c, &bad, &|_, _| {}).is_err());
}

#[test]
fn root_loci_ideal_closed_form_and_full_loops() {
    let c = cfg(&[]);
    let loci = root_loci(
        &c,
        &RlocusOptions {
            n: 40,
            ..RlocusOptions::default()
        },
    )
    .unwrap();
    let ideal = &loci.loci[0];
    assert_eq!(ideal.name, "ideal");
    // β = 100, b = 18.75: s² + 100 s + 1875 = (s + 25)(s + 75).
    let mut at = ideal.at_design.clone();
    at.sort_by(|a, b| b.re.total_cmp(&a.re));
    assert!((at[0] - Complex64::new(-25.0, 0.0)).norm() < 1e-12);
    assert!((at[1] - Complex64::new(-75.0, 0.0)).norm() < 1e-12);
    // The break-away β = 4b = 75 is on the grid: a double root at −2b.
    let i = ideal.beta.iter().position(|&b| b == 75.0).unwrap();
    for p in &ideal.poles[i] {
        assert!((p[0] + 37.5).abs() < 1e-6 && p[1].abs() < 1e-6);
    }
    // The full LSC locus at the design β is the stability analysis' closed loop.
    let lsc = loci.loci.iter().find(|l| l.name == "lsc").unwrap();
    let a = analyse(&c, &StabilityOptions::default()).unwrap();
    let poles = &a.scheme("lsc").unwrap().poles;
    assert_eq!(lsc.at_design.len(), poles.len());
    for p in poles {
        assert!(
            lsc.at_design
                .iter()
                .any(|q| (q - p).norm() < 1e-9 * p.norm().max(1.0))
        );
    }
    // The design β lies inside a stable range, bounded above by the delay.
    assert!(
        lsc.stable_beta
            .iter()
            .any(|[lo, hi]| *lo <= 100.0 && *hi >= 100.0 && *hi < 300.0)
    );
    let dir = tempfile::tempdir().unwrap();
    let files = loci.write(dir.path()).unwrap();
    assert_eq!(files.len(), 7);
}
