//! # vibrobot-hybrid
//!
//! The layer of vibrobot that knows no robot: piecewise-smooth dynamical systems with guarded
//! mode switches, and what it takes to integrate them with every event located.
//!
//! * [`model`] — the traits a model implements: [`model::HybridModel`] (vector field, guards,
//!   transitions) and, where modes have closed-form solutions, [`model::ClosedForm`];
//! * [`integrate`] — the event-driven integrator (closed-form segments with certified root
//!   isolation, [`integrate::certified`], or DOP853 with sampled guard location, [`event`])
//!   and Moreau–Jean time-stepping as an independent check;
//! * [`friction`] — set-valued Coulomb friction and its exact small complementarity solver;
//! * [`observe`] — observers that receive a run as it is produced;
//! * [`oscillator`] — the forced, damped linear oscillator in closed form, with the derivative
//!   bounds certified root isolation needs;
//! * [`trig`] — a fast, accurate `sin_cos`.
//!
//! Robots live above this crate (`vibrobot-core`); nothing here names one.
#![warn(missing_docs)]
// Index loops over small fixed-size state arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod event;
pub mod friction;
pub mod integrate;
pub mod math;
pub mod model;
pub mod observe;
pub mod oscillator;
pub mod trig;

#[cfg(test)]
mod test_rng;

pub use error::RunError;
