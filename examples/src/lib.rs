//! Shared helpers for the examples: a small SVG line-chart writer.
//!
//! The examples draw what is better seen than read (trajectories, errors,
//! touchdown points) into `./out/*.svg`. A few hundred lines of SVG need no
//! plotting crate, so none is pulled in.

pub mod stats;
pub mod svg;
