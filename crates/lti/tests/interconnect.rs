//! `Ss::{series, parallel, feedback}` against python-control (fixtures made by
//! `scripts/gen_lti_interconnect_fixtures.py`): the same matrices (same state order) and the same
//! frequency response.

mod common;

use dss_lti::{Complex64, Continuous, Ss};
use nalgebra::DMatrix;
use serde_json::Value;

fn ss(v: &Value) -> Ss {
    let dim = |k: &str| v[k].as_u64().expect("dimension") as usize;
    let (n, m, p) = (dim("n"), dim("m"), dim("p"));
    let mat = |k: &str, r: usize, c: usize| DMatrix::from_row_slice(r, c, &common::f64s(&v[k]));
    Ss::new(
        mat("A", n, n),
        mat("B", n, m),
        mat("C", p, n),
        mat("D", p, m),
        Continuous,
    )
    .expect("fixture system")
}

fn close(what: &str, got: &DMatrix<f64>, want: &DMatrix<f64>) {
    assert_eq!(got.shape(), want.shape(), "{what}: shape");
    let scale = want.amax().max(1.0);
    for (g, w) in got.iter().zip(want.iter()) {
        assert!(
            (g - w).abs() <= 1e-13 * scale,
            "{what}: {g} vs {w}\n{got}\n{want}"
        );
    }
}

#[test]
fn interconnections_match_python_control() {
    let fx = common::load("interconnect.json");
    let cases = fx["cases"].as_array().expect("cases");
    assert_eq!(cases.len(), 9);
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let (s1, s2, want) = (ss(&c["sys1"]), ss(&c["sys2"]), ss(&c["result"]));
        let got = match c["op"].as_str().unwrap() {
            "series" => s1.series(&s2),
            "parallel" => s1.parallel(&s2),
            "feedback" => s1.feedback(&s2, c["sign"].as_f64().unwrap()),
            op => panic!("unknown op {op}"),
        }
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        close(&format!("{name}: A"), got.a(), want.a());
        close(&format!("{name}: B"), got.b(), want.b());
        close(&format!("{name}: C"), got.c(), want.c());
        close(&format!("{name}: D"), got.d(), want.d());
        let ws = common::f64s(&c["w"]);
        let fr = got.freq_response(&ws);
        for (h, want) in fr.iter().zip(c["freq"].as_array().unwrap()) {
            let want = common::complexes(want);
            // Row-major p x m.
            let flat: Vec<Complex64> = (0..h.nrows())
                .flat_map(|i| (0..h.ncols()).map(move |j| (i, j)))
                .map(|ij| h[ij])
                .collect();
            for (g, w) in flat.iter().zip(&want) {
                assert!(
                    (g - w).norm() <= 1e-11 * w.norm().max(1e-3),
                    "{name}: {g} vs {w}"
                );
            }
        }
    }
}
