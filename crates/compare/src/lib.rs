//! The ebgail-rs harness as a library: [`cli::run`] is the `compare` command (the binary calls
//! it), [`run_comparison`] the comparison as a typed call (the Python binding's), and the
//! modules below are its parts.
//!
//! `compare --task NAME` runs the paper's comparison on a task (see [`run`]), over a grid of
//! dataset sizes with `--trajectories 1,4,7,10` and over several tasks with `--task a,b` or
//! `--task all` (combined by [`grid`]); the subcommands train experts (a command line over
//! the `experts` crate), merge finished runs ([`report`]), migrate old run files
//! ([`migrate`]), plan a grid ([`plan`], priced by [`cost`]), list the tasks and measure the
//! uniform-random policy.
//!
//! The modules in dependency order: each imports only modules listed before it (`crate::`
//! paths), so no two import each other, directly or through others. Data types come first,
//! the writers of files and tables after them, the command line last.
//! - [`learners`], [`speed`], [`diagnostics`], [`claim`] import none
//! - [`overrides`] imports learners
//! - [`settings`] imports learners
//! - [`run_file`] imports diagnostics, settings, learners
//! - [`checkpoint`] imports diagnostics
//! - [`summary`] imports run_file, settings, speed, learners
//! - [`figure`] imports summary, run_file, learners
//! - [`grid`] imports figure, summary, run_file, settings, speed, learners
//! - [`learner_config`] imports settings, overrides, learners
//! - [`cost`] imports run_file, learners (its tests: settings)
//! - [`plan`] imports checkpoint, claim, cost, learner_config, run_file, settings, overrides, learners
//! - [`run`] imports claim, checkpoint, plan, grid, summary, cost, learner_config, run_file, settings, learners
//! - [`report`] imports grid, summary, learner_config, run_file, settings, learners
//! - [`migrate`] imports report, learner_config, run_file
//! - [`inspect`] imports figure, diagnostics, run_file, learners
//! - [`energy`] imports run, figure, run_file, learners
//! - [`cli`] imports run, plan, report, migrate, inspect, energy, grid, summary, run_file, settings, learners;
//!   its child [`cli::comparison`] (the comparison as a typed call, [`run_comparison`]) runs
//!   the command's own sweep

pub mod checkpoint;
pub mod claim;
pub mod cli;
pub mod cost;
pub mod diagnostics;
pub mod energy;
pub mod figure;
pub mod grid;
pub mod inspect;
pub mod learner_config;
pub mod learners;
pub mod migrate;
pub mod overrides;
pub mod plan;
pub mod report;
pub mod run;
pub mod run_file;
pub mod settings;
pub mod speed;
pub mod summary;

pub use cli::comparison::{Comparison, Tasks, run_comparison};
