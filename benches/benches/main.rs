//! All criterion benchmarks of the workspace, one file per area, under one `criterion_main!`.
//!
//! Run: `cargo bench -p benches` (or `cargo bench -p benches -- mlp` for one area).

use criterion::{criterion_group, criterion_main};

mod discriminators;
mod end_to_end;
mod env_steps;
mod locomotion_steps;
mod mlp;
mod peak;
mod trpo_step;

criterion_group!(
    benches,
    mlp::benches,
    env_steps::benches,
    locomotion_steps::benches,
    discriminators::benches,
    trpo_step::benches,
    end_to_end::benches,
    peak::benches
);
criterion_main!(benches);
