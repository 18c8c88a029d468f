//! # vibrobot-core
//!
//! Simulation, analysis and design of vibration-driven vibro-impact mobile robots, over the
//! hybrid-system layer `vibrobot-hybrid` (which knows no robot). Layers, each using only those
//! below it:
//!
//! * [`robots`] — the library's robots, each in a folder of its own, listed in
//!   [`robots::ROBOTS`] and chosen by name: `paper` (the two-mass robot of Korendiy 2018, the
//!   default) and `two-sided` (the same with a rear stop);
//! * [`robot`] — the interface every robot offers: its parameter table ([`params`]), checks,
//!   trajectory columns and one run;
//! * [`run`](mod@run) — one run of any robot: options, a drive that may change in time
//!   ([`run::schedule`]), the measurements ([`run::measure`]) and the recording
//!   ([`run::record`]), all through one pipeline;
//! * [`study`] — many runs: sweeps, optimization, speed control;
//! * [`report`] — what a run or a study tells its caller, built once for every front end.
//!
//! ```
//! use vibrobot_core::{simulate, Params, RunOptions};
//! let mut p = Params::of("two-sided").unwrap();
//! p.set("omega", 50.0).unwrap();
//! let s = simulate(&p, &RunOptions::default()).unwrap();
//! println!("mean speed {:.4} m/s, {} impacts", s.mean_speed, s.impacts);
//! ```
#![warn(missing_docs)]
// Index loops over small fixed-size state arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod params;
pub mod report;
pub mod robot;
pub mod robots;
pub mod run;
pub mod steady;
pub mod study;

pub use error::{ParamError, SimError};
pub use robot::{Params, Robot, StepLimit, Stiffest, Words};
pub use robots::{run, simulate, simulate_measuring, simulate_with_stats};
pub use run::measure::{MeasureSet, Summary, Value};
pub use run::{Method, RunOptions, RunOutput, RunRequest};
/// The hybrid-system layer this crate is built on.
pub use vibrobot_hybrid as hybrid;

/// The README's Rust examples, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeDoctests;
