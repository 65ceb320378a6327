//! The record of a test: every channel of every sample, preallocated, with units in the names.

use std::io::Write;

use super::schema::{Kind, Schema};

/// Column-oriented record of a test. Columns are allocated for the whole test before it starts,
/// so recording a sample never allocates.
#[derive(Debug, Clone, Default)]
pub struct Record {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    layout: Option<Layout>,
}

/// Indices of the fixed channels in a [`Record`] made by [`Record::for_test`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Number of numerical DOFs.
    pub dofs: usize,
    /// Number of storeys (elements) reported by the numerical substructure.
    pub storeys: usize,
}

pub use super::schema::FIXED;

/// Channel indices of the fixed channels.
pub mod ch {
    /// t (s)
    pub const T: usize = 0;
    /// ground acceleration (m/s²)
    pub const GROUND_ACC: usize = 1;
    /// interface displacement x_n (m)
    pub const X_N: usize = 2;
    /// interface velocity (m/s)
    pub const V_N: usize = 3;
    /// interface acceleration (m/s²)
    pub const A_N: usize = 4;
    /// measured x_p (m)
    pub const X_P: usize = 5;
    /// measured f_p (N)
    pub const F_P: usize = 6;
    /// command u (m)
    pub const U: usize = 7;
    /// error e = x_n − x_p (m)
    pub const E: usize = 8;
    /// nonlinear signal σ (m)
    pub const SIGMA: usize = 9;
    /// σ̈ (m/s²)
    pub const SIGMA_DD: usize = 10;
    /// true x_p (m)
    pub const X_P_TRUE: usize = 11;
    /// true f_p (N)
    pub const F_P_TRUE: usize = 12;
    /// rig status flags
    pub const STATUS: usize = 13;
}

impl Record {
    /// Empty record with the given channel names.
    pub fn new(names: Vec<String>, capacity: usize) -> Self {
        let columns = names.iter().map(|_| Vec::with_capacity(capacity)).collect();
        Self {
            names,
            columns,
            layout: None,
        }
    }

    /// The channels of a substructured test, in the order of the engine's row
    /// ([`schema::row_names`](super::schema::row_names)): the fixed ones, then `x_<j>_m` and
    /// `a_<j>_m_s2` for every numerical DOF, then `drift_<j>_m` and `storey_force_<j>_N` for every
    /// storey.
    pub fn for_test(layout: Layout, capacity: usize) -> Self {
        Self {
            layout: Some(layout),
            ..Self::new(super::schema::row_names(layout), capacity)
        }
    }

    /// The test's layout, for a record made by [`for_test`](Self::for_test).
    pub fn layout(&self) -> Option<Layout> {
        self.layout
    }

    /// Channel names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of samples recorded.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// No samples yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A channel by index.
    pub fn column(&self, i: usize) -> &[f64] {
        &self.columns[i]
    }

    /// A channel by name.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// The channels, in the order of [`names`](Self::names), given away without a copy (for
    /// callers that hand the samples on, such as the Python package's numpy arrays).
    pub fn into_columns(self) -> Vec<Vec<f64>> {
        self.columns
    }

    /// Index of a channel by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Append one sample; `values` in channel order (missing trailing values are NaN).
    pub fn push(&mut self, values: impl IntoIterator<Item = f64>) {
        let mut it = values.into_iter();
        for col in &mut self.columns {
            col.push(it.next().unwrap_or(f64::NAN));
        }
    }

    /// Number of channels.
    pub fn width(&self) -> usize {
        self.names.len()
    }

    /// Append one sample given as a row in channel order (missing trailing values are NaN, extra
    /// ones ignored). Allocation-free while the record holds fewer samples than the capacity it
    /// was made with.
    pub fn push_row(&mut self, row: &[f64]) {
        for (i, col) in self.columns.iter_mut().enumerate() {
            col.push(row.get(i).copied().unwrap_or(f64::NAN));
        }
    }

    /// Write the columns of `schema` as CSV ([`crate::table`]: header = names with units, one
    /// row per sample), with `extra(k)` appended to sample k's row (the values of the columns
    /// whose source is at or beyond [`width`](Self::width), in order; empty: none).
    pub fn write_csv<W: Write>(
        &self,
        schema: &Schema,
        w: W,
        extra: &mut dyn FnMut(usize, &mut [f64]),
    ) -> std::io::Result<W> {
        let mut out = crate::table::for_schema(w, schema)?;
        let width = self.width();
        let mut appended = vec![0.0; schema.row_width().saturating_sub(width)];
        // Each column's values and kind, looked up once.
        let columns: Vec<(Option<&[f64]>, usize, Kind)> = schema
            .columns()
            .iter()
            .map(|c| match self.columns.get(c.source) {
                Some(col) => (Some(col.as_slice()), 0, c.kind),
                None => (None, c.source - width, c.kind),
            })
            .collect();
        for k in 0..self.len() {
            extra(k, &mut appended);
            for &(col, j, kind) in &columns {
                let v = match col {
                    Some(col) => col[k],
                    None => appended[j],
                };
                out.value(v, kind)?;
            }
            out.end_row()?;
        }
        out.into_inner()
    }
}

/// Where the engine puts the rows of a test ([`run_into`](super::run_into)): a [`Record`] keeps
/// every channel, a [`metrics::Streaming`](super::metrics::Streaming) accumulator only the
/// evaluation criteria.
pub trait RowSink {
    /// Take one sample's row (the engine's row layout, [`Record::for_test`]). Must not allocate
    /// while the test runs within the capacity it was made for.
    fn push_row(&mut self, row: &[f64]);
}

impl RowSink for Record {
    fn push_row(&mut self, row: &[f64]) {
        Record::push_row(self, row);
    }
}
