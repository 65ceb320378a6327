//! # dss-plot — figures to PNG and SVG
//!
//! Generic plotting for the toolkit's reports: line plots (time histories, spectra), x–y loops
//! (hysteresis), heat maps (stability or error maps over two parameters, with hatched
//! "unstable" cells), Bode plots and root loci. It knows nothing of the domain: the other crates
//! describe a [`Figure`] as plain data and call [`Figure::save`] or [`save_all`].
//!
//! * **Output** — chosen by the file extension: `.png` (plotters' bitmap backend) or `.svg`;
//!   [`save_all`] writes `stem.png` and `stem.svg`. [`Figure::to_svg_string`] returns the SVG text.
//! * **Font** — DejaVu Sans, embedded by the `dejavu` crate and registered with plotters'
//!   ab_glyph renderer on first use ([`font`]); no font file in the repository, no fontconfig.
//! * **Long series** — decimated per pixel column, preserving every column's minimum and
//!   maximum ([`decimate`]); a 4-panel figure with 4 × 40,000 points renders in milliseconds.
//! * **Robustness** — NaN/infinite points are skipped, non-positive values on log axes are
//!   dropped, empty panels are drawn with a note saying so; inconsistent descriptions (a heat map
//!   whose values do not match its cells, a log range starting at 0, a layout too small) are
//!   [`PlotError`]s. Nothing here panics on data.
//! * **Interactive reports** — [`html::Report`]: one self-contained HTML page of figures (as
//!   data, drawn by the project's own canvas code) and Markdown tables, opening from `file://`.
//! * **Checks** — [`inspect::defects`] looks at the rendered pixels and SVG of a figure for broken
//!   traces, text cut off at the edges and axes without units.
//! * **Builders** — [`bode`], [`bode_absolute`], [`time_histories`], [`xy_loops`], [`root_locus`] and
//!   [`HeatMap::into_figure`].

pub mod builders;
pub mod colormap;
pub mod decimate;
pub mod error;
pub mod figure;
pub mod font;
pub mod html;
pub mod inspect;
pub mod logaxis;
pub mod render;

pub use builders::{
    Group, bode, bode_absolute, root_locus, time_histories, unwrap_phase_deg, xy_loops,
};
pub use colormap::{Colormap, PALETTE};
pub use error::{PlotError, Result};
pub use figure::{Cells, Figure, HeatMap, Marker, Panel, Series, SeriesKind};
pub use render::{Format, rgb_pixels, save, save_all};
