//! Run options the robot tests share.

use vibrobot_core::hybrid::integrate::{EventDriven, MoreauJean};
use vibrobot_core::{Method, RunOptions};

/// Event-driven with numeric (DOP853) segments only, at `rtol`.
pub fn adaptive(rtol: f64) -> RunOptions {
    RunOptions {
        method: Method::EventDriven(EventDriven {
            rtol,
            closed_form: false,
            ..EventDriven::default()
        }),
        steady_periods: None,
    }
}

/// Moreau–Jean time-stepping with the step `dt`.
pub fn timestep(dt: f64) -> RunOptions {
    RunOptions {
        method: Method::TimeStep(MoreauJean { dt }),
        steady_periods: None,
    }
}
