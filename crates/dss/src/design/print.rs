//! What `dss design` prints: every transfer function in the paper's form, and the runtime filters.

use dss_lti::{Continuous, Zpk};
use serde_json::{Value, json};

use super::{Design, DiscreteDesign, PaperForm};

fn poly_json(z: &Zpk<Continuous>) -> Value {
    let p = PaperForm::of(z);
    json!({ "num": p.num, "den": p.den })
}

fn roots_json(r: &[num_complex::Complex64]) -> Value {
    Value::Array(r.iter().map(|z| json!([z.re, z.im])).collect())
}

/// The design as one JSON object: `G0 … K_r` as `{num, den}` (descending powers, `den[0] == 1`),
/// their poles and zeros, the parameters, and under `discrete` each runtime filter's second-order
/// sections in scipy's layout `[b0, b1, b2, 1, a1, a2]` (gain folded into the first section).
pub fn design_json(d: &Design, dd: &DiscreteDesign) -> Value {
    let mut tfs = serde_json::Map::new();
    let mut pz = serde_json::Map::new();
    for (name, z) in d.named() {
        tfs.insert(name.to_string(), poly_json(z));
        pz.insert(
            name.to_string(),
            json!({ "poles": roots_json(z.poles()), "zeros": roots_json(z.zeros()), "gain": z.gain(),
                    "relative_degree": z.relative_degree() }),
        );
    }
    let sos = |f: &dss_lti::SosFilter| json!({ "sos": f.sections() });
    let mut obj = tfs;
    obj.insert(
        "parameters".to_string(),
        json!({
            "a_per_s": d.a, "beta_per_s": d.beta, "b_per_s": d.b,
            "properness_stages": d.properness_stages, "properness_corner_rad_s": d.properness_corner,
        }),
    );
    obj.insert(
        "reduced_nlsc".to_string(),
        json!({
            "feedforward_gains_x_v_a": d.reduced.feedforward.derivative_gains,
            "feedforward_remainder": d.reduced.feedforward.remainder.as_ref().map(poly_json),
            "K_r": poly_json(&d.reduced.k_r),
        }),
    );
    obj.insert(
        "interface_model".to_string(),
        serde_json::to_value(&d.interface_model).unwrap_or(Value::Null),
    );
    obj.insert("poles_zeros".to_string(), Value::Object(pz));
    obj.insert(
        "discrete".to_string(),
        json!({
            "sample_time_s": dd.ts,
            "method": "tustin, pole by pole",
            "K_dd": sos(&dd.k_dd),
            "K_e": sos(&dd.k_e),
            "K_sigma_dd": sos(&dd.k_sigma_dd),
            "K_r": sos(&dd.k_r),
        }),
    );
    Value::Object(obj)
}

/// The design as text, in the paper's printed form with `digits` significant digits.
pub fn design_text(d: &Design, dd: &DiscreteDesign, digits: usize) -> String {
    let mut out = String::new();
    let line = |out: &mut String, name: &str, what: &str, z: &Zpk<Continuous>| {
        out.push_str(&format!(
            "{name:<11} = {}\n{:14}{what}\n",
            PaperForm::of(z).pretty(digits),
            ""
        ));
    };
    out.push_str(&format!(
        "DSS design (a = {} 1/s, β = {} 1/s, b = {} 1/s{})\n\n",
        super::sig(d.a, 6),
        super::sig(d.beta, 6),
        super::sig(d.b, 6),
        if d.properness_stages > 0 {
            format!(
                ", {} properness stage(s) at {} rad/s",
                d.properness_stages,
                super::sig(d.properness_corner, 4)
            )
        } else {
            String::new()
        }
    ));
    if let super::InterfaceModel::Reduced(r) = &d.interface_model {
        out.push_str(&format!(
            "Numerical model reduced for the design: {} DOF -> {} modes (up to {} Hz) + {} Ritz \
             vector(s), {} states; error up to {} Hz: Gn {}, G1 {} (allowed {})\n\n",
            r.dofs,
            r.modes,
            super::sig(r.highest_mode_hz, 4),
            r.ritz_vectors,
            r.states,
            super::sig(r.max_frequency_hz, 4),
            super::sig(r.error_g_n, 3),
            super::sig(r.error_g1, 3),
            super::sig(r.tolerance, 3)
        ));
    }
    out.push_str("Linear models (eq. 17):\n");
    line(&mut out, "G1", "ground acceleration → x_n", &d.g1);
    line(
        &mut out,
        "G0",
        "u → x_n through the physical model (Gn Gp Gts)",
        &d.g0,
    );
    line(&mut out, "G2", "u → x_p (transfer system)", &d.g2);
    line(&mut out, "Gu", "G0 + G2", &d.gu);
    out.push_str("\nControllers (eqs. 9, 10, 18):\n");
    line(
        &mut out,
        "K_dd",
        "on the ground acceleration (LSC, NLSC)",
        &d.k_dd,
    );
    line(
        &mut out,
        "K_e",
        "on the error e = x_n − x_p (LSC, NLSC)",
        &d.k_e,
    );
    line(&mut out, "K_sigma_dd", "on σ̈ (NLSC, eq. 18)", &d.k_sigma_dd);
    line(
        &mut out,
        "K_sigma",
        "on σ (NLSC, eq. 9; improper)",
        &d.k_sigma,
    );
    out.push_str("\nReduced NLSC: u = G2⁻¹·[x_n + β(s+b)/s²·e]\n");
    let [q0, q1, q2] = d.reduced.feedforward.derivative_gains;
    out.push_str(&format!(
        "  feed-forward G2⁻¹·x_n = {}·x_n + {}·ẋ_n + {}·ẍ_n{}\n",
        super::sig(q0, 6),
        super::sig(q1, 6),
        super::sig(q2, 6),
        if d.reduced.feedforward.remainder.is_some() {
            " + remainder filter"
        } else {
            ""
        }
    ));
    line(&mut out, "K_r", "on e: G2⁻¹·β(s+b)/s²", &d.reduced.k_r);
    out.push_str(&format!(
        "\nRuntime filters at T = {} s (Tustin, pole by pole, second-order sections):\n",
        dd.ts
    ));
    for (name, f) in [
        ("K_dd", &dd.k_dd),
        ("K_e", &dd.k_e),
        ("K_sigma_dd", &dd.k_sigma_dd),
        ("K_r", &dd.k_r),
    ] {
        out.push_str(&format!("  {name}:\n"));
        for s in f.sections() {
            out.push_str(&format!(
                "    [{:+.12e}, {:+.12e}, {:+.12e}, 1, {:+.12e}, {:+.12e}]\n",
                s[0], s[1], s[2], s[4], s[5]
            ));
        }
    }
    out
}
