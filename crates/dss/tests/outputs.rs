//! The outputs of `dss simulate`: every CSV read by a strict CSV reader with no options (one
//! header line of names with units, every row as wide, every field a number), times as exact
//! decimals, no `-0`, the channels each scheme computes (LSC has no σ); the `.npy` file by the
//! format's specification; and the streaming metrics of `dss sweep`'s cells equal to the
//! record-based ones on a real test.

use std::path::Path;

use dss::clock::VirtualClock;
use dss::engine::{self, ch, metrics};
use dss::table::StrictCsv;
use dss::{TestConfig, simulation};
use dss_rig::VirtualRig;
use dss_structure::build_realtime;

fn config(overrides: &[&str]) -> TestConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/enokida2016.toml");
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    TestConfig::load(&path, &o).unwrap()
}

/// `k/1000` as the shortest decimal, by integer arithmetic.
fn millis(k: usize) -> String {
    let (s, ms) = (k / 1000, k % 1000);
    if ms == 0 {
        s.to_string()
    } else {
        format!("{s}.{ms:03}").trim_end_matches('0').to_string()
    }
}

const UNITS: [&str; 8] = [
    "_s", "_m", "_N", "_m_s", "_m_s2", "_per_s", "_1_s", "status",
];

#[test]
fn timeseries_csv_reads_with_no_options_and_holds_what_the_scheme_computes() {
    for (scheme, form, sigma) in [
        ("lsc", "reduced", false),
        ("nlsc", "reduced", false),
        ("nlsc", "block", true),
    ] {
        let cfg = config(&[
            "duration=1.5",
            &format!("controller.scheme={scheme}"),
            &format!("controller.nlsc_form={form}"),
        ]);
        let sim = dss::simulate(&cfg, &mut |_, _| {}).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let files = dss::output::write_all(&sim, dir.path(), false).unwrap();
        assert!(files.iter().all(|f| f.exists()));
        let bytes = std::fs::read(dir.path().join("timeseries.csv")).unwrap();
        let csv = StrictCsv::parse(&bytes).unwrap();
        assert_eq!(csv.rows.len(), sim.outcome.steps);
        for n in &csv.names {
            assert!(UNITS.iter().any(|u| n.ends_with(u)), "{n} has no unit");
        }
        assert_eq!(csv.column("sigma_m").is_some(), sigma, "{scheme} {form}");
        assert_eq!(csv.column("sigma_dd_m_s2").is_some(), sigma);
        assert!(
            csv.column("x_p_true_m").is_some(),
            "the virtual rig reports the truth"
        );
        assert!(csv.column("x_n_reference_m").is_some());
        let values = csv.numbers().unwrap();
        let t = csv.column("t_s").unwrap();
        let x_n = csv.column("x_n_m").unwrap();
        for (k, (row, fields)) in values.iter().zip(&csv.rows).enumerate() {
            assert_eq!(fields[t], millis(k), "time of sample {k}");
            for (f, v) in fields.iter().zip(row) {
                assert!(!(f.starts_with('-') && *v == 0.0), "row {k}: `{f}`");
                assert!(!v.is_nan() || f == "NaN");
            }
            // The same f64 as the record (shortest round trip).
            assert_eq!(row[x_n], sim.outcome.record.column(ch::X_N)[k]);
        }
        // No column is NaN throughout: what is absent is not written.
        for (i, n) in csv.names.iter().enumerate() {
            assert!(values.iter().any(|r| !r[i].is_nan()), "{n} is all NaN");
        }
    }
}

