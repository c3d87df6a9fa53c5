//! # pmabc-report
//!
//! The output side of `pmabc reproduce`: figures 3-11 of the paper as PNG and SVG (plotters
//! with an embedded font, so no system font library is needed), `claims.json` and
//! `report.md`, all computed from one [`pmabc_sim::study::Study`].
#![deny(missing_docs)]

pub mod beyond;
pub mod figures;
pub mod plot;
pub mod report;
