//! Benchmarks of dss-motion: built-in generation, resampling to 1 kHz, response spectra,
//! text parsing.
//!
//! `CARGO_TARGET_DIR=/work/targets/motion cargo bench -p dss-motion`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use dss_motion::{AccelUnit, TextOptions, builtin, read_text};

fn benches(c: &mut Criterion) {
    c.bench_function("builtin default (8001 samples)", |b| {
        b.iter(|| black_box(builtin("default").unwrap()))
    });
    let g = builtin("default").unwrap();
    c.bench_function("resample default 0.005 s -> 0.001 s (spline)", |b| {
        b.iter(|| black_box(g.resample(0.001).unwrap()))
    });
    let fast = g.resample(0.001).unwrap();
    c.bench_function(
        "resample 40001 samples 0.001 s -> 0.005 s (anti-alias + spline)",
        |b| b.iter(|| black_box(fast.resample(0.005).unwrap())),
    );
    let periods: Vec<f64> = (1..=100).map(|i| 0.05 * i as f64).collect();
    c.bench_function("response spectrum default, 100 periods", |b| {
        b.iter(|| black_box(g.response_spectrum(&periods, 0.05).unwrap()))
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two_columns.txt");
    let mut text = String::from("% synthetic, Acc. in cm/sec^2 and dt=0.005 sec.\n");
    for (k, a) in g.acc.iter().enumerate() {
        text.push_str(&format!("{:.3E}\t\t{:.3E}\n", a * 100.0, (k as f64).sin()));
    }
    std::fs::write(&path, text).unwrap();
    let o = TextOptions {
        column: 1,
        units: Some(AccelUnit::CentimetresPerSecond2),
        ..TextOptions::default()
    };
    c.bench_function("read_text 8001 lines x 2 columns", |b| {
        b.iter(|| black_box(read_text(&path, &o).unwrap()))
    });
}

criterion_group!(motion, benches);
criterion_main!(motion);
