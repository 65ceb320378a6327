//! The monolithic reference on every shared ground-motion record: each of
//! `$DSS_SHARED_DIR/ground-motions/*.txt` (first column, cm/s², 5 ms), ×0.15, ×0.3 and ×0.6, at
//! 1 ms and 0.5 ms, on the paper's emulated structure (`examples/enokida2016.toml`), the whole
//! record. Each run must complete (the reference never fails on them) and match OpenSees
//! (`crates/structure/tests/fixtures/opensees_records.csv`, from
//! `scripts/gen_opensees_fixtures.py --records`): peaks of x0, x1 and the drift and the drift
//! left at the end of the record.
//!
//! Without `$DSS_SHARED_DIR` the tests skip with a message. A representative subset runs in CI;
//! the full 36-run matrix is `#[ignore]`d (about 50 s in the test profile):
//! `DSS_SHARED_DIR=/path/to/shared cargo test -p dss --test reference_records -- --ignored --nocapture`.
//! The figures are in `docs/validation.md`.

use std::path::{Path, PathBuf};

use dss::TestConfig;
use dss::simulation::{prepare_motion, reference};
use dss_motion::{AccelUnit, GroundMotionSpec, MotionSource};

const RECORDS: [&str; 6] = ["elcentro", "erzikan", "jiji", "kobe", "rinaldi", "sylmar"];
const SCALES: [f64; 3] = [0.15, 0.3, 0.6];
const SAMPLE_TIMES: [f64; 2] = [1e-3, 5e-4];

fn shared() -> Option<PathBuf> {
    let Some(dir) = std::env::var_os("DSS_SHARED_DIR") else {
        eprintln!("DSS_SHARED_DIR is not set: skipping the shared-record reference tests");
        return None;
    };
    let dir = PathBuf::from(dir).join("ground-motions");
    if !dir.is_dir() {
        eprintln!("{} not found: skipping", dir.display());
        return None;
    }
    Some(dir)
}

fn example() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/enokida2016.toml")
}

/// The example at sample time `ts`, driven by `record` ×`scale`, the whole record.
fn config(dir: &Path, record: &str, scale: f64, ts: f64) -> TestConfig {
    let mut cfg = TestConfig::load(&example(), &[format!("sample_time={ts}")]).unwrap();
    let mut spec = GroundMotionSpec::file(dir.join(format!("{record}.txt")));
    if let MotionSource::File { units, .. } = &mut spec.source {
        *units = Some(AccelUnit::CentimetresPerSecond2);
    }
    spec.scale = Some(scale);
    cfg.ground_motion = spec;
    cfg.duration = None;
    cfg
}

/// One row of `opensees_records.csv`.
struct OpenSees {
    record: String,
    scale: f64,
    dt: f64,
    samples: usize,
    peak_x0: f64,
    peak_x1: f64,
    peak_drift: f64,
    final_drift: f64,
}

fn opensees() -> Vec<OpenSees> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../structure/tests/fixtures/opensees_records.csv");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |i: usize| -> f64 { f[i].parse().unwrap() };
            OpenSees {
                record: f[0].to_string(),
                scale: num(2),
                dt: num(3),
                samples: f[4].parse().unwrap(),
                peak_x0: num(5),
                peak_x1: num(6),
                peak_drift: num(7),
                final_drift: num(8),
            }
        })
        .collect()
}

/// First column of a record in m/s², ×`scale`, linearly interpolated from 5 ms to `dt` (as
/// OpenSees' Path series and the fixture script do), after one zero sample: OpenSees starts
/// from `a = 0`, dss in equilibrium with the first load, which for records that do not start at
/// zero (El Centro, Erzincan, Chi-Chi) differ by O(Δt) (measured 1.4e-4 of the peak drift at
/// 1 ms, 6.8e-5 at 0.5 ms, for El Centro ×0.3); from a zero sample both start alike.
fn linear_record(dir: &Path, record: &str, scale: f64, dt: f64) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join(format!("{record}.txt"))).unwrap();
    let a: Vec<f64> = text
        .lines()
        .filter(|l| !l.starts_with('%') && !l.trim().is_empty())
        .map(|l| scale * 0.01 * l.split_whitespace().next().unwrap().parse::<f64>().unwrap())
        .collect();
    let t_end = 0.005 * (a.len() - 1) as f64;
    let n = (t_end / dt).round() as usize + 1;
    std::iter::once(0.0)
        .chain((0..n).map(|k| {
            let s = k as f64 * dt / 0.005;
            let i = (s.floor() as usize).min(a.len() - 2);
            let w = s - i as f64;
            a[i] * (1.0 - w) + a[i + 1] * w
        }))
        .collect()
}

