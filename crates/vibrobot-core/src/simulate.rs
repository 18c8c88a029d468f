//! One run of the paper's robot, from parameters to measurements.
//!
//! ```
//! use vibrobot_core::{simulate, Params, RunOptions};
//! let summary = simulate(&Params::default(), &RunOptions::default(), &mut ()).unwrap();
//! // Equation (8) with the paper's input data: the platform drifts backwards (model notes).
//! assert!((summary.x2_end - (-0.0320523)).abs() < 1e-6);
//! ```

use crate::analysis::{steady_window, Measure, Summary};
use crate::error::{Num, ParamError, SimError};
use crate::integrate::{EventDriven, MoreauJean, RunStats};
use crate::model::two_mass::{Mode, TwoMass, DIM};
use crate::observe::Observer;
use crate::params::Params;

/// How to integrate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Event-driven: every mode switch located (the reference method).
    EventDriven(EventDriven),
    /// Moreau–Jean time-stepping with a fixed step.
    TimeStep(MoreauJean),
}

impl Default for Method {
    fn default() -> Self {
        Method::EventDriven(EventDriven::default())
    }
}

/// Options of a run (besides the model parameters).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunOptions {
    /// Integration method.
    pub method: Method,
    /// Whole excitation periods at the end of the run over which the steady speed is measured;
    /// `None`: the last half of the run.
    pub steady_periods: Option<u32>,
}

/// A count for a message: whole below a billion, in scientific notation above.
fn count(x: f64) -> String {
    if x < 1e9 {
        format!("{}", x.ceil())
    } else {
        format!("{x:.3e}")
    }
}

/// The most steps a time-stepping run may take (`t_end/dt`).
pub const MAX_TIME_STEPS: f64 = 1e10;

/// Smallest and largest relative tolerance accepted.
pub const RTOL_RANGE: (f64, f64) = (1e-14, 1e-3);

impl RunOptions {
    /// Check the options against the parameters.
    pub fn validate(&self, p: &Params) -> Result<(), ParamError> {
        match self.method {
            Method::EventDriven(ed) => {
                if !(ed.rtol >= RTOL_RANGE.0 && ed.rtol <= RTOL_RANGE.1) {
                    return Err(ParamError::BadOption {
                        name: "rtol",
                        value: ed.rtol,
                        expected: format!("a number in [{:e}, {:e}]", RTOL_RANGE.0, RTOL_RANGE.1),
                    });
                }
                // Every excitation period takes at least one step (a mode switch, or the step
                // bound of an eighth of a period): a run that cannot fit is refused up front
                // instead of failing at its step limit after minutes.
                let periods = p.t_end / p.period();
                if ed.max_steps == 0 || periods > ed.max_steps as f64 {
                    return Err(ParamError::BadOption {
                        name: "max-steps",
                        value: ed.max_steps as f64,
                        expected: format!(
                            "at least 1, and at least the {} excitation periods of \
                             t_end = {} s (one step each at the very least)",
                            count(periods),
                            Num(p.t_end)
                        ),
                    });
                }
            }
            Method::TimeStep(ts) => {
                if !(ts.dt > 0.0 && ts.dt <= p.t_end) {
                    return Err(ParamError::BadOption {
                        name: "dt",
                        value: ts.dt,
                        expected: format!("a step size in (0, t_end = {}] s", p.t_end),
                    });
                }
                let steps = p.t_end / ts.dt;
                if steps > MAX_TIME_STEPS {
                    return Err(ParamError::BadOption {
                        name: "dt",
                        value: ts.dt,
                        expected: format!(
                            "a step size of at least t_end/{MAX_TIME_STEPS:e} = {} s \
                             (this one takes {} steps)",
                            Num(p.t_end / MAX_TIME_STEPS),
                            count(steps)
                        ),
                    });
                }
            }
        }
        if let Err(available) = steady_window(0.0, p.t_end, p.period(), self.steady_periods) {
            let expected = if available == 0 {
                format!(
                    "none: the run (t_end = {} s) holds no whole excitation period ({:.6} s); \
                     lengthen t_end or leave it out",
                    Num(p.t_end),
                    p.period()
                )
            } else {
                format!("a whole number of periods in 1..={available} (the run holds {available} excitation periods)")
            };
            return Err(ParamError::BadOption {
                name: "steady-periods",
                value: self.steady_periods.unwrap_or(0) as f64,
                expected,
            });
        }
        Ok(())
    }
}

/// Simulate the robot with `params`, measuring the run and also reporting it to `observer`
/// (pass `&mut ()` to observe nothing).
pub fn simulate<O: Observer<DIM, Mode>>(
    params: &Params,
    options: &RunOptions,
    observer: &mut O,
) -> Result<Summary, SimError> {
    simulate_with_stats(params, options, observer).map(|(s, _)| s)
}

/// As [`simulate`], also returning the integrator's statistics.
pub fn simulate_with_stats<O: Observer<DIM, Mode>>(
    params: &Params,
    options: &RunOptions,
    observer: &mut O,
) -> Result<(Summary, RunStats), SimError> {
    // The options before the clock's resolution: a run far too long for its step budget is
    // refused for that (`max-steps`, `dt`), not for springs its clock cannot resolve.
    params.validate_fields()?;
    options.validate(params)?;
    params.check_resolution()?;
    let model = TwoMass::new(params);
    let (window_start, periods) =
        steady_window(0.0, params.t_end, params.period(), options.steady_periods)
            .expect("validated");
    let mut measure = Measure::new(&model, window_start, periods);
    let x0 = model.initial_state();
    let mut both = (&mut measure, observer);
    let (stats, _, _) = match options.method {
        Method::EventDriven(ed) => ed.run_closed_form(&model, 0.0, x0, params.t_end, &mut both)?,
        Method::TimeStep(mj) => mj.run(&model, 0.0, x0, params.t_end, &mut both)?,
    };
    Ok((measure.summary().expect("finish was called"), stats))
}
