//! Why a run of a hybrid model stopped short: where (t, mode) and why.

use thiserror::Error;

/// A run that could not be completed: where (t, mode) and why.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RunError {
    /// Events accumulate at a point in time (Zeno behaviour or chattering).
    #[error("Zeno behaviour: {count} events within {span:.3e} s at t = {t:.12} s in mode {mode}")]
    Zeno {
        /// Time at which the accumulation was detected, s.
        t: f64,
        /// Mode the system was in.
        mode: String,
        /// Number of events in the accumulation.
        count: usize,
        /// Time spanned by those events, s.
        span: f64,
    },
    /// The step size became too small to make progress.
    #[error("step size underflow: h = {h:.3e} s at t = {t:.12} s in mode {mode}")]
    StepUnderflow {
        /// Time, s.
        t: f64,
        /// Step size that was rejected, s.
        h: f64,
        /// Mode the system was in.
        mode: String,
    },
    /// The run needed more steps than allowed.
    #[error("step limit of {limit} reached at t = {t:.12} s in mode {mode}")]
    StepLimit {
        /// Time reached, s.
        t: f64,
        /// The limit.
        limit: u64,
        /// Mode the system was in.
        mode: String,
    },
    /// The run entered a mode the model does not describe (a body lifting off the ground, an
    /// armature striking its magnet): reported where it happens, never run through.
    #[error("{what} at t = {t:.12} s in mode {mode}: the model does not describe what follows")]
    Outside {
        /// Time, s.
        t: f64,
        /// The mode the system was in before.
        mode: String,
        /// What happened.
        what: &'static str,
    },
    /// The state stopped being finite.
    #[error("state became non-finite at t = {t:.12} s in mode {mode}")]
    NonFinite {
        /// Time, s.
        t: f64,
        /// Mode the system was in.
        mode: String,
    },
    /// A measurement of a finished run is not finite while its state is: its sums or squares
    /// outgrew a double (a motion grown without bound).
    #[error(
        "the measurement `{name}` is not finite at the end of the run (t = {t:.12} s, mode \
         {mode}): the motion's values outgrew a double"
    )]
    MeasurementNotFinite {
        /// The measurement's name.
        name: &'static str,
        /// The run's end, s.
        t: f64,
        /// Its mode there.
        mode: String,
    },
}
