//! dss reproduces OpenSees' own transient response of a 2-D frame (elastic beam-columns and
//! zero-length trilinear springs) from the frame's exported matrices
//! (`scripts/gen_opensees_frame.py`, fixtures in `tests/fixtures/opensees_frame/`); the same
//! matrices read from Matrix Market, NumPy `.npz` and MATLAB `.mat` files are identical.

use std::path::{Path, PathBuf};

use dss_structure::{IntegratorSpec, MatrixInput, MatrixSpec, NewmarkOptions, simulate};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/opensees_frame")
}

fn spec() -> MatrixSpec {
    let text = std::fs::read_to_string(dir().join("frame.toml")).unwrap();
    let mut s: MatrixSpec = toml::from_str(&text).unwrap();
    s.resolve_files(&dir()).unwrap();
    s
}

fn motion() -> Vec<f64> {
    std::fs::read_to_string(dir().join("motion.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.parse().unwrap())
        .collect()
}

/// `(column name, equation number)` and rows `(t, values)` of OpenSees' response.
fn response() -> (Vec<(String, usize)>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir().join("response.csv")).unwrap();
    let mut lines = text.lines();
    let head = lines
        .next()
        .unwrap()
        .split(',')
        .skip(1)
        .map(|c| {
            let (n, e) = c.split_once('@').unwrap();
            (n.to_string(), e.parse().unwrap())
        })
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

const DT: f64 = 0.002;

/// Largest |dss − OpenSees| per column, relative to the column's peak.
fn errors(x: &[Vec<f64>]) -> Vec<(String, f64, f64)> {
    let (head, rows) = response();
    let every = (rows[1][0] / DT).round() as usize;
    head.iter()
        .enumerate()
        .map(|(c, (name, eq))| {
            let mut err: f64 = 0.0;
            let mut peak: f64 = 0.0;
            for (r, row) in rows.iter().enumerate() {
                let ours = x[r * every][*eq];
                err = err.max((ours - row[c + 1]).abs());
                peak = peak.max(row[c + 1].abs());
            }
            (name.clone(), err / peak, peak)
        })
        .collect()
}

#[test]
fn implicit_newmark_on_the_exported_matrices_reproduces_opensees() {
    let s = spec();
    assert_eq!(s.dofs(), 72);
    assert_eq!(s.elements.len(), 8);
    let acc = motion();
    let opts = NewmarkOptions {
        tolerance: 1e-12,
        ..NewmarkOptions::default()
    };
    let r = simulate(&s, opts, DT, &acc, None).unwrap();
    for (name, rel, peak) in errors(&r.x) {
        eprintln!("implicit Newmark {name}: {rel:.2e} of its peak {peak:.3e}");
        // OpenSees converges to NormDispIncr 1e-12 m, dss to 1e-12 of the displacement scale:
        // the two agree to a few 1e-12 of the peaks (measured); 1e-9 leaves room for round-off.
        assert!(rel < 1e-9, "{name}: {rel:e} of its peak {peak:e}");
    }
    // The springs yield: the base spring beyond d2, the first hinge beyond d1.
    let base = r.x.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
    assert!(base > 0.012, "base spring peak {base}");
}

#[test]
fn the_real_time_schemes_on_the_exported_matrices_follow_opensees() {
    let s = spec();
    let acc = motion();
    // CR and KR-α are unconditionally stable: the stiff hinge springs (ω_max ≈ 1e4 rad/s) do
    // not limit the step. At 2 ms they follow OpenSees' implicit Newmark to within 1 % of
    // every peak (measured 0.06-0.9 %).
    for integ in [IntegratorSpec::Cr, IntegratorSpec::KrAlpha { rho_inf: 0.9 }] {
        let r = simulate(&s, integ, DT, &acc, None).unwrap();
        for (name, rel, _) in errors(&r.x) {
            eprintln!("{} {name}: {rel:.2e} of its peak", integ.name());
            assert!(rel < 0.02, "{} {name}: {rel:e}", integ.name());
        }
    }
    // The central difference refuses this step (ω_max Δt ≫ 2).
    let e = simulate(&s, IntegratorSpec::CentralDifference, DT, &acc, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("omega_max * dt <= 2"), "{e}");
}

#[test]
fn matrix_market_numpy_and_matlab_files_hold_the_same_matrices() {
    for name in ["M", "C", "K"] {
        let mut mtx = MatrixInput::File {
            file: format!("{name}.mtx").into(),
            name: None,
        };
        mtx.resolve_file(&dir(), name).unwrap();
        let a = mtx.to_sym(name).unwrap().to_dense();
        for file in ["frame.npz", "frame.mat"] {
            let mut m = MatrixInput::File {
                file: file.into(),
                name: Some(name.to_string()),
            };
            m.resolve_file(&dir(), name).unwrap();
            let b = m.to_sym(name).unwrap().to_dense();
            let d = (&a - &b).abs().max();
            assert!(d <= 1e-15 * a.abs().max(), "{file} {name} differs by {d:e}");
        }
    }
}

#[test]
fn file_errors_name_the_file_and_the_matrix() {
    let err = |file: &str, name: Option<&str>| {
        let mut m = MatrixInput::File {
            file: file.into(),
            name: name.map(str::to_string),
        };
        m.resolve_file(&dir(), "stiffness").unwrap_err().to_string()
    };
    let e = err("frame.npz", None);
    assert!(
        e.starts_with("stiffness: ") && e.contains("frame.npz") && e.contains("say which"),
        "{e}"
    );
    let e = err("frame.mat", Some("Q"));
    assert!(e.contains("frame.mat: no matrix `Q`"), "{e}");
    let e = err("missing.mtx", None);
    assert!(e.contains("missing.mtx"), "{e}");
    let e = err("frame.toml", None);
    assert!(e.contains("unknown matrix file type"), "{e}");
}
