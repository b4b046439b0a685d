//! Shared helpers for the examples: Monte Carlo campaigns and their JSON
//! reports, a small SVG chart writer, summary statistics, and the tick
//! harness of the fuzz target.
//!
//! The examples draw what is better seen than read (trajectories, errors,
//! touchdown points) into `./out/*.svg`.

pub mod campaign;
pub mod fuzz;
pub mod stats;
pub mod svg;
