//! The channel schema: the one definition of the channels of a test, their names (units as
//! suffixes), units, kinds, and which of them a scheme computes.
//!
//! The engine's row ([`Stepper::sample`](super::Stepper::sample)) and the in-memory
//! [`Record`](super::Record) hold every channel of [`FIXED_CHANNELS`] and the per-DOF and
//! per-storey channels ([`row_names`]). The files hold the channels the test computes
//! ([`Schema::for_test`]): σ and σ̈ only for NLSC in block form, `x_p_true_m` and `f_p_true_N`
//! only with a rig that reports the truth (the virtual rig; a real rig only when it sends them).
//! A channel that a test does not compute is absent from its CSV rather than a column of NaN.
//! Every writer (`timeseries.csv` of `dss simulate` and `dss run`, `.npy`) and reader goes through
//! [`Schema`]; `docs/outputs.md` lists the channels.

use super::record::Layout;
use crate::config::{NlscForm, Scheme};

/// How a channel's values are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A sample instant `k·T` (s), written as the exact decimal of `k` times the sample time.
    Time,
    /// A real number (shortest round-trip decimal).
    Real,
    /// An integer (flags, counters).
    Integer,
}

/// What a channel needs to be computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Needs {
    /// Every test computes it.
    Always,
    /// Only NLSC in block form computes the nonlinear signal σ and σ̈.
    Sigma,
    /// Only a rig that reports the true (noise-free) values.
    Truth,
}

/// One fixed channel of a test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channel {
    /// Name with the unit as suffix (`f_p_N`).
    pub name: &'static str,
    /// Unit (`-` for flags).
    pub unit: &'static str,
    /// How it is written.
    pub kind: Kind,
    /// Who computes it.
    pub needs: Needs,
    /// What it is.
    pub doc: &'static str,
}

const fn c(
    name: &'static str,
    unit: &'static str,
    kind: Kind,
    needs: Needs,
    doc: &'static str,
) -> Channel {
    Channel {
        name,
        unit,
        kind,
        needs,
        doc,
    }
}

/// The fixed channels of a test, in the order of the engine's row.
pub const FIXED_CHANNELS: [Channel; 14] = [
    c("t_s", "s", Kind::Time, Needs::Always, "time of the sample"),
    c(
        "ground_acc_m_s2",
        "m/s²",
        Kind::Real,
        Needs::Always,
        "ground acceleration",
    ),
    c(
        "x_n_m",
        "m",
        Kind::Real,
        Needs::Always,
        "numerical interface displacement x_n",
    ),
    c(
        "v_n_m_s",
        "m/s",
        Kind::Real,
        Needs::Always,
        "numerical interface velocity",
    ),
    c(
        "a_n_m_s2",
        "m/s²",
        Kind::Real,
        Needs::Always,
        "numerical interface acceleration",
    ),
    c(
        "x_p_m",
        "m",
        Kind::Real,
        Needs::Always,
        "measured physical displacement x_p",
    ),
    c(
        "f_p_N",
        "N",
        Kind::Real,
        Needs::Always,
        "measured interface force f_p",
    ),
    c("u_m", "m", Kind::Real, Needs::Always, "actuator command u"),
    c(
        "e_m",
        "m",
        Kind::Real,
        Needs::Always,
        "synchronisation error e = x_n − x_p",
    ),
    c(
        "sigma_m",
        "m",
        Kind::Real,
        Needs::Sigma,
        "nonlinear signal σ (NLSC block form)",
    ),
    c(
        "sigma_dd_m_s2",
        "m/s²",
        Kind::Real,
        Needs::Sigma,
        "σ̈ (NLSC block form)",
    ),
    c(
        "x_p_true_m",
        "m",
        Kind::Real,
        Needs::Truth,
        "true (noise-free) physical displacement",
    ),
    c(
        "f_p_true_N",
        "N",
        Kind::Real,
        Needs::Truth,
        "true (noise-free) interface force",
    ),
    c(
        "rig_status",
        "-",
        Kind::Integer,
        Needs::Always,
        "the rig's status flags (bits: docs/outputs.md)",
    ),
];

/// Names of the fixed channels, in order.
pub const FIXED: [&str; FIXED_CHANNELS.len()] = {
    let mut names = [""; FIXED_CHANNELS.len()];
    let mut i = 0;
    while i < names.len() {
        names[i] = FIXED_CHANNELS[i].name;
        i += 1;
    }
    names
};

/// Every channel of the engine's row: the fixed ones, then `x_<j>_m` and `a_<j>_m_s2` for every
/// numerical DOF, then `drift_<j>_m` and `storey_force_<j>_N` for every storey.
pub fn row_names(layout: Layout) -> Vec<String> {
    let mut names: Vec<String> = FIXED.iter().map(|s| s.to_string()).collect();
    names.extend((0..layout.dofs).map(|j| format!("x_{j}_m")));
    names.extend((0..layout.dofs).map(|j| format!("a_{j}_m_s2")));
    names.extend((0..layout.storeys).map(|j| format!("drift_{j}_m")));
    names.extend((0..layout.storeys).map(|j| format!("storey_force_{j}_N")));
    names
}

