//! The steady-state commands: `orbit`, `bifurcate`, `continue`, `basins`
//! ([`vibrobot_core::steady`]), and what they share: the scenario, the orbit search's
//! options, parallel evaluation with progress and Ctrl-C.

pub mod basins;
pub mod bifurcate;
pub mod follow;
pub mod orbit;

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{anyhow, Context};
use clap::ValueEnum;
use rayon::prelude::*;
use vibrobot_core::steady::orbit::{Jacobian, OrbitError, OrbitOptions};
use vibrobot_core::{Params, SimError};

use crate::failure::{input, run_err, Failure};
use crate::points::progress_of;
use crate::scenario::{assemble, ModelArg};
use crate::signals::watch_signals;

/// The robot and its parameters.
#[derive(clap::Args)]
pub struct Scenario {
    /// Scenario file (TOML, keys as listed by `vibrobot params`; `model = "NAME"` picks the
    /// robot).
    scenario: Option<PathBuf>,
    #[command(flatten)]
    model: ModelArg,
    /// Override a parameter: KEY=VALUE (repeatable; wins over the scenario file).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

impl Scenario {
    /// The parameters (defaults < file < `--set`).
    pub fn params(&self) -> Result<Params, Failure> {
        assemble(self.scenario.as_deref(), &self.set, self.model.name()).map_err(input)
    }
}

/// The transient before anything is measured.
#[derive(clap::Args)]
pub struct Transient {
    /// Drive periods run before the samples are taken.
    #[arg(long, value_name = "N", default_value_t = vibrobot_core::steady::orbit::DEFAULT_TRANSIENT,
          allow_hyphen_values = true, value_parser = crate::count::count::<u32>)]
    pub transient_periods: u32,
}

/// How `DP^k` is computed.
#[derive(Clone, Copy, ValueEnum)]
pub enum JacobianArg {
    /// Central differences of the stroboscopic map.
    FiniteDifferences,
    /// The variational equations with the saltation matrices of the events.
    Variational,
}

/// The longest period sought.
#[derive(clap::Args)]
pub struct MaxPeriod {
    /// The longest period sought, in drive periods.
    #[arg(long, value_name = "K", default_value_t = vibrobot_core::steady::orbit::DEFAULT_MAX_PERIOD,
          allow_hyphen_values = true, value_parser = crate::count::count::<u32>)]
    pub max_period: u32,
}

/// The orbit search's options.
#[derive(clap::Args)]
pub struct Search {
    #[command(flatten)]
    max_period: MaxPeriod,
    #[command(flatten)]
    transient: Transient,
    /// How the Jacobian of the map is computed.
    #[arg(long, value_enum, default_value = "finite-differences")]
    jacobian: JacobianArg,
}

impl Search {
    /// The options, checked.
    pub fn options(&self) -> Result<OrbitOptions, Failure> {
        let o = OrbitOptions {
            max_period: self.max_period.max_period,
            transient_periods: self.transient.transient_periods,
            jacobian: match self.jacobian {
                JacobianArg::FiniteDifferences => Jacobian::FiniteDifferences,
                JacobianArg::Variational => Jacobian::Variational,
            },
            ..OrbitOptions::default()
        };
        o.validate().map_err(input)?;
        Ok(o)
    }
}

/// Worker threads.
#[derive(clap::Args)]
pub struct Threads {
    /// Worker threads, 1 to 1024 [default: one per core].
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = crate::count::threads)]
    threads: Option<usize>,
}

impl Threads {
    /// The count, checked.
    pub fn count(&self) -> Result<usize, Failure> {
        crate::sweep_cmd::threads(self.threads)
    }
}

/// An orbit search's failure: bad input (2), or no orbit / a failed run (1).
pub fn orbit_failure(e: OrbitError) -> Failure {
    match e {
        OrbitError::Sim(SimError::Param(p)) => input(p),
        other => run_err(other),
    }
}

/// Evaluate `job` for every item on `threads` workers with a progress bar; items not
/// started when Ctrl-C (or SIGTERM) arrives are skipped (`None`). Returns the results in
/// the items' order and whether the work was stopped.
pub fn evaluate<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    what: &str,
    job: impl Fn(&T) -> R + Sync,
) -> Result<(Vec<Option<R>>, bool), Failure> {
    let stop = stop_flag()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")
        .map_err(run_err)?;
    let bar = progress_of(items.len() as u64, 0, what);
    let out: Vec<Option<R>> = pool.install(|| {
        items
            .par_iter()
            .map(|item| {
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                let r = job(item);
                bar.inc(1);
                Some(r)
            })
            .collect()
    });
    bar.finish_and_clear();
    Ok((out, stop.load(Ordering::SeqCst)))
}

/// A stop flag set by Ctrl-C or SIGTERM.
pub fn stop_flag() -> Result<Arc<AtomicBool>, Failure> {
    let stop = Arc::new(AtomicBool::new(false));
    watch_signals(&stop).map_err(run_err)?;
    Ok(stop)
}

/// The failure of work stopped by a signal, having written `kept` of `total` `what` into
/// `path`.
pub fn interrupted(kept: usize, total: usize, what: &str, path: &std::path::Path) -> Failure {
    Failure::Interrupted(anyhow!(
        "interrupted: the {kept} of {total} {what} done are in `{}`",
        path.display()
    ))
}
