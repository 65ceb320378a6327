//! Every figure dss makes, rendered and checked on its pixels and SVG ([`dss_plot::inspect`]):
//! continuous traces, nothing cut off at the edges (titles included), labelled axes with units;
//! and the figure-specific defects of issue 13 (no reference loop, "storey 0", a one-key sweep
//! drawn as a map, a root locus hiding its right-half-plane crossing, "-1.11e-16" on a colour
//! bar, a specimen's Bode plot in dB of N/m).

use std::path::Path;

use dss::TestConfig;
use dss_analysis::identification::signal::NoiseOptions;
use dss_analysis::identification::{IdentifyOptions, identify, run_test};
use dss_analysis::reproduce::{ACCURATE, CASES, ReproduceOptions, case_config};
use dss_analysis::rlocus::{RlocusOptions, rhp_crossings, root_loci};
use dss_analysis::sweep::{SweepOptions, sweep};
use dss_plot::{Figure, Marker, inspect};
use dss_rig::RigSpec;

fn cfg(overrides: &[&str]) -> TestConfig {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    TestConfig::from_toml(ACCURATE, "paper", Path::new("."), &o).unwrap()
}

fn assert_clean(name: &str, fig: &Figure) {
    let d = inspect::defects(fig).unwrap();
    assert!(d.is_empty(), "{name}: {d:#?}");
}

#[test]
fn the_reproduction_figures_have_no_defects() {
    // The five tests of `dss reproduce`, each with its time history and hysteresis figure.
    for case in &CASES {
        let c = case_config(case, &ReproduceOptions::default()).unwrap();
        let sim = dss::simulate(&c, &mut |_, _| {}).unwrap();
        let th = dss::output::time_history_figure(&sim);
        assert_clean(&format!("{}-time-history", case.name), &th);
        let hy = dss::output::hysteresis_figure(&sim);
        assert_clean(&format!("{}-hysteresis", case.name), &hy);
        // The hysteresis figure shows the monolithic reference beside the test, and names the
        // storeys as the emulated structure numbers them.
        for p in &hy.panels {
            assert!(!p.title.contains("storey 0"), "{}", p.title);
            assert!(
                p.series.iter().any(|s| s.label == "monolithic reference"),
                "{}: {}",
                case.name,
                p.title
            );
        }
        assert_eq!(hy.panels[0].title, "storey 2 (numerical)");
        assert_eq!(hy.panels[1].title, "storey 1 (physical substructure)");
        let svg = hy.to_svg_string().unwrap();
        assert!(svg.contains("monolithic reference"));
    }
}

#[test]
fn the_sweep_figures_have_no_defects_and_one_key_is_a_curve() {
    // One key at the description's delay: a curve of max |e| over the multiplier.
    let one = SweepOptions {
        params: vec!["design.physical.stiffness".to_string()],
        n: 5,
        schemes: vec![dss::config::Scheme::Lsc],
        ..SweepOptions::default()
    };
    let r = sweep(&cfg(&["duration=10"]), &one, &|_, _| {}).unwrap();
    let f = r.figure("lsc").unwrap();
    assert_clean("sweep, one key", &f);
    assert!(f.panels.iter().all(|p| p.heatmap.is_none()));
    assert_eq!(f.panels[0].y_label, "max |e| (mm)");
    // One key over three delays, and two keys: maps.
    let delays = SweepOptions {
        delays: vec![0.002, 0.006, 0.010],
        ..one.clone()
    };
    let r = sweep(&cfg(&["duration=10"]), &delays, &|_, _| {}).unwrap();
    let f = r.figure("lsc").unwrap();
    assert_clean("sweep, one key over delays", &f);
    assert!(f.panels[0].heatmap.is_some());
    let two = SweepOptions {
        n: 3,
        schemes: vec![dss::config::Scheme::Lsc],
        ..SweepOptions::default()
    };
    let r = sweep(&cfg(&["duration=10"]), &two, &|_, _| {}).unwrap();
    let f = r.figure("lsc").unwrap();
    assert_clean("sweep, two keys", &f);
    // The colour bar's ticks are plain numbers: no rounding residue like -1.11e-16.
    let svg = f.to_svg_string().unwrap();
    assert!(
        !svg.contains("e-16") && !svg.contains("e-17"),
        "a residue tick"
    );
}

#[test]
fn the_root_loci_have_no_defects_and_show_where_they_cross() {
    let loci = root_loci(
        &cfg(&[]),
        &RlocusOptions {
            n: 40,
            ..RlocusOptions::default()
        },
    )
    .unwrap();
    let mut crossings = 0;
    for l in &loci.loci {
        let f = loci.figure(l);
        assert_clean(&format!("rlocus-{}", l.name), &f);
        let p = &f.panels[0];
        let (x0, x1) = p.x_range.unwrap();
        let (y0, y1) = p.y_range.unwrap();
        for (b, re, im) in rhp_crossings(l) {
            crossings += 1;
            assert!(
                re > 0.0 && re < x1 && x0 < re,
                "β = {b}: re {re} outside the window"
            );
            assert!(im > y0 && im < y1, "β = {b}: im {im} outside the window");
            assert!(
                p.markers
                    .iter()
                    .any(|m| matches!(m, Marker::Point { x, y, .. } if *x == re && *y == im))
            );
        }
    }
    // The paper's LSC loop does go unstable for large β (the delay's pair).
    assert!(crossings > 0, "no crossing found in any locus");
}

#[test]
fn the_bode_plots_have_no_defects_and_the_specimen_is_in_newtons_per_metre() {
    let rec = run_test(&RigSpec::enokida2016(), &NoiseOptions::default()).unwrap();
    let id = identify(&rec, "record.csv", &IdentifyOptions::default()).unwrap();
    let figs = id.figures();
    assert_eq!(figs.len(), 2);
    for (stem, f) in &figs {
        assert_clean(stem, f);
    }
    let (_, spec) = &figs[1];
    assert_eq!(spec.panels[0].y_label, "|G| (N/m)");
    assert!(spec.panels[0].y_log);
    let (_, tr) = &figs[0];
    assert_eq!(tr.panels[0].y_label, "magnitude (dB)");
}
