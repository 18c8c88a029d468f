//! # vibrobot-core
//!
//! Event-driven simulation of vibration-driven vibro-impact mobile robots: the two-mass robot
//! of Korendiy (2018) with exact set-valued Coulomb friction on both contacts, the restricting
//! spring's engagement and every stick–slip transition located as events.
//!
//! The road from parameters to numbers:
//!
//! * [`params`] — the validated parameter set, with the table of keys, meanings and units;
//! * [`model`] — robot models as hybrid systems ([`model::two_mass`] is the paper's robot);
//! * [`friction`] — set-valued Coulomb friction and its exact small complementarity solver;
//! * [`integrate`] — the event-driven integrator (closed-form segments via [`analytic`], or
//!   DOP853 with [`event`] location) and Moreau–Jean
//!   time-stepping as an independent check;
//! * [`observe`] — observers that receive the run as it is produced;
//! * [`analysis`] — the measurements (speeds, impacts, stroke, energy balance);
//! * [`simulate()`] — one call from parameters to a [`Summary`];
//! * [`sweep`] — grids over any parameters, evaluated point by point;
//! * [`schedule`] — a drive whose amplitude and frequency change in time;
//! * [`optimise`] — the best parameters in a box under constraints;
//! * [`control`] — the drive `(F, ω)` for a target speed, from a speed map.
//!
//! ```
//! use vibrobot_core::{simulate, Params, RunOptions};
//! let mut p = Params::default();
//! p.set("omega", 50.0).unwrap();
//! let s = simulate(&p, &RunOptions::default(), &mut ()).unwrap();
//! println!("mean speed {:.4} m/s, {} impacts", s.mean_speed, s.impacts);
//! ```
#![warn(missing_docs)]
// Index loops over small fixed-size state arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod analytic;
pub mod control;
pub mod error;
pub mod event;
pub mod friction;
pub mod integrate;
pub mod model;
pub mod observe;
pub mod optimise;
pub mod params;
pub mod record;
pub mod schedule;
pub mod simulate;
pub mod sweep;
pub mod trig;

#[cfg(test)]
mod test_rng;

pub use analysis::{Summary, Value};
pub use error::{ParamError, SimError};
pub use params::Params;
pub use simulate::{simulate, simulate_with_stats, Method, RunOptions};

/// The README's Rust examples, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeDoctests;
