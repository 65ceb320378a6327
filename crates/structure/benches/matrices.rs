//! One real-time step (`complete` + `advance`) of matrix-form numerical substructures
//! (`MatrixSpec`) of 10 to 20,000 DOFs: a banded "frame" (lumped masses, each DOF linked to its
//! next `W` neighbours, a spring to the ground at DOF 0, Rayleigh damping) with 100 bilinear
//! elements between neighbouring DOFs (fewer below 100 DOFs), for each scheme.
//!
//! Measured in CPU time of the benchmark thread (`CLOCK_THREAD_CPUTIME_ID`), not wall time: on a
//! machine shared with other work the time the thread spends preempted is not counted (cache and
//! memory-bandwidth contention still are), so figures taken under load stay comparable. Sizes
//! are chosen with `DSS_BENCH_DOFS` (comma-separated; default 10,100,1000,5000,10000,20000).
//!
//! The offline implicit Newmark (group `matrices_newmark`): `simulate_from` of the same frame
//! over [`NEWMARK_STEPS`] steps from a yielded state (`newmark/N`) and over none (`setup/N`: the
//! structure and the solver built, the state at t_0); the cost of a step is their difference
//! divided by [`NEWMARK_STEPS`]. Selected alone with the filter `matrices_newmark`.
//!
//! `nice -n 10 cargo bench -p dss-structure --bench matrices`

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use dss_structure::{
    ElementSpec, HysteresisSpec, IntegratorSpec, MatrixInput, MatrixSpec, NewmarkOptions,
    RayleighSpec, build_realtime, simulate_from,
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

/// CPU time of the calling thread, in nanoseconds.
fn thread_cpu_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant Linux provides.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Criterion measurement: the benchmark thread's CPU time.
struct ThreadCpuTime;

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns() - i
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuFormatter
    }
}

/// Nanoseconds shown in ns, µs or ms.
struct CpuFormatter;

impl ValueFormatter for CpuFormatter {
    fn scale_values(&self, typical_ns: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical_ns < 1e3 {
            (1.0, "ns (cpu)")
        } else if typical_ns < 1e6 {
            (1e-3, "µs (cpu)")
        } else {
            (1e-6, "ms (cpu)")
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }
    fn scale_throughputs(
        &self,
        _typical: f64,
        _t: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        values.iter_mut().for_each(|v| *v = 0.0);
        "(no throughput)"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

fn sizes() -> Vec<usize> {
    match std::env::var("DSS_BENCH_DOFS") {
        Ok(s) => s
            .split(',')
            .map(|v| {
                v.trim()
                    .parse()
                    .expect("DSS_BENCH_DOFS: comma-separated sizes")
            })
            .collect(),
        Err(_) => vec![10, 100, 1000, 5000, 10_000, 20_000],
    }
}

fn bench(c: &mut Criterion<ThreadCpuTime>) {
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
    for n in sizes() {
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

/// Implicit Newmark steps per measured run of `matrices_newmark`.
const NEWMARK_STEPS: usize = 10;

/// The implicit Newmark solver from a state where every element has yielded (neighbouring DOFs
/// 1.5 `dy` apart, alternating velocities): each step iterates on the laws' kinks.
fn bench_newmark(c: &mut Criterion<ThreadCpuTime>) {
    let mut g = c.benchmark_group("matrices_newmark");
    g.measurement_time(Duration::from_secs(2));
    g.warm_up_time(Duration::from_millis(500));
    g.sample_size(10);
    let ground: Vec<f64> = (0..=NEWMARK_STEPS)
        .map(|k| 2.0 * (6.0 * k as f64 * DT).sin())
        .collect();
    for n in sizes() {
        let spec = frame(n);
        let x0: Vec<f64> = (0..n).map(|j| 0.003 * j as f64).collect();
        let v0: Vec<f64> = (0..n)
            .map(|j| if j % 2 == 0 { 0.2 } else { -0.2 })
            .collect();
        let run = |steps: usize| {
            simulate_from(
                &spec,
                NewmarkOptions::default(),
                DT,
                black_box(&ground[..=steps]),
                None,
                &x0,
                &v0,
            )
            .unwrap()
        };
        let r = run(NEWMARK_STEPS);
        eprintln!(
            "matrices_newmark/{n}: {} Newton iterations in {NEWMARK_STEPS} steps",
            r.iterations.iter().sum::<usize>()
        );
        g.bench_with_input(BenchmarkId::new("setup", n), &n, |b, _| b.iter(|| run(0)));
        g.bench_with_input(BenchmarkId::new("newmark", n), &n, |b, _| {
            b.iter(|| run(NEWMARK_STEPS))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = bench, bench_newmark
}
criterion_main!(benches);