#[test]
fn timeseries_npy_follows_the_format_specification() {
    let cfg = config(&["duration=0.5", "reference.enabled=false"]);
    let sim = dss::simulate(&cfg, &mut |_, _| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let files =
        dss::output::write_all_as(&sim, dir.path(), false, dss::output::Format::Npy).unwrap();
    assert!(files[0].ends_with("timeseries.npy"));
    let b = std::fs::read(&files[0]).unwrap();
    // numpy.lib.format: magic, version 1.0, little-endian u16 header length, a Python dict
    // literal padded with spaces to a multiple of 64 bytes and ended by '\n'.
    assert_eq!(&b[..8], b"\x93NUMPY\x01\x00");
    let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
    assert_eq!((10 + hlen) % 64, 0);
    let header = std::str::from_utf8(&b[10..10 + hlen]).unwrap();
    assert!(header.ends_with('\n'));
    assert!(header.starts_with("{'descr': [('t_s', '<f8'), ('ground_acc_m_s2', '<f8'),"));
    let steps = sim.outcome.steps;
    assert!(header.contains(&format!("'fortran_order': False, 'shape': ({steps},), }}")));
    let fields = header.matches("'<f8'").count();
    assert!(
        !header.contains("sigma"),
        "NLSC in reduced form computes no σ"
    );
    assert_eq!(b.len(), 10 + hlen + 8 * fields * steps);
    let x_n_at = header[..header.find("'x_n_m'").unwrap()]
        .matches("'<f8'")
        .count();
    let data = &b[10 + hlen..];
    for k in [0, 1, steps / 2, steps - 1] {
        let o = 8 * (k * fields + x_n_at);
        let v = f64::from_le_bytes(data[o..o + 8].try_into().unwrap());
        assert_eq!(v, sim.outcome.record.column(ch::X_N)[k]);
    }
}

#[test]
fn streaming_metrics_equal_the_record_based_ones_on_the_paper_test() {
    // The paper's 40 s test with the trilinear storey, NLSC and LSC: dss sweep's cell sink against
    // the metrics of the full record (engine/metrics.rs).
    for scheme in ["nlsc", "lsc"] {
        let cfg = config(&[&format!("controller.scheme={scheme}")]);
        let ts = cfg.sample_time;
        let motion =
            simulation::prepare_motion(&cfg.ground_motion, &cfg.base_dir, ts, cfg.duration)
                .unwrap();
        let design = simulation::design(&cfg).ok();
        let run = |full: bool| {
            let mut ctl = simulation::build_controller(&cfg, design.as_ref()).unwrap();
            let mut ns = build_realtime(&cfg.numerical, &cfg.integrator, ts).unwrap();
            let mut rig = VirtualRig::new(&cfg.rig).unwrap();
            let args = (&motion.acc, &cfg.limits);
            if full {
                let out = engine::run(
                    ns.as_mut(),
                    ctl.as_mut(),
                    &mut rig,
                    &mut VirtualClock::new(),
                    args.0,
                    args.1,
                    &mut |_, _| {},
                )
                .unwrap();
                (Some(out.record), None, out.steps)
            } else {
                let out = engine::run_into(
                    ns.as_mut(),
                    ctl.as_mut(),
                    &mut rig,
                    &mut VirtualClock::new(),
                    args.0,
                    args.1,
                    &mut |_, _| {},
                    |layout, _| metrics::Streaming::new(layout, Some((ts, 0.1))),
                )
                .unwrap();
                (None, Some(out.record), out.steps)
            }
        };
        let (record, _, steps) = run(true);
        let (_, streamed, steps2) = run(false);
        let (r, s) = (record.unwrap(), streamed.unwrap());
        assert_eq!((steps, steps2, s.steps()), (steps, steps, steps));
        assert!(steps > 30_000, "{scheme} ran {steps} samples");
        let (x_n, x_p) = (r.column(ch::X_N), r.column(ch::X_P));
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-12 * a.abs().max(1e-300),
                "{scheme} {what}: record {a}, streamed {b}"
            );
        };
        close(
            metrics::max_abs(r.column(ch::E)),
            s.max_abs_error_m(),
            "max |e|",
        );
        close(metrics::j1_ms(x_n, x_p, ts, 0.1), s.j1_ms(), "J1");
        close(metrics::j2_percent(x_n, x_p), s.j2_percent(), "J2");
        close(metrics::j3_percent(x_n, x_p), s.j3_percent(), "J3");
        let peaks = s.peaks();
        for (i, c) in [ch::X_N, ch::X_P, ch::F_P, ch::U].into_iter().enumerate() {
            close(metrics::max_abs(r.column(c)), peaks[i], "peak");
        }
        let drift = r.get("drift_0_m").unwrap();
        close(metrics::max_abs(drift), s.peak_drift_m()[0], "peak drift");
        assert!(s.j1_ms().is_finite(), "J1 is found");
    }
}