/// Which of the optional channels a test computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Computed {
    /// σ and σ̈ (NLSC in block form).
    pub sigma: bool,
    /// The rig reports the truth (`x_p_true_m`, `f_p_true_N`).
    pub truth: bool,
}

impl Computed {
    /// What a test of `scheme` (NLSC in `form`) computes, with or without the rig's truth.
    pub fn of(scheme: Scheme, form: NlscForm, truth: bool) -> Self {
        Self {
            sigma: scheme == Scheme::Nlsc && form == NlscForm::Block,
            truth,
        }
    }

    /// Every channel.
    pub fn all() -> Self {
        Self {
            sigma: true,
            truth: true,
        }
    }

    fn has(&self, needs: Needs) -> bool {
        match needs {
            Needs::Always => true,
            Needs::Sigma => self.sigma,
            Needs::Truth => self.truth,
        }
    }
}

/// One column of a file: its name (with unit), how it is written, and where its values are in
/// the row handed to the writer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    /// Name with the unit as suffix.
    pub name: String,
    /// How it is written.
    pub kind: Kind,
    /// Index of its value in the row.
    pub source: usize,
}

/// The columns of a file, each taken from a row of values (the engine's row, and whatever a
/// writer appends to it), the sample time that times are written with, and the significant
/// digits of its reals (`None`: the shortest round-trip decimal, the default).
#[derive(Debug, Clone, PartialEq)]
pub struct Schema {
    columns: Vec<Column>,
    sample_time: f64,
    digits: Option<u8>,
}

impl Schema {
    /// No columns yet; times are multiples of `sample_time` (s).
    pub fn new(sample_time: f64) -> Self {
        Self {
            columns: Vec::new(),
            sample_time,
            digits: None,
        }
    }

    /// The same columns, their reals written with `digits` significant digits
    /// ([`crate::digits`]; `None`: the shortest round-trip decimal). Times and integers are
    /// written as before.
    pub fn with_digits(mut self, digits: Option<u8>) -> Self {
        self.digits = digits;
        self
    }

    /// The significant digits of the reals (`None`: shortest round-trip).
    pub fn digits(&self) -> Option<u8> {
        self.digits
    }

    /// The columns of a test's `timeseries.csv`: the channels of the engine's row (in its order)
    /// that the test computes.
    pub fn for_test(layout: Layout, computed: Computed, sample_time: f64) -> Self {
        let mut s = Self::new(sample_time);
        for (i, ch) in FIXED_CHANNELS.iter().enumerate() {
            if computed.has(ch.needs) {
                s.push(ch.name, ch.kind, i);
            }
        }
        for (i, name) in row_names(layout).into_iter().enumerate().skip(FIXED.len()) {
            s.push(name, Kind::Real, i);
        }
        s
    }

    /// Append a column whose value is at `source` in the row.
    pub fn push(&mut self, name: impl Into<String>, kind: Kind, source: usize) {
        self.columns.push(Column {
            name: name.into(),
            kind,
            source,
        });
    }

    /// The columns.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Column names, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.columns.iter().map(|c| c.name.as_str())
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        self.columns.len()
    }

    /// No columns.
    pub fn is_empty(&self) -> bool {
        self.columns.is_empty()
    }

    /// The shortest row the columns read from.
    pub fn row_width(&self) -> usize {
        self.columns.iter().map(|c| c.source + 1).max().unwrap_or(0)
    }

    /// Sample time (s) the times are multiples of.
    pub fn sample_time(&self) -> f64 {
        self.sample_time
    }

    /// Index of the column named `name`.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lsc_has_no_sigma_and_a_real_rig_no_truth() {
        let layout = Layout {
            dofs: 2,
            storeys: 1,
        };
        let all = Schema::for_test(layout, Computed::all(), 1e-3);
        assert_eq!(all.len(), row_names(layout).len());
        assert!(all.names().eq(row_names(layout).iter().map(String::as_str)));
        let lsc = Schema::for_test(
            layout,
            Computed::of(Scheme::Lsc, NlscForm::Block, false),
            1e-3,
        );
        assert_eq!(lsc.len(), all.len() - 4);
        assert!(lsc.position("sigma_m").is_none() && lsc.position("x_p_true_m").is_none());
        assert_eq!(
            lsc.columns()[lsc.position("rig_status").unwrap()].source,
            13
        );
        let nlsc = Computed::of(Scheme::Nlsc, NlscForm::Reduced, true);
        assert!(!nlsc.sigma && nlsc.truth);
        assert!(Computed::of(Scheme::Nlsc, NlscForm::Block, true).sigma);
    }
}
