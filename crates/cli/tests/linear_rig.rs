//! `dss simulate` on a rig given as a general linear actuator model (`[rig.transfer] model =
//! "linear"`, examples/linear-rig.toml): the test completes (exit 0), NLSC tracks the
//! numerical substructure through the linear actuator and its control-structure interaction, and
//! the recorded force is the actuator's (the linear model's output), not a zero column.

use std::path::Path;
use std::process::Command;

#[test]
fn simulate_runs_the_linear_rig_example() {
    let dir = tempfile::tempdir().unwrap();
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/linear-rig.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_dss"))
        .args([
            "simulate",
            "--quiet",
            "--no-plots",
            "--set",
            "duration=8",
            "--out",
        ])
        .arg(dir.path())
        .arg(&example)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    eprintln!("{s:#}");
    assert_eq!(s["outcome"]["kind"].as_str(), Some("completed"), "{s}");
    let csv = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (ixn, ixp, ifp) = (col("x_n_m"), col("x_p_m"), col("f_p_N"));
    let (mut peak, mut err, mut fmax) = (0.0f64, 0.0f64, 0.0f64);
    let mut rows = 0;
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        peak = peak.max(v[ixn].abs());
        err = err.max((v[ixn] - v[ixp]).abs());
        fmax = fmax.max(v[ifp].abs());
        rows += 1;
    }
    assert_eq!(rows, 8001);
    eprintln!("peak x_n {peak} m, max |x_n - x_p| {err} m, max |f_p| {fmax} N");
    // The motion drives the bearing (mm-scale displacements, kN-scale forces) ...
    assert!(peak > 1e-3, "peak x_n {peak}");
    assert!(fmax > 100.0, "max |f_p| {fmax}");
    // ... and the specimen follows the numerical substructure within 1 % of its peak (measured
    // 0.14 mm of 101 mm over 8 s).
    assert!(err < 0.01 * peak, "max |x_n - x_p| {err} of {peak}");
}
