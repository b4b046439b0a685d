//! Criterion benchmarks for the workspace; see `benches/`. Run them from the
//! workspace root with `cargo bench -p benches`.
