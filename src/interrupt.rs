//! Ctrl-C / SIGTERM: the first signal asks the run to stop at the end of the current step
//! (on the GPU, the batches in flight: at most two of `gpu::solver::MAX_BATCH` steps), write a
//! checkpoint and `summary.json` with `status: "interrupted"`, and exit with
//! `EXIT_INTERRUPTED`; a second signal exits at once (`EXIT_SECOND_SIGNAL`).
//!
//! The library only reads the flag (`requested`); the binary installs the handler.

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

/// Exit code of a run stopped by Ctrl-C or SIGTERM after writing its checkpoint.
pub const EXIT_INTERRUPTED: u8 = 3;
/// Exit code when a second signal arrives before the run could stop cleanly.
pub const EXIT_SECOND_SIGNAL: i32 = 130;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static SIGNALS: AtomicU32 = AtomicU32::new(0);

/// True once a stop was requested (by a signal or `request`).
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Ask the running loop to stop at the next step boundary (what the signal handler does).
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Clear the flag (tests that run several loops in one process).
pub fn clear() {
    REQUESTED.store(false, Ordering::Relaxed);
}

/// Install the Ctrl-C / SIGTERM handler: first signal -> `request`, second -> exit now.
pub fn install() -> Result<(), String> {
    ctrlc::set_handler(|| {
        if SIGNALS.fetch_add(1, Ordering::SeqCst) == 0 {
            request();
            eprintln!(
                "\nnotice: stopping at the end of the current step and writing a checkpoint \
                 (press Ctrl-C again to exit at once)"
            );
        } else {
            eprintln!("\nnotice: second signal: exiting now without a checkpoint");
            std::process::exit(EXIT_SECOND_SIGNAL);
        }
    })
    .map_err(|e| format!("installing the Ctrl-C handler: {e}"))
}
