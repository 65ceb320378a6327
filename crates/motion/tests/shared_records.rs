//! Tests on the real records of `$DSS_SHARED_DIR/ground-motions/` (never copied into the
//! repository). They skip, with a message, where the variable or the folder is absent.

use std::path::PathBuf;

use dss_motion::{AccelUnit, Baseline, LoadOptions, TextOptions, load, read_text};

fn records_dir() -> Option<PathBuf> {
    let Some(dir) = std::env::var_os("DSS_SHARED_DIR") else {
        eprintln!("skipping: DSS_SHARED_DIR is not set (the shared folder with ground-motions/)");
        return None;
    };
    let gm = PathBuf::from(dir).join("ground-motions");
    if !gm.is_dir() {
        eprintln!("skipping: {} does not exist", gm.display());
        return None;
    }
    Some(gm)
}

/// Samples and peaks of both columns as listed in `ground-motions/SOURCES.md` (cm/s²).
const TABLE: [(&str, usize, f64, f64); 6] = [
    ("kobe.txt", 6000, 825.0, 619.0),
    ("elcentro.txt", 6000, 307.0, 211.0),
    ("sylmar.txt", 6000, 858.0, 593.0),
    ("rinaldi.txt", 6000, 824.0, 467.0),
    ("jiji.txt", 18000, 501.9, 362.1),
    ("erzikan.txt", 4260, 505.5, 486.1),
];

#[test]
fn every_record_loads_with_the_documented_peaks() {
    let Some(dir) = records_dir() else { return };
    for (file, n, p1, p2) in TABLE {
        for (column, peak) in [(1, p1), (2, p2)] {
            // Units and dt both come from the header ("Acc. in cm/sec^2 and dt=0.005 sec.").
            let g = load(
                dir.join(file),
                &LoadOptions {
                    column,
                    ..LoadOptions::default()
                },
            )
            .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(g.dt, 0.005, "{file}");
            // SOURCES.md counts 6000 for 30 s; some files carry one or two extra lines.
            assert!(g.len() >= n && g.len() <= n + 3, "{file}: {}", g.len());
            assert!(
                (g.pga() - peak / 100.0).abs() < 0.006 * peak / 100.0,
                "{file} column {column}: {} vs {}",
                g.pga(),
                peak / 100.0
            );
        }
    }
}

#[test]
fn kobe_times_point_three_at_one_kilohertz() {
    let Some(dir) = records_dir() else { return };
    let o = TextOptions {
        column: 1,
        units: Some(AccelUnit::CentimetresPerSecond2),
        scale: 0.3,
        ..TextOptions::default()
    };
    let kobe = read_text(dir.join("kobe.txt"), &o).unwrap();
    assert!((kobe.pga() - 2.475).abs() < 1e-9, "{}", kobe.pga());
    let fast = kobe.resample(0.001).unwrap();
    assert_eq!(fast.len(), (kobe.len() - 1) * 5 + 1);
    // The spline passes through every original sample.
    for k in 0..kobe.len() {
        assert!((fast.acc[5 * k] - kobe.acc[k]).abs() < 1e-12);
    }
    // Between samples the peak can only grow a little.
    assert!(fast.pga() >= kobe.pga() && fast.pga() < 1.05 * kobe.pga());
    // The integrated motion is physically sensible: a peak ground velocity of tens of cm/s.
    let v = kobe.velocity(Baseline::Polynomial { order: 2 }).unwrap();
    let pgv = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(pgv > 0.1 && pgv < 0.5, "{pgv}");
    assert!(v.last().unwrap().abs() < 0.01 * pgv);
    // Response spectrum at the isolated structure's first mode (0.39 Hz) and the bearing (5.9 Hz).
    let rs = kobe
        .response_spectrum(&[1.0 / 0.39, 1.0 / 5.9], 0.05)
        .unwrap();
    assert!(rs.iter().all(|&(_, sd, sa)| sd > 0.0 && sa > 0.0));
}
