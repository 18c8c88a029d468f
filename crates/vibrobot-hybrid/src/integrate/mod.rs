//! Integrators of hybrid models: event-driven (the reference) and Moreau–Jean time-stepping
//! (the independent cross-check).

pub mod certified;
pub mod dop853;
pub mod event_driven;
pub mod moreau_jean;

pub use event_driven::EventDriven;
pub use moreau_jean::MoreauJean;

/// Statistics of one run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunStats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Guard evaluations of closed-form segments.
    pub closed_form_evals: u64,
    /// Mode switches.
    pub events: u64,
    /// Mode intervals (events + 1).
    pub segments: u64,
    /// Whether an observer stopped the run early.
    pub stopped: bool,
    /// Time reached, s.
    pub t_end: f64,
}
