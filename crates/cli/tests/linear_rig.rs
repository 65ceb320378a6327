//! `dss simulate` on a rig given as a general linear actuator model (`[rig.transfer] model =
//! "linear"`, examples/linear-rig.toml): the test completes (exit 0), NLSC tracks the
//! numerical substructure through the linear actuator and its control-structure interaction, and
//! the recorded force is the actuator's (the linear model's output), not a zero column; and the
//! displacement form (examples/linear-displacement-rig.toml) simulates, analyses and designs as
//! the named servo-hydraulic rig it describes.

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

fn example(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

/// `dss simulate` with ideal sensors: the (x_p, f_p) columns of timeseries.csv.
fn simulate_ideal(name: &str) -> (serde_json::Value, Vec<(f64, f64)>) {
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_dss"));
    cmd.args(["simulate", "--quiet", "--no-plots", "--set", "duration=8"]);
    for key in ["lvdt", "load_cell"] {
        cmd.args(["--set", &format!("rig.sensors.{key}.noise_std=0.0")]);
        cmd.args(["--set", &format!("rig.sensors.{key}.bits=0")]);
    }
    let out = cmd
        .arg("--out")
        .arg(dir.path())
        .arg(example(name))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{name}: exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    let csv = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (ixp, ifp) = (col("x_p_m"), col("f_p_N"));
    let rows = lines
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            (v[ixp], v[ifp])
        })
        .collect();
    (s, rows)
}

/// `dss analyze stability --json`: the NLSC scheme's entry and the exit status.
fn stability(name: &str) -> (Option<i32>, serde_json::Value) {
    let out = Command::new(env!("CARGO_BIN_EXE_dss"))
        .args(["analyze", "stability"])
        .arg(example(name))
        .arg("--json")
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{name}: {e}: {}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    });
    let nlsc = v["schemes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["scheme"] == "nlsc")
        .unwrap()
        .clone();
    (out.status.code(), nlsc)
}

/// examples/linear-displacement-rig.toml (the actuator of examples/enokida2016-servo-hydraulic.toml
/// as a linear displacement model, coefficients to ten digits): `dss simulate` completes with the
/// named model's test, and `dss analyze stability` finds the named model's stable loop and
/// critical delay.
#[test]
fn the_displacement_form_example_simulates_and_analyses_as_the_named_servo_hydraulic_rig() {
    let (s, got) = simulate_ideal("linear-displacement-rig.toml");
    let (sn, want) = simulate_ideal("enokida2016-servo-hydraulic.toml");
    assert_eq!(s["outcome"]["kind"].as_str(), Some("completed"), "{s}");
    assert_eq!(sn["outcome"]["kind"].as_str(), Some("completed"), "{sn}");
    assert_eq!(got.len(), 8001);
    assert_eq!(got.len(), want.len());
    let peak_x = want.iter().map(|w| w.0.abs()).fold(0.0, f64::max);
    let peak_f = want.iter().map(|w| w.1.abs()).fold(0.0, f64::max);
    let (mut ex, mut ef) = (0.0_f64, 0.0_f64);
    for (g, w) in got.iter().zip(&want) {
        ex = ex.max((g.0 - w.0).abs());
        ef = ef.max((g.1 - w.1).abs());
    }
    eprintln!("max |Δx_p| {ex:e} m of {peak_x:e}, max |Δf_p| {ef:e} N of {peak_f:e}");
    assert!(peak_x > 1e-3 && peak_f > 100.0, "{peak_x} {peak_f}");
    // Measured: 1.0e-13 m of 0.101 m, 7.5e-8 N of 16.0 kN (the coefficients have ten digits).
    assert!(ex < 1e-9 * peak_x, "x_p differs by {ex} m");
    assert!(ef < 1e-9 * peak_f, "f_p differs by {ef} N");

    let (code, nlsc) = stability("linear-displacement-rig.toml");
    let (code_n, nlsc_n) = stability("enokida2016-servo-hydraulic.toml");
    eprintln!("{nlsc:#}");
    assert_eq!(code, Some(0), "{nlsc}");
    assert_eq!(code, code_n);
    assert_eq!(nlsc["stable"], true);
    let (t, tn) = (
        nlsc["tau_cr_s"].as_f64().unwrap(),
        nlsc_n["tau_cr_s"].as_f64().unwrap(),
    );
    assert!(t > 0.006 && (t - tn).abs() < 1e-6 * tn, "τ_cr {t} vs {tn}");

    // `dss design` designs from the description's [design] estimates: the rig's form changes
    // nothing there, the design is the named example's.
    let design = |name: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_dss"))
            .args(["design", "--json"])
            .arg(example(name))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let (d, dn) = (
        design("linear-displacement-rig.toml"),
        design("enokida2016-servo-hydraulic.toml"),
    );
    for key in ["G0", "K_dd", "K_sigma_dd", "K_e"] {
        assert!(d[key].is_object(), "{key}: {d}");
        assert_eq!(d[key], dn[key], "{key}");
    }
}
