//! Asked to stop: SIGTERM (SLURM's time-limit or preemption warning, `scancel`) or SIGINT
//! (Ctrl-C) set one process-wide flag that the stages poll at their sampling points.
//!
//! A stage at a point it can resume from (a vibration sample, a pluviation check, a pull sample)
//! writes a checkpoint there and returns; one that has not reached such a point yet (a pull's
//! relaxations before its first sample) is abandoned (outputs are written atomically, so nothing
//! half-written is left) and reruns from its input. Nothing is set unless [`install`] was called, so library users and
//! tests are never interrupted behind their back.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, LazyLock};

/// Exit code of a run that stopped on request after saving what it could; rerun to resume.
pub const EXIT_INTERRUPTED: i32 = 3;

/// The flag signal-hook sets from its handler (an atomic store: async-signal-safe).
static REQUESTED: LazyLock<Arc<AtomicBool>> = LazyLock::new(|| Arc::new(AtomicBool::new(false)));
static CHECKPOINTING: AtomicUsize = AtomicUsize::new(0);

/// Routes SIGTERM and SIGINT to the stop flag and turns SIGXFSZ into a failed write (call once,
/// from the binary).
pub fn install() -> std::io::Result<()> {
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(sig, Arc::clone(&REQUESTED))?;
    }
    // A write past the file-size limit (`ulimit -f`) would otherwise kill the process with
    // SIGXFSZ, mid-write and without a word; caught, the write fails with EFBIG instead, and
    // the stage stops with a message naming the file, its previous checkpoint intact.
    signal_hook::flag::register(
        signal_hook::consts::SIGXFSZ,
        Arc::new(AtomicBool::new(false)),
    )?;
    Ok(())
}

/// Whether a stop was requested.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// Requests a stop (as a signal would).
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Marks a stage that will save a checkpoint when asked to stop, for as long as it is held.
pub struct Checkpointing(());

impl Checkpointing {
    /// Starts the mark.
    pub fn enter() -> Self {
        CHECKPOINTING.fetch_add(1, Ordering::SeqCst);
        Checkpointing(())
    }
}

impl Drop for Checkpointing {
    fn drop(&mut self) {
        CHECKPOINTING.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Whether some stage is still saving its checkpoint (the process must not exit yet).
pub fn checkpointing() -> bool {
    CHECKPOINTING.load(Ordering::SeqCst) > 0
}
