//! The ebgail-rs harness as a library: [`cli::run`] is the `compare` command (the binary and
//! the Python binding both call it), and the modules below are its parts.
//!
//! `compare --task NAME` runs the paper's comparison on a task (see [`sweep`]), over a grid of
//! dataset sizes with `--trajectories 1,4,7,10` and over several tasks with `--task a,b` or
//! `--task all` (combined by [`grid`]); the subcommands train experts (a command line over
//! the `experts` crate), merge finished runs ([`report`]), migrate old run files
//! ([`migrate`]), plan a grid ([`cost`]), list the tasks and measure the uniform-random policy.

pub mod cli;
pub mod cost;
pub mod figure;
pub mod grid;
pub mod learners;
pub mod migrate;
pub mod overrides;
pub mod report;
pub mod speed;
pub mod sweep;
