//! The CPU time of a sweep cell beside the engine's 40 s test, on a loaded machine: the thread's
//! own time on the CPU (`/proc/thread-self/schedstat`, ns), not wall time, so that the time the
//! thread waits for a core does not count. The same work as the analysis bench's `per cell of a
//! 2 × 2 sweep` (its motion and description shared by its four cells) and `engine 40 s test
//! (nlsc, full record)`, alternately, in rounds; beside them a cell of a 2 × 2 sweep of the
//! specimen and a cell of a 4 × 4 sweep (the sweep's set-up, its motion first, shared by 16
//! cells). Prints each round and the medians.
//!
//! `cargo run --release -p dss-analysis --example cell_cpu -- [ROUNDS]` (Linux only).

use std::path::Path;

use dss::TestConfig;
use dss::config::Scheme;
use dss_analysis::reproduce::ACCURATE;
use dss_analysis::sweep::{SweepOptions, sweep};

/// The calling thread's time on the CPU so far (ns).
fn cpu_ns() -> u64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat")
        .expect("/proc/thread-self/schedstat (Linux)");
    s.split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .expect("schedstat's first field")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    let cfg = TestConfig::from_toml(ACCURATE, "enokida2016.toml", Path::new("."), &[]).unwrap();
    let grid = SweepOptions {
        n: 2,
        range: (0.95, 1.05),
        schemes: vec![Scheme::Nlsc],
        linear: false,
        ..SweepOptions::default()
    };
    let specimen = SweepOptions {
        params: vec![
            "rig.specimen.damping".to_string(),
            "rig.specimen.stiffness".to_string(),
        ],
        ..grid.clone()
    };
    let grid4 = SweepOptions {
        n: 4,
        ..grid.clone()
    };
    let motion =
        dss::simulation::prepare_motion(&cfg.ground_motion, &cfg.base_dir, 1e-3, cfg.duration)
            .unwrap();
    let design = dss::simulation::design(&cfg).ok();
    let engine = || {
        let mut ctl = dss::simulation::build_controller(&cfg, design.as_ref()).unwrap();
        let mut ns = dss_structure::build_realtime(&cfg.numerical, &cfg.integrator, 1e-3).unwrap();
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
    };
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    // Everything on the pool's one thread, whose CPU time is read.
    one_thread.install(|| {
        let per = |f: &mut dyn FnMut() -> usize, times: usize| {
            let t0 = cpu_ns();
            let mut n = 0;
            for _ in 0..times {
                n += f();
            }
            (cpu_ns() - t0) as f64 * 1e-6 / n as f64
        };
        let sweep_cell = |o: &SweepOptions| sweep(&cfg, o, &|_, _| {}).unwrap().cells.len();
        // Warm-up.
        per(&mut || sweep_cell(&grid), 1);
        per(&mut || usize::from(engine() > 0), 2);
        let (mut cells, mut specimens, mut cells4, mut engines) = (vec![], vec![], vec![], vec![]);
        println!(
            "round  cell (ms CPU)  specimen cell  4x4 cell  engine full record  cell/engine  4x4/engine"
        );
        for r in 0..rounds {
            let c = per(&mut || sweep_cell(&grid), 5);
            let s = per(&mut || sweep_cell(&specimen), 5);
            let c4 = per(&mut || sweep_cell(&grid4), 1);
            let e = per(&mut || usize::from(engine() > 0), 20);
            println!(
                "{r:>5}  {c:>13.3}  {s:>13.3}  {c4:>8.3}  {e:>18.3}  {:>11.3}  {:>10.3}",
                c / e,
                c4 / e
            );
            cells.push(c);
            specimens.push(s);
            cells4.push(c4);
            engines.push(e);
        }
        let (c, s, c4, e) = (
            median(cells),
            median(specimens),
            median(cells4),
            median(engines),
        );
        println!(
            "median {c:.3} ms, specimen {s:.3} ms, 4x4 {c4:.3} ms, engine {e:.3} ms: cell/engine {:.3}, specimen/engine {:.3}, 4x4/engine {:.3}",
            c / e,
            s / e,
            c4 / e
        );
    });
}
