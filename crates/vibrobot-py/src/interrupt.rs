//! Long calls that Ctrl-C stops.
//!
//! Python runs its signal handlers — the one for SIGINT raises `KeyboardInterrupt` — on the
//! main thread, between bytecodes; an extension that computes with the GIL released never
//! gets there by itself. So the calling thread keeps that duty:
//!
//! * [`interruptible`] runs parallel work (a sweep, a search, a speed map) on a thread of its
//!   own and waits for it in slices of [`POLL`], running the signal handlers between them.
//!   Where one raises, the work's [`Stop`] flag is set; the work polls it between points (a
//!   sweep's runs also inside, through [`StopFlag`]: they stop at their next piece), the runs
//!   in flight finish, and the exception is returned.
//! * [`Watch`] does the same from inside a single run on the calling thread: the run's watch
//!   ([`vibrobot_core::run::Watch`]), which every [`PIECES`] pieces and at most once per
//!   [`POLL`] takes the GIL back for the signal handlers, and stops the run where one raises. No thread is started for a run that may
//!   take only microseconds. Python runs signal handlers on its main thread only, so on any
//!   other thread the watch never takes the GIL (it would only wait for it).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

use pyo3::prelude::*;
use vibrobot_core::hybrid::observe::Flow;
use vibrobot_core::run::Watch as RunWatch;

use crate::SimulationError;

/// How long the calling thread waits between two looks at Python's signals.
pub const POLL: Duration = Duration::from_millis(50);

/// Pieces of a run between two looks at the clock in [`Watch`] (a piece takes well under a
/// microsecond to a few microseconds).
pub const PIECES: u32 = 1024;

/// The flag that tells work to stop early.
pub type Stop = AtomicBool;

/// Whether `stop` is set.
#[inline]
pub fn stopped(stop: &Stop) -> bool {
    stop.load(Ordering::Relaxed)
}

/// `work(stop)` with the GIL released, its parallel loops on `threads` worker threads (a pool
/// of its own) or on rayon's global pool (`None`), stopped by Ctrl-C (or any exception a
/// signal handler raises, which is returned; `work`'s result is dropped).
pub fn interruptible<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    work: impl FnOnce(&Stop) -> T + Send,
) -> PyResult<T> {
    let stop = Stop::new(false);
    let (done, mut result) = mpsc::channel();
    std::thread::scope(|scope| {
        let stop = &stop;
        let worker = scope.spawn(move || {
            let outcome = match threads {
                None => Ok(work(stop)),
                Some(n) => rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map(|pool| pool.install(|| work(stop))),
            };
            // The receiver waits until this is sent (or has returned a signal's exception
            // after the stop, and dropped it: nothing left to tell).
            let _ = done.send(outcome);
        });
        loop {
            let (received, back) = py.detach(move || (result.recv_timeout(POLL), result));
            result = back;
            match received {
                Ok(outcome) => {
                    let _ = worker.join(); // sent: it has finished
                    return outcome.map_err(|e| {
                        SimulationError::new_err(format!("cannot start the worker threads: {e}"))
                    });
                }
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(e) = py.check_signals() {
                        stop.store(true, Ordering::Relaxed);
                        // The runs in flight finish; a panic while winding down is dropped
                        // for the signal's exception.
                        let _ = py.detach(move || worker.join());
                        return Err(e);
                    }
                }
                // The work panicked before sending: its own panic, with its message.
                Err(RecvTimeoutError::Disconnected) => match worker.join() {
                    Err(payload) => std::panic::resume_unwind(payload),
                    Ok(()) => unreachable!("the worker sends before it ends"),
                },
            }
        }
    })
}

/// A watch that stops a run once `stop` is set (one relaxed load per piece).
pub struct StopFlag<'a>(pub &'a Stop);

impl RunWatch for StopFlag<'_> {
    fn poll(&mut self) -> Flow {
        if stopped(self.0) {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}

/// The watch of a run on the calling thread with the GIL released: it runs Python's signal
/// handlers every [`PIECES`] pieces where [`POLL`] has passed since the last time, and stops
/// the run where one raises, keeping the exception in `raised`.
pub struct Watch {
    last: Instant,
    pieces: u32,
    /// The exception a signal handler raised (the run was stopped there).
    pub raised: Option<PyErr>,
}

impl Watch {
    /// A watch that first looks [`POLL`] from now, or never where the caller is not Python's
    /// main thread (whose signal handlers run there only).
    pub fn new(py: Python<'_>) -> Self {
        Watch {
            last: Instant::now(),
            pieces: if on_main_thread(py) { 0 } else { u32::MAX },
            raised: None,
        }
    }

    /// `Err` with the signal's exception where the run was stopped by one.
    pub fn result(self) -> PyResult<()> {
        self.raised.map_or(Ok(()), Err)
    }
}

impl RunWatch for Watch {
    fn poll(&mut self) -> Flow {
        // `u32::MAX`: never (not on the main thread).
        if self.pieces == u32::MAX {
            return Flow::Continue;
        }
        self.pieces += 1;
        if self.pieces < PIECES {
            return Flow::Continue;
        }
        self.pieces = 0;
        if self.last.elapsed() < POLL {
            return Flow::Continue;
        }
        self.last = Instant::now();
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => Flow::Continue,
            Err(e) => {
                self.raised = Some(e);
                Flow::Stop
            }
        }
    }
}

/// Whether the caller is Python's main thread (`threading.main_thread()`); where this cannot be
/// told, not.
fn on_main_thread(py: Python<'_>) -> bool {
    let check = || -> PyResult<bool> {
        let threading = py.import("threading")?;
        let main = threading.call_method0("main_thread")?.getattr("ident")?;
        let current = threading.call_method0("get_ident")?;
        main.eq(current)
    };
    check().unwrap_or(false)
}
