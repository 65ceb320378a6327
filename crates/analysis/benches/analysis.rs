//! Benchmarks of the analyses: the stability analysis of the paper's description (all schemes),
//! one robustness-sweep cell (design, linear analysis and a full 40 s nonlinear virtual test), and
//! the identification of a 120 s white-noise record.
//!
//! Run: `cargo bench -p dss-analysis --bench analysis`.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use dss::TestConfig;
use dss::config::Scheme;
use dss_analysis::identification::signal::NoiseOptions;
use dss_analysis::identification::{IdentifyOptions, identify, run_test};
use dss_analysis::reproduce::ACCURATE;
use dss_analysis::stability::{StabilityOptions, analyse};
use dss_analysis::sweep::{SweepOptions, sweep};
use dss_rig::RigSpec;

fn paper() -> TestConfig {
    TestConfig::from_toml(ACCURATE, "enokida2016.toml", Path::new("."), &[]).unwrap()
}

fn stability(c: &mut Criterion) {
    let cfg = paper();
    let mut g = c.benchmark_group("stability");
    g.sample_size(20);
    g.bench_function("all schemes, with critical-delay searches", |b| {
        b.iter(|| analyse(&cfg, &StabilityOptions::default()).unwrap())
    });
    let quick = StabilityOptions {
        critical_delays: false,
        ..StabilityOptions::default()
    };
    g.bench_function("all schemes, exact delay + Padé + sampled poles", |b| {
        b.iter(|| analyse(&cfg, &quick).unwrap())
    });
    g.finish();
}

fn sweep_cell(c: &mut Criterion) {
    let cfg = paper();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(20);
    for (name, scheme) in [("lsc", Scheme::Lsc), ("nlsc", Scheme::Nlsc)] {
        let opts = SweepOptions {
            n: 1,
            schemes: vec![scheme],
            ..SweepOptions::default()
        };
        g.bench_function(
            format!("one cell ({name}, linear + 40 s virtual test)"),
            |b| b.iter(|| sweep(&cfg, &opts, &|_, _| {}).unwrap()),
        );
        let virtual_only = SweepOptions {
            linear: false,
            ..opts.clone()
        };
        g.bench_function(format!("one cell ({name}, 40 s virtual test only)"), |b| {
            b.iter(|| sweep(&cfg, &virtual_only, &|_, _| {}).unwrap())
        });
        let linear = SweepOptions {
            virtual_tests: false,
            ..opts.clone()
        };
        g.bench_function(format!("one cell ({name}, linear analysis only)"), |b| {
            b.iter(|| sweep(&cfg, &linear, &|_, _| {}).unwrap())
        });
    }
    // The marginal cost of a cell: a 2 × 2 sweep near the nominal design (every test runs its
    // 40 s), on one thread, per cell: the sweep's one-time work (the ground motion, the
    // description's text) is shared by its cells, as in a real sweep.
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let grid = SweepOptions {
        n: 2,
        range: (0.95, 1.05),
        schemes: vec![Scheme::Nlsc],
        linear: false,
        ..SweepOptions::default()
    };
    g.bench_function(
        "per cell of a 2 × 2 sweep (nlsc, 40 s virtual test only)",
        |b| {
            b.iter_custom(|iters| {
                let started = std::time::Instant::now();
                for _ in 0..iters {
                    let r = one_thread.install(|| sweep(&cfg, &grid, &|_, _| {}).unwrap());
                    assert_eq!(r.cells.len(), 4);
                }
                started.elapsed() / 4
            })
        },
    );
    // The same marginal cost in a sweep of the rig's specimen (the true c_p and k_p): the
    // design's inputs are those of the description in every cell, so the cells share one design.
    let specimen = SweepOptions {
        params: vec![
            "rig.specimen.damping".to_string(),
            "rig.specimen.stiffness".to_string(),
        ],
        ..grid.clone()
    };
    g.bench_function(
        "per cell of a 2 × 2 sweep of the specimen (nlsc, 40 s virtual test only)",
        |b| {
            b.iter_custom(|iters| {
                let started = std::time::Instant::now();
                for _ in 0..iters {
                    let r = one_thread.install(|| sweep(&cfg, &specimen, &|_, _| {}).unwrap());
                    assert_eq!(r.cells.len(), 4);
                }
                started.elapsed() / 4
            })
        },
    );
    // The engine benchmark's 40 s test (a full record), in the same run, as the yardstick.
    let motion =
        dss::simulation::prepare_motion(&cfg.ground_motion, &cfg.base_dir, 1e-3, cfg.duration)
            .unwrap();
    let design = dss::simulation::design(&cfg).ok();
    g.bench_function("engine 40 s test (nlsc, full record)", |b| {
        b.iter(|| {
            let mut ctl = dss::simulation::build_controller(&cfg, design.as_ref()).unwrap();
            let mut ns =
                dss_structure::build_realtime(&cfg.numerical, &cfg.integrator, 1e-3).unwrap();
            let mut rig = dss_rig::VirtualRig::new(&cfg.rig).unwrap();
            dss::engine::run(
                ns.as_mut(),
                ctl.as_mut(),
                &mut rig,
                &mut dss::clock::VirtualClock::new(),
                &motion.acc,
                &cfg.limits,
                &mut |_, _| {},
            )
            .unwrap()
            .steps
        })
    });
    // A cell's test alone, as a row of `dss sweep` runs it (max |e| only, no record), without
    // the cell's set-up (its description, design and the sweep's motion): what a cell costs
    // beyond this is its set-up.
    g.bench_function(
        "engine 40 s test (nlsc, max |e| only, a sweep row's test)",
        |b| {
            b.iter(|| {
                dss_analysis::cell::virtual_verdict(&cfg, design.as_ref(), &motion)
                    .unwrap()
                    .1
            })
        },
    );
    g.finish();
}

fn identification(c: &mut Criterion) {
    let rec = run_test(&RigSpec::enokida2016(), &NoiseOptions::default()).unwrap();
    let mut g = c.benchmark_group("identification");
    g.sample_size(10);
    g.bench_function("identify a 120 s record (Welch, fits, jackknife)", |b| {
        b.iter(|| identify(&rec, "bench", &IdentifyOptions::default()).unwrap())
    });
    g.bench_function(
        "run the 120 s identification test on the virtual rig",
        |b| b.iter(|| run_test(&RigSpec::enokida2016(), &NoiseOptions::default()).unwrap()),
    );
    g.finish();
}

criterion_group!(benches, stability, sweep_cell, identification);
criterion_main!(benches);
