//! Benches: the complete design (with discretisation), one controller step, and a whole 40 s
//! virtual test at 1 kHz with the paper's 2-DOF structure and the rig's internal substeps; beside
//! it, in the same group and run, the same test into the streaming metrics of a sweep cell, and
//! writing every output of the test but the figures (`timeseries.csv` — shortest round-trip, and
//! with `csv_digits` = 7 and 9 — or `.npy`, and `summary.json`), with the former writer (`format!`
//! per value) as the yardstick, the CSV's text formatted into memory alone (what the file
//! system adds) and the shortest round-trip formatter alone on every recorded value (the
//! floor), beside the fixed-digit one (`csv_digits = 9`); and the test into the sink of a
//! `dss sweep` row (max |e| only).
//!
//! `cargo bench -p dss --bench dss` (`-- "virtual test 40 s"` for the engine and outputs only)

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use dss::clock::VirtualClock;
use dss::controller::ControllerInput;
use dss::{TestConfig, engine, simulation};
use dss_rig::VirtualRig;
use dss_structure::build_realtime;

fn config(overrides: &[&str]) -> TestConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/enokida2016.toml");
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    TestConfig::load(&path, &o).unwrap()
}

fn bench(c: &mut Criterion) {
    let cfg = config(&[]);
    let models = cfg.linear_models().unwrap();
    let params = cfg.design_params();
    c.bench_function("design: paper 2-DOF, all controllers + Tustin SOS", |b| {
        b.iter(|| {
            let d = dss::design::Design::new(black_box(&models), &params).unwrap();
            black_box(d.discretise(1e-3).unwrap())
        })
    });

    let design = simulation::design(&cfg).unwrap();
    for scheme in ["lsc", "nlsc"] {
        let cfg = config(&[&format!("controller.scheme={scheme}")]);
        let mut ctl = simulation::build_controller(&cfg, Some(&design)).unwrap();
        let mut k = 0u64;
        c.bench_function(&format!("controller step: {scheme}"), |b| {
            b.iter(|| {
                k += 1;
                let x = (k as f64 * 1e-3).sin() * 0.01;
                let out = ctl.step(black_box(&ControllerInput {
                    t: k as f64 * 1e-3,
                    ground_acc: x,
                    x_n: x,
                    v_n: x,
                    a_n: x,
                    x_p: 0.9 * x,
                    f_p: 0.0,
                }));
                black_box(out.u)
            })
        });
    }

    let mut group = c.benchmark_group("virtual test 40 s @ 1 kHz");
    group.sample_size(20);
    for scheme in ["nlsc", "lsc", "hs"] {
        let cfg = config(&[&format!("controller.scheme={scheme}")]);
        let motion =
            simulation::prepare_motion(&cfg.ground_motion, &cfg.base_dir, 1e-3, cfg.duration)
                .unwrap();
        let design = simulation::design(&cfg).ok();
        group.bench_function(scheme, |b| {
            b.iter(|| {
                let mut ctl = simulation::build_controller(&cfg, design.as_ref()).unwrap();
                let mut ns = build_realtime(&cfg.numerical, &cfg.integrator, 1e-3).unwrap();
                let mut rig = VirtualRig::new(&cfg.rig).unwrap();
                let out = engine::run(
                    ns.as_mut(),
                    ctl.as_mut(),
                    &mut rig,
                    &mut VirtualClock::new(),
                    &motion.acc,
                    &cfg.limits,
                    &mut |_, _| {},
                )
                .unwrap();
                black_box(out.steps)
            })
        });
    }
    // The same NLSC test into a sweep cell's sink: max |e| only, no record.
    let cfg = config(&[]);
    let motion =
        simulation::prepare_motion(&cfg.ground_motion, &cfg.base_dir, 1e-3, cfg.duration).unwrap();
    let design = simulation::design(&cfg).ok();
    group.bench_function("nlsc, streaming metrics (no record)", |b| {
        b.iter(|| {
            let mut ctl = simulation::build_controller(&cfg, design.as_ref()).unwrap();
            let mut ns = build_realtime(&cfg.numerical, &cfg.integrator, 1e-3).unwrap();
            let mut rig = VirtualRig::new(&cfg.rig).unwrap();
            let out = engine::run_into(
                ns.as_mut(),
                ctl.as_mut(),
                &mut rig,
                &mut VirtualClock::new(),
                &motion.acc,
                &cfg.limits,
                &mut |_, _| {},
                |layout, _| engine::metrics::Streaming::new(layout, None),
            )
            .unwrap();
            black_box(out.record.max_abs_error_m())
        })
    });
    // What a row of `dss sweep` keeps: max |e| only.
    group.bench_function("nlsc, max |e| only (a sweep row's sink, no record)", |b| {
        b.iter(|| {
            let mut ctl = simulation::build_controller(&cfg, design.as_ref()).unwrap();
            let mut ns = build_realtime(&cfg.numerical, &cfg.integrator, 1e-3).unwrap();
            let mut rig = VirtualRig::new(&cfg.rig).unwrap();
            let out = engine::run_into(
                ns.as_mut(),
                ctl.as_mut(),
                &mut rig,
                &mut VirtualClock::new(),
                &motion.acc,
                &cfg.limits,
                &mut |_, _| {},
                |_, _| engine::metrics::MaxAbsError::new(),
            )
            .unwrap();
            black_box(out.record.max_abs_error_m())
        })
    });
    // Every output of the NLSC test with its reference, figures aside.
    let mut sim = dss::simulate(&cfg, &mut |_, _| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    group.bench_function("nlsc, write timeseries.csv + summary.json", |b| {
        b.iter(|| black_box(dss::output::write_all(&sim, dir.path(), false).unwrap()))
    });
    // The same with `[output] csv_digits = N`.
    for digits in [7, 9] {
        sim.config.output.csv_digits = Some(digits);
        group.bench_function(
            format!("nlsc, write timeseries.csv (csv_digits = {digits}) + summary.json"),
            |b| b.iter(|| black_box(dss::output::write_all(&sim, dir.path(), false).unwrap())),
        );
    }
    sim.config.output.csv_digits = None;
    group.bench_function("nlsc, write timeseries.npy + summary.json", |b| {
        b.iter(|| {
            black_box(
                dss::output::write_all_as(&sim, dir.path(), false, dss::output::Format::Npy)
                    .unwrap(),
            )
        })
    });
    // The CSV's text alone, into memory (no file): what the file system adds to the above.
    let schema = dss::output::timeseries_schema(&sim);
    let reference = sim
        .reference
        .as_ref()
        .map(|r| r.displacement(sim.config.numerical.interface_dof()));
    let mut text = Vec::new();
    group.bench_function("nlsc, format timeseries.csv into memory (no file)", |b| {
        b.iter(|| {
            text.clear();
            text = sim
                .outcome
                .record
                .write_csv(&schema, std::mem::take(&mut text), &mut |k, v| {
                    if let (Some(x), Some(v)) = (&reference, v.first_mut()) {
                        *v = x.get(k).copied().unwrap_or(f64::NAN);
                    }
                })
                .unwrap();
            black_box(text.len())
        })
    });
    // The formatter alone: the shortest round-trip text of every value of the record, on one
    // thread, into zmij's own buffer (no copy, no separators, no file): the floor of the CSV.
    let values: usize = (0..sim.outcome.record.width())
        .map(|i| sim.outcome.record.column(i).len())
        .sum();
    group.bench_function(
        format!("nlsc, zmij alone: {values} recorded values (one thread, floor)"),
        |b| {
            b.iter(|| {
                let mut f = zmij::Buffer::new();
                let r = &sim.outcome.record;
                let mut bytes = 0;
                for i in 0..r.width() {
                    for &v in r.column(i) {
                        bytes += f.format(v).len();
                    }
                }
                black_box(bytes)
            })
        },
    );
    // The same values rounded to 9 significant digits (`csv_digits = 9`), the fixed-digit
    // formatter's floor beside zmij's.
    group.bench_function(
        format!("nlsc, digits 9 alone: {values} recorded values (one thread, floor)"),
        |b| {
            b.iter(|| {
                let mut text = [0u8; dss::digits::TEXT_MAX];
                let r = &sim.outcome.record;
                let mut bytes = 0;
                for i in 0..r.width() {
                    for &v in r.column(i) {
                        bytes += dss::digits::format(v, 9, &mut text).len();
                    }
                }
                black_box(bytes)
            })
        },
    );
    group.bench_function(
        "nlsc, former CSV writer (format! per value, yardstick)",
        |b| b.iter(|| black_box(former_csv(&sim.outcome.record).len())),
    );
    group.finish();
    let mut group = c.benchmark_group("simulate (with monolithic reference)");
    group.sample_size(10);
    group.bench_function("nlsc", |b| {
        b.iter(|| black_box(dss::simulate(&cfg, &mut |_, _| {}).unwrap().summary.steps))
    });
    group.finish();
}

/// The writer `Record::write_csv` had before the one CSV writer (a `String` per value, 10
/// significant digits in exponent form), kept here only as the yardstick of the benchmark.
fn former_csv(r: &engine::Record) -> Vec<u8> {
    use std::io::Write;
    let mut w = Vec::new();
    let _ = writeln!(w, "{}", r.names().join(","));
    let mut line = String::new();
    for k in 0..r.len() {
        line.clear();
        for i in 0..r.width() {
            if i > 0 {
                line.push(',');
            }
            line.push_str(&format!("{:.9e}", r.column(i)[k]));
        }
        let _ = writeln!(w, "{line}");
    }
    w
}

criterion_group!(benches, bench);
criterion_main!(benches);
