//! Uncertainty on a coefficient of a general linear rig model (`[rig.transfer] model = "linear"`,
//! examples/linear-rig.toml): `"rig.transfer.den[1]"` (the actuator's `s + c_h K_ce` = s + 175)
//! is drawn per trial, written into the description, and the perturbed description's actuator
//! is the closed form `F/w = N_w/(s + den₁)` with the drawn coefficient.

use std::path::Path;

use dss::TestConfig;
use dss_analysis::uncertainty::Uncertainty;
use dss_rig::TransferSpec;
use num_complex::Complex64;

#[test]
fn a_linear_rig_coefficient_is_drawn_and_reaches_the_actuator_model() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/linear-rig.toml");
    let cfg = TestConfig::load(&path, &[]).unwrap();
    let table = toml::Table::try_from(&cfg).unwrap();
    let sigma = 10.0;
    let mut ut = toml::Table::new();
    ut.insert("seed".into(), toml::Value::Integer(11));
    ut.insert("rig.transfer.den[1]".into(), toml::Value::Float(sigma));
    let u = Uncertainty::from_table(&ut).unwrap();
    let nw = 1.49252775e9;
    let mut drawn = Vec::new();
    for trial in 1..=4 {
        let d = u.draw(&table, trial).unwrap();
        assert_eq!(d.len(), 1);
        let (key, v) = &d[0];
        assert_eq!(key, "rig.transfer.den[1]");
        assert!(
            (v - 175.0).abs() < 6.0 * sigma && *v != 175.0,
            "trial {trial}: {v}"
        );
        // The same (seed, trial) draws the same value.
        assert_eq!(u.draw(&table, trial).unwrap()[0].1, *v);
        let t = u.perturbed(&table, trial).unwrap();
        let text = toml::to_string(&t).unwrap();
        let p = TestConfig::from_toml(&text, "perturbed", &cfg.base_dir, &[]).unwrap();
        let TransferSpec::Linear(l) = &p.rig.transfer else {
            panic!(
                "the perturbed rig is not the linear model: {:?}",
                p.rig.transfer
            )
        };
        let act = l.actuator("rig.transfer").unwrap();
        for w in [1.0, 60.0, 400.0] {
            let s = Complex64::new(0.0, w);
            let h = act.eval(s)[(0, 0)];
            let want = nw / (s + *v);
            assert!(
                (h - want).norm() < 1e-9 * want.norm(),
                "trial {trial}, {w} rad/s: {h} vs {want}"
            );
        }
        drawn.push(*v);
    }
    // The trials differ from each other (independent draws).
    drawn.sort_by(f64::total_cmp);
    drawn.dedup();
    assert_eq!(drawn.len(), 4, "{drawn:?}");
}
