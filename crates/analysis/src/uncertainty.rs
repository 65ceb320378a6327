//! Parameter uncertainty: perturbed trials of a test description, reproducibly.
//!
//! Any number of a description (the rig's transfer system, the specimen, the numerical
//! substructure, …) may carry a standard deviation, named by its key path as `--set` names it:
//!
//! ```toml
//! [uncertainty]
//! seed = 123                       # the draws of trial i depend on (seed, i) only
//! "rig.transfer.a3" = 1.3          # σ, in the key's own unit
//! "rig.transfer.beta1" = 3.3
//! "rig.specimen.stiffness" = 50e3
//! ```
//!
//! Trial 0 is the nominal description; trial i ≥ 1 replaces every listed value v by
//! v + σ·z, z ~ N(0, 1), drawn from a ChaCha8 stream seeded by `seed` on stream i (the keys in
//! sorted order): the same (seed, i) gives the same plant on any machine, whatever the other
//! trials and however many run in parallel. Parameters that depend on a drawn one are the
//! caller's: the RTHS benchmark recomputes the specimen's damping c_e = 2ζ_e√(k_e m_e) from
//! the drawn stiffness, as the benchmark does.
//!
//! # Reference
//! C. E. Silva et al. (2020), "Benchmark control problem for real-time hybrid simulation",
//! Mech. Syst. Signal Process. 135, 106381 (normal perturbations of the plant's parameters);
//! D. J. Bernstein, "ChaCha, a variant of Salsa20" (2008) (the generator).

use std::collections::BTreeMap;

use dss::config::{KeyPath, Step, apply_override};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::error::{AnalysisError, Result};

/// Standard deviations of the parameters of a description, by key path, and the seed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Uncertainty {
    /// Seed of the trials' draws.
    pub seed: u64,
    /// σ by key path (sorted).
    pub std: BTreeMap<String, f64>,
}

impl Uncertainty {
    /// Reads an `[uncertainty]` table: `seed` (optional, default 0) and `"key.path" = σ`.
    ///
    /// # Errors
    /// A σ that is not a finite number ≥ 0, or a key that is not a key path, naming it.
    pub fn from_table(table: &toml::Table) -> Result<Self> {
        let mut u = Uncertainty::default();
        for (k, v) in table {
            if k == "seed" {
                u.seed = v.as_integer().filter(|s| *s >= 0).ok_or_else(|| {
                    AnalysisError::option("uncertainty.seed", "must be an integer ≥ 0")
                })? as u64;
                continue;
            }
            KeyPath::parse(k).map_err(|e| AnalysisError::option(format!("uncertainty.{k}"), e))?;
            let s = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .filter(|s| s.is_finite() && *s >= 0.0)
                .ok_or_else(|| {
                    AnalysisError::option(
                        format!("uncertainty.\"{k}\""),
                        "must be a standard deviation: a finite number ≥ 0",
                    )
                })?;
            u.std.insert(k.clone(), s);
        }
        Ok(u)
    }

    /// The values of trial `trial` (none for trial 0, the nominal one): `(key path, value)` in
    /// key order, each the nominal value of `table` plus σ·z.
    ///
    /// # Errors
    /// A key path that does not lead to a number in `table`.
    pub fn draw(&self, table: &toml::Table, trial: u64) -> Result<Vec<(String, f64)>> {
        if trial == 0 {
            return Ok(Vec::new());
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(trial);
        let mut out = Vec::with_capacity(self.std.len());
        for (key, sigma) in &self.std {
            let nominal = number_at(table, key)?;
            let z: f64 = StandardNormal.sample(&mut rng);
            out.push((key.clone(), nominal + sigma * z));
        }
        Ok(out)
    }

    /// `table` with the values of trial `trial` written in (a copy).
    ///
    /// # Errors
    /// As [`draw`](Self::draw).
    pub fn perturbed(&self, table: &toml::Table, trial: u64) -> Result<toml::Table> {
        let mut t = table.clone();
        for (key, v) in self.draw(table, trial)? {
            apply_override(&mut t, &format!("{key}={v:e}"))?;
        }
        Ok(t)
    }
}

/// The number at `key` (a key path) of `table`.
///
/// # Errors
/// [`AnalysisError::Option`] naming the key when it is absent or not a number.
pub fn number_at(table: &toml::Table, key: &str) -> Result<f64> {
    let path = KeyPath::parse(key).map_err(|e| AnalysisError::option(key, e))?;
    let missing = || {
        AnalysisError::option(
            format!("uncertainty.\"{key}\""),
            "names no number of the description (write the nominal value in the description)",
        )
    };
    let mut cur: Option<&toml::Value> = None;
    for (i, step) in path.0.iter().enumerate() {
        cur = match (i, step, cur) {
            (0, Step::Key(k), _) => table.get(k),
            (_, Step::Key(k), Some(toml::Value::Table(t))) => t.get(k),
            (_, Step::Index(j), Some(toml::Value::Array(a))) => a.get(*j),
            _ => None,
        };
        if cur.is_none() {
            return Err(missing());
        }
    }
    match cur {
        Some(toml::Value::Float(f)) => Ok(*f),
        Some(toml::Value::Integer(i)) => Ok(*i as f64),
        _ => Err(missing()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> toml::Table {
        r#"
[rig.transfer]
a3 = 3.3
beta1 = 425.0
[rig.specimen]
stiffness = 1190000
[uncertainty]
seed = 123
"rig.transfer.a3" = 1.3
"rig.transfer.beta1" = 3.3
"rig.specimen.stiffness" = 50e3
"#
        .parse()
        .unwrap()
    }

    #[test]
    fn trials_are_reproducible_and_independent_of_each_other() {
        let t = table();
        let u = Uncertainty::from_table(t["uncertainty"].as_table().unwrap()).unwrap();
        assert!(u.draw(&t, 0).unwrap().is_empty());
        let a = u.draw(&t, 7).unwrap();
        let b = u.draw(&t, 7).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, u.draw(&t, 8).unwrap());
        let p = u.perturbed(&t, 7).unwrap();
        let k = number_at(&p, "rig.specimen.stiffness").unwrap();
        assert_eq!(
            k,
            a.iter()
                .find(|(n, _)| n == "rig.specimen.stiffness")
                .unwrap()
                .1
        );
    }

    /// Over many trials the draws have the stated mean and standard deviation.
    #[test]
    fn draws_have_the_stated_moments() {
        let t = table();
        let u = Uncertainty::from_table(t["uncertainty"].as_table().unwrap()).unwrap();
        let n = 4000;
        let ks: Vec<f64> = (1..=n)
            .map(|i| number_at(&u.perturbed(&t, i).unwrap(), "rig.specimen.stiffness").unwrap())
            .collect();
        let mean = ks.iter().sum::<f64>() / n as f64;
        let sd = dss::criteria::std(ks.iter().copied());
        // Standard errors: 50e3/√4000 = 790 N/m on the mean, ≈ 1.1 % on σ.
        assert!((mean - 1.19e6).abs() < 4.0 * 790.0, "{mean}");
        assert!((sd / 50e3 - 1.0).abs() < 0.045, "{sd}");
    }

    #[test]
    fn a_key_that_is_not_in_the_description_is_named() {
        let t = table();
        let mut u = Uncertainty::from_table(t["uncertainty"].as_table().unwrap()).unwrap();
        u.std.insert("rig.transfer.a4".into(), 1.0);
        let e = u.draw(&t, 1).unwrap_err().to_string();
        assert!(e.contains("rig.transfer.a4"), "{e}");
    }
}
