//! One real-time step (`complete` + `advance`) of matrix-form numerical substructures
//! (`MatrixSpec`) of 10 to 20,000 DOFs: a banded "frame" (lumped masses, each DOF linked to its
//! next `W` neighbours, a spring to the ground at DOF 0, Rayleigh damping) with 100 bilinear
//! elements between neighbouring DOFs (fewer below 100 DOFs), for each scheme.
//!
//! `nice -n 10 cargo bench -p dss-structure --bench matrices`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use dss_structure::{
    ElementSpec, HysteresisSpec, IntegratorSpec, MatrixInput, MatrixSpec, RayleighSpec,
    build_realtime,
};
use std::hint::black_box;
use std::time::Duration;

const DT: f64 = 1e-3;
/// Half-bandwidth of the stiffness matrix.
const W: usize = 20;

fn frame(n: usize) -> MatrixSpec {
    let mut entries = Vec::new();
    let k = 2.0e5;
    let mut diag = vec![0.0; n];
    diag[0] += k;
    for j in 0..n {
        for d in 1..=W {
            if j + d < n {
                let kd = k / (d * d) as f64;
                diag[j] += kd;
                diag[j + d] += kd;
                entries.push((j + d, j, -kd));
            }
        }
    }
    entries.extend(diag.iter().enumerate().map(|(j, &v)| (j, j, v)));
    let ne = 100.min(n - 1);
    let elements = (0..ne)
        .map(|q| {
            let i = q * (n - 1) / ne;
            ElementSpec {
                dofs: vec![i + 1, i],
                damping: 0.0,
                hysteresis: HysteresisSpec::Bilinear {
                    k0: 5e4,
                    dy: 0.002,
                    k2_ratio: 0.1,
                },
            }
        })
        .collect();
    MatrixSpec {
        mass: MatrixInput::Diagonal(vec![1000.0; n]),
        stiffness: MatrixInput::Triplets { size: n, entries },
        damping: None,
        rayleigh: Some(RayleighSpec::Coefficients {
            alpha: 0.1,
            beta: 1e-3,
        }),
        modal_damping: None,
        influence: None,
        interface_dof: 0,
        interface_ground_mass: 0.0,
        elements,
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("matrices_step");
    g.measurement_time(Duration::from_secs(2));
    g.warm_up_time(Duration::from_millis(500));
    g.sample_size(20);
    let schemes = [
        ("cr", IntegratorSpec::Cr),
        ("kr-alpha", IntegratorSpec::KrAlpha { rho_inf: 0.8 }),
        ("central-difference", IntegratorSpec::CentralDifference),
        ("explicit-newmark", IntegratorSpec::ExplicitNewmark),
    ];
    for n in [10, 100, 1000, 5000, 10_000, 20_000] {
        let spec = frame(n);
        for (name, integ) in schemes {
            let mut s = build_realtime(&spec, &integ, DT).unwrap();
            let mut k = 0usize;
            g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| {
                    let t = k as f64 * DT;
                    k += 1;
                    let x = s.interface();
                    s.complete(black_box(2.0 * (6.0 * t).sin()), -1e5 * x.x);
                    s.advance();
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