fn peak(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

/// Runs one case; returns the largest deviation from OpenSees relative to the peak drift.
fn check(dir: &Path, fixture: &[OpenSees], record: &str, scale: f64, ts: f64) -> f64 {
    // (a) As `dss simulate` computes it: the record resampled to the controller rate.
    let cfg = config(dir, record, scale, ts);
    let motion = prepare_motion(&cfg.ground_motion, &cfg.base_dir, ts, cfg.duration).unwrap();
    let run = reference(&cfg, &motion.acc);
    assert!(
        run.failure.is_none(),
        "{record} ×{scale} at {ts} s: {}",
        run.failure.as_ref().unwrap().reason
    );
    assert_eq!(run.response.len(), motion.acc.len());
    let iterations = run.response.iterations.iter().max().copied().unwrap_or(0);

    // (b) Against OpenSees on the same samples (linear interpolation).
    let row = fixture
        .iter()
        .find(|r| r.record == record && r.scale == scale && (r.dt - ts).abs() < 1e-12)
        .unwrap_or_else(|| panic!("no OpenSees row for {record} ×{scale} at {ts} s"));
    let ground = linear_record(dir, record, scale, ts);
    assert_eq!(ground.len(), row.samples, "{record}: sample count");
    let r = dss_structure::simulate(
        &run.emulated,
        cfg.reference.newmark_options(),
        ts,
        &ground,
        None,
    )
    .unwrap_or_else(|e| panic!("{record} ×{scale} at {ts} s (linear): {e}"));
    let ours = [
        peak(r.x.iter().map(|x| x[0])),
        peak(r.x.iter().map(|x| x[1])),
        peak(r.x.iter().map(|x| x[1] - x[0])),
        r.x.last().map_or(f64::NAN, |x| x[1] - x[0]),
    ];
    let theirs = [row.peak_x0, row.peak_x1, row.peak_drift, row.final_drift];
    let dev = ours
        .iter()
        .zip(&theirs)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / row.peak_drift;
    eprintln!(
        "{record:>8} ×{scale:<4} {:>3} ms: peak drift {:8.2} mm (OpenSees {:8.2}), final drift \
         {:8.2} mm ({:8.2}), worst iterations {iterations}, deviation {dev:.1e} of the peak drift",
        ts * 1e3,
        ours[2] * 1e3,
        theirs[2] * 1e3,
        ours[3] * 1e3,
        theirs[3] * 1e3,
    );
    dev
}

/// Same discrete equations as OpenSees (Newmark ¼-½, Newton, the same trilinear law): the only
/// differences are the convergence tests and round-off, which the yield kinks can amplify over
/// a long record. Measured at most 1.5e-11 of the peak drift over the 36 runs; bound 1e-9 on
/// the peaks and the final drift, relative to the peak drift.
const BOUND: f64 = 1e-9;

#[test]
fn representative_records_complete_and_match_opensees() {
    let Some(dir) = shared() else { return };
    let fixture = opensees();
    // The cases of the issue (erzikan ×0.15 at 1 ms and 0.5 ms, rinaldi ×0.6) and Kobe ×0.3.
    let mut worst = 0.0_f64;
    for (record, scale, ts) in [
        ("erzikan", 0.15, 1e-3),
        ("erzikan", 0.15, 5e-4),
        ("rinaldi", 0.6, 1e-3),
        ("kobe", 0.3, 1e-3),
    ] {
        worst = worst.max(check(&dir, &fixture, record, scale, ts));
    }
    assert!(worst < BOUND, "deviation from OpenSees {worst:.2e}");
}

#[test]
#[ignore = "36 runs over every shared record (about 50 s in the test profile); needs $DSS_SHARED_DIR"]
fn every_record_scale_and_sample_time_completes_and_matches_opensees() {
    let Some(dir) = shared() else { return };
    let fixture = opensees();
    let mut worst = 0.0_f64;
    for record in RECORDS {
        for scale in SCALES {
            for ts in SAMPLE_TIMES {
                worst = worst.max(check(&dir, &fixture, record, scale, ts));
            }
        }
    }
    eprintln!("worst deviation from OpenSees: {worst:.2e} of the peak drift (36 runs)");
    assert!(worst < BOUND, "deviation from OpenSees {worst:.2e}");
}
