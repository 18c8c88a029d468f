//! Stopping long commands by a signal without losing their work (`sweep`, `optimize`).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Result;

/// SIGINT and SIGTERM (Ctrl-C, `kill`, a cluster's time limit) set `stop`: the command finishes
/// the runs in flight, writes what it has, and exits. A second signal at least
/// [`SECOND_SIGNAL_AFTER`] later exits at once; one sooner is the same request delivered twice
/// (GNU `timeout` signals the command and then its whole process group) and is ignored.
pub fn watch_signals(stop: &Arc<AtomicBool>) -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    use std::sync::atomic::AtomicU64;
    use std::sync::OnceLock;
    use std::time::Duration;
    static START: OnceLock<Instant> = OnceLock::new();
    // Nanoseconds from START to the first signal, plus one (0: none yet).
    static FIRST: AtomicU64 = AtomicU64::new(0);
    const SECOND_SIGNAL_AFTER: Duration = Duration::from_millis(500);
    let start = *START.get_or_init(Instant::now);
    for sig in [SIGINT, SIGTERM] {
        let stop = Arc::clone(stop);
        let action = move || {
            // Async-signal-safe: atomics, and the monotonic clock (clock_gettime).
            let now = start.elapsed().as_nanos() as u64 + 1;
            match FIRST.compare_exchange(0, now, Ordering::SeqCst, Ordering::SeqCst) {
                Ok(_) => stop.store(true, Ordering::SeqCst),
                Err(first) if now - first >= SECOND_SIGNAL_AFTER.as_nanos() as u64 => {
                    signal_hook::low_level::exit(130)
                }
                Err(_) => {}
            }
        };
        // SAFETY: the action only touches atomics and reads the monotonic clock.
        unsafe { signal_hook::low_level::register(sig, action) }?;
    }
    Ok(())
}

/// A closed pipe ends the command as it ends a Unix tool (`vibrobot … | head`): killed by
/// SIGPIPE, quietly, instead of a panic on the failed write (Rust ignores the signal and
/// turns it into an error that `println!` cannot report).
pub fn die_on_broken_pipe() {
    use signal_hook::consts::SIGPIPE;
    let action = || {
        // Async-signal-safe: restores the default action and raises the signal again.
        let _ = signal_hook::low_level::emulate_default_handler(SIGPIPE);
    };
    // SAFETY: the action only calls the async-signal-safe default-action emulation. Should
    // the registration fail, a write to a closed pipe fails as before.
    let _ = unsafe { signal_hook::low_level::register(SIGPIPE, action) };
}

/// `println!` and `eprintln!` panic when their stream cannot be written (`> /dev/full`, a full
/// disk under a log): that is an I/O failure of the command — exit code 1 with a message, as for
/// any other output — not a crash with a backtrace (exit 101). Every other panic keeps the
/// default hook. What was written before stays (a sweep's table is renamed into place before
/// its last lines are printed); a lock file left behind holds no lock (see `crate::lock`).
pub fn fail_on_unwritable_stdio() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to std") {
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "error: {message}");
            std::process::exit(1);
        }
        default(info);
    }));
}
