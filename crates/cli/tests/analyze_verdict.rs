//! `dss analyze stability`: the verdict is the sampled loop's, and the exit status says it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

fn analyze(extra: &[&str]) -> std::process::Output {
    analyze_example("enokida2016.toml", extra)
}

fn analyze_example(name: &str, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dss"))
        .args(["analyze", "stability"])
        .arg(example(name))
        .args(extra)
        .output()
        .unwrap()
}

/// The entry of `scheme` in the JSON report `v`.
fn scheme<'a>(v: &'a serde_json::Value, scheme: &str) -> &'a serde_json::Value {
    v["schemes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["scheme"] == scheme)
        .unwrap()
}

/// The case: at 13.2 ms the continuous loop (τ_cr 13.65 ms) is stable, the sampled loop
/// (τ_cr 13.18 ms) and the test are not. The headline and the exit status (3) are the sampled
/// loop's; the continuous figures stand beside them.
#[test]
fn at_13_2_ms_the_description_is_unstable_and_exits_3() {
    let out = analyze(&["--set", "rig.delay=0.0132"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("The description runs nlsc: UNSTABLE at τ = 13.200 ms"),
        "{text}"
    );
    assert!(text.contains("τ_cr = 13.17"), "{text}");
    assert!(text.contains("continuous: τ_cr = 13.6"), "{text}");
    let out = analyze(&["--set", "rig.delay=0.0132", "--json"]);
    assert_eq!(out.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let nlsc = scheme(&v, "nlsc");
    assert_eq!(nlsc["verdict_of"], "sampled");
    assert_eq!(nlsc["stable"], false);
    assert_eq!(nlsc["continuous"]["stable"], true);
    let (ts, tc) = (
        nlsc["tau_cr_s"].as_f64().unwrap(),
        nlsc["continuous"]["tau_cr_s"].as_f64().unwrap(),
    );
    assert!(ts < 0.0132 && tc > 0.0132, "{ts} {tc}");
    // HS is unstable at every delay: no τ_cr, and the flag.
    let hs = &v["schemes"][0];
    assert_eq!(hs["scheme"], "hs");
    assert!(hs["tau_cr_s"].is_null());
    assert_eq!(hs["unstable_at_every_delay"], true);
}

/// At the paper's 6 ms it is stable (exit 0); with `--no-sampled` the headline is the continuous
/// loop's and the report says so.
#[test]
fn at_6_ms_it_is_stable_and_no_sampled_says_which_loop_decides() {
    let out = analyze(&[]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("of the sampled loop (the loop that runs"),
        "{text}"
    );
    assert!(text.contains("unstable at every delay up to"), "{text}");
    let out = analyze(&["--set", "rig.delay=0.0132", "--no-sampled"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("of the CONTINUOUS loop"), "{text}");
}

/// A frame with 0.1 % modal damping under LSC: the emulated structure's lightly damped modes
/// (|z| = 1 − 1.7e-5 … 1 − 1e-4 at 1 ms) cancel in the error loop, and they decay. The verdict
/// was "marginal" with a note "on the unit circle: bounded but not decaying"; it is "yes", nothing
/// on the circle, as the structure's own damping says.
#[test]
fn lightly_damped_modes_cancelled_in_the_loop_decay() {
    let light = ["--set", "numerical.modal_damping=[0.001]"];
    let out = analyze_example("matrices-3dof.toml", &[light[0], light[1], "--json"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let lsc = scheme(&v, "lsc");
    let sampled = &lsc["sampled"];
    assert_eq!(sampled["stable"], true, "{sampled}");
    assert_eq!(sampled["bounded"], true);
    assert_eq!(
        sampled["on_unit_circle"].as_array().unwrap().len(),
        0,
        "{sampled}"
    );
    let rho = sampled["spectral_radius"].as_f64().unwrap();
    assert!(rho < 1.0 - 1e-6, "{rho}");
    let notes = lsc["notes"].to_string();
    assert!(!notes.contains("bounded but not decaying"), "{notes}");
    let out = analyze_example("matrices-3dof.toml", &light);
    let text = String::from_utf8_lossy(&out.stdout);
    let row = text.lines().find(|l| l.starts_with("lsc ")).unwrap();
    assert!(row.contains(" yes ") && !row.contains("marginal"), "{row}");
}
