//! Shared helpers for the examples: a small SVG line-chart writer, summary
//! statistics, command-line flags, and the tick harness of the fuzz target.
//!
//! The examples draw what is better seen than read (trajectories, errors,
//! touchdown points) into `./out/*.svg`. A few hundred lines of SVG need no
//! plotting crate, so none is pulled in.

pub mod cli;
pub mod fuzz;
pub mod stats;
pub mod svg;
