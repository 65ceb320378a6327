//! Independent check against OpenSees 3.7 (fixtures from `scripts/gen_opensees_fixtures.py`).
//! Figures are recorded in `docs/validation.md`.

use dss_structure::{
    Hysteresis, HysteresisSpec, IntegratorSpec, NewmarkOptions, PhysicalSpec, Response,
    ShearBuildingSpec, StoreySpec, simulate,
};
use std::path::PathBuf;

fn fixture(name: &str) -> Vec<Vec<f64>> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|v| {
                    v.trim()
                        .parse::<f64>()
                        .unwrap_or_else(|e| panic!("{name}: bad number {v:?}: {e}"))
                })
                .collect()
        })
        .collect()
}

fn peak(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |a, b| a.max(b.abs()))
}

#[test]
fn trilinear_equals_opensees_multilinear() {
    let rows = fixture("opensees_trilinear.csv");
    assert!(rows.len() > 1000);
    let mut h = HysteresisSpec::enokida2016().build_law();
    let fy = 3564.0;
    let (mut worst_f, mut worst_par, mut tangent_mismatch) = (0.0_f64, 0.0_f64, 0);
    for r in &rows {
        let (u, f_ml, k_ml, f_par) = (r[0], r[1], r[2], r[3]);
        let (f, k) = h.trial(u);
        h.commit();
        worst_f = worst_f.max((f - f_ml).abs());
        worst_par = worst_par.max((f - f_par).abs());
        if (k - k_ml).abs() > 1e-6 * k_ml.abs().max(1.0) {
            tangent_mismatch += 1;
        }
    }
    eprintln!(
        "trilinear vs OpenSees MultiLinear: max |df| = {worst_f:.3e} N, vs Parallel: {worst_par:.3e} N over {} samples",
        rows.len()
    );
    // Same algorithm (Iwan construction), so agreement to round-off: 1e-9 of the yield force.
    assert!(worst_f < 1e-9 * fy, "max |f - f_MultiLinear| = {worst_f} N");
    assert!(
        worst_par < 1e-9 * fy,
        "max |f - f_Parallel| = {worst_par} N"
    );
    assert_eq!(tangent_mismatch, 0, "tangent differs from OpenSees");
}

fn emulated() -> ShearBuildingSpec {
    ShearBuildingSpec::enokida2016().emulated(&PhysicalSpec::enokida2016())
}

/// Max differences of (x0, x1, v0, v1, drift) between `r` and the OpenSees rows (at their
/// times), relative to each channel's peak.
fn compare(r: &Response, rows: &[Vec<f64>]) -> [f64; 5] {
    let mut diff = [0.0_f64; 5];
    let mut peaks = [0.0_f64; 5];
    for row in rows {
        let k = (row[0] / r.dt).round() as usize;
        let ours = [
            r.x[k][0],
            r.x[k][1],
            r.v[k][0],
            r.v[k][1],
            r.x[k][1] - r.x[k][0],
        ];
        for c in 0..5 {
            diff[c] = diff[c].max((ours[c] - row[c + 1]).abs());
            peaks[c] = peaks[c].max(row[c + 1].abs());
        }
    }
    std::array::from_fn(|c| diff[c] / peaks[c])
}

fn sci(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.2e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn motion() -> Vec<f64> {
    fixture("emulated_motion.csv")
        .iter()
        .map(|r| r[1])
        .collect()
}

#[test]
fn emulated_structure_implicit_newmark_matches_opensees() {
    let rows = fixture("emulated_opensees.csv");
    let ground = motion();
    assert_eq!(ground.len(), 20_001);
    let r = simulate(&emulated(), NewmarkOptions::default(), 1e-3, &ground, None).unwrap();
    let rel = compare(&r, &rows);
    eprintln!(
        "implicit Newmark vs OpenSees Newmark, relative to peaks (x0, x1, v0, v1, drift): {}",
        sci(&rel)
    );
    // Same discrete equations (Newmark ¼-½, same law): the only differences are the
    // convergence tests (displacement increment 1e-12 m in OpenSees, displacement and energy
    // increments relative to the response, 1e-10, here) and round-off. Measured < 3e-12 of the
    // peaks; bound 1e-9.
    for (c, v) in rel.iter().enumerate() {
        assert!(*v < 1e-9, "channel {c}: relative difference {v}");
    }
    // The storey really yields: peak drift beyond d2 = 30 mm.
    let drift = peak(rows.iter().map(|r| r[5]));
    assert!(drift > 0.03, "{drift}");
}

#[test]
fn emulated_structure_cr_matches_opensees() {
    let rows = fixture("emulated_opensees.csv");
    let ground = motion();
    // Explicit schemes and the implicit reference differ by O(Δt²) in displacement: at 1 ms
    // (ω_max Δt = 0.0064) the period error is ~3e-6 and the yield kinks met a step early or late
    // add a little; measured 2-3e-5 of the peaks, bound 1e-4. CR and KR-α advance the velocity
    // explicitly, v_{k+1} = v_k + Δt α1 a_k: their velocity lags by about half a step, an O(Δt)
    // error of ~Δt/2 · a (measured 5.2e-3 of the peak velocity at 1 ms, 2.6e-3 at 0.5 ms), bound
    // 1e-2. Explicit Newmark's velocity is second order (bound 1e-4).
    for (integ, tol_x, tol_v) in [
        (IntegratorSpec::Cr, 1e-4, 1e-2),
        (IntegratorSpec::KrAlpha { rho_inf: 0.8 }, 1e-4, 1e-2),
        (IntegratorSpec::ExplicitNewmark, 1e-4, 1e-4),
        (IntegratorSpec::CentralDifference, 1e-4, 1e-4),
    ] {
        let r = simulate(&emulated(), integ, 1e-3, &ground, None).unwrap();
        let rel = compare(&r, &rows);
        eprintln!(
            "{integ:?} vs OpenSees Newmark (x0, x1, v0, v1, drift): {}",
            sci(&rel)
        );
        for (c, v) in rel.iter().enumerate() {
            let tol = if c == 2 || c == 3 { tol_v } else { tol_x };
            assert!(*v < tol, "{integ:?} channel {c}: relative difference {v}");
        }
    }
}

#[test]
fn kr_alpha_matches_opensees_kralphaexplicit_on_the_linear_structure() {
    let rows = fixture("emulated_linear_kralpha.csv");
    let ground: Vec<f64> = motion().iter().step_by(10).copied().collect();
    let mut spec = emulated();
    spec.storeys[0] = StoreySpec {
        damping: 354.6,
        hysteresis: HysteresisSpec::Linear { k: 158.4e3 },
    };
    let r = simulate(
        &spec,
        IntegratorSpec::KrAlpha { rho_inf: 0.5 },
        1e-2,
        &ground,
        None,
    )
    .unwrap();
    let (mut d, mut p) = (0.0_f64, 0.0_f64);
    for row in &rows {
        let k = (row[0] / 1e-2).round() as usize;
        for j in 0..2 {
            d = d.max((r.x[k][j] - row[j + 1]).abs());
            p = p.max(row[j + 1].abs());
        }
    }
    eprintln!(
        "KR-alpha (rho 0.5, 10 ms) vs OpenSees KRAlphaExplicit: {:.3e} of peak",
        d / p
    );
    // Same scheme on a linear structure: identical up to round-off (OpenSees forms the dense
    // α-matrices with LAPACK; dss applies them through tridiagonal solves). 1e-9 of the peak.
    assert!(d < 1e-9 * p, "max difference {d} m (peak {p} m)");
}
