//! Studies: many runs of one robot, over the robot interface only.
//!
//! * [`sweep`] — grids over any parameters, evaluated point by point (one [`sweep::Axis`]
//!   type for every grid, the speed map's included);
//! * [`optimize`] — the best parameters in a box under constraints (a search over any batch
//!   evaluator, and the robot as a problem);
//! * [`control`] — the drive `(F, ω)` for a target speed, from a speed map.

pub mod control;
pub mod optimize;
pub mod sweep;

use crate::error::ParamError;

/// The most worker threads a study may be given.
pub const MAX_THREADS: usize = 1024;

/// A study's worker count, checked: 1 to [`MAX_THREADS`] (`None`: one per core). The error
/// names the option `threads`.
pub fn check_threads(threads: Option<usize>) -> Result<Option<usize>, ParamError> {
    match threads {
        Some(n) if n == 0 || n > MAX_THREADS => Err(ParamError::BadOption {
            name: "threads",
            value: n as f64,
            expected: format!("1 to {MAX_THREADS} worker threads"),
        }),
        other => Ok(other),
    }
}
