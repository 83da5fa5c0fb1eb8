//! Progress and cancellation of long work (the κ_τ ladder, the §4.5.3
//! tuning loop): the worker reports what it does and how far it got, the
//! host reads that and may ask it to stop. Stopping is cooperative: the
//! worker checks between units of work (one solve, one simulation) and
//! returns what it finished, so the last good result is never lost.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// What a worker is doing, as last reported.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ProgressState {
    /// The work, in words ("κ_τ ladder", "tuning loop (§4.5.3)").
    pub what: String,
    /// Units finished.
    pub done: usize,
    /// Units in all (0: unknown).
    pub total: usize,
}

impl ProgressState {
    /// `done / total` in 0..=1 (0 when the total is unknown).
    pub fn fraction(&self) -> f32 {
        if self.total == 0 { 0.0 } else { (self.done as f32 / self.total as f32).clamp(0.0, 1.0) }
    }
}

/// "κ_τ ladder 3/5"; just the work when it is one unit or of unknown size.
impl std::fmt::Display for ProgressState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.total > 1 { write!(f, "{} {}/{}", self.what, self.done, self.total) } else { f.write_str(&self.what) }
    }
}

/// Shared between a worker and its host (wrap it in an `Arc`).
#[derive(Debug, Default)]
pub struct Progress {
    state: Mutex<ProgressState>,
    cancel: AtomicBool,
}

impl Progress {
    /// Nothing reported, not cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// Starts a stage of `total` units.
    pub fn stage(&self, what: impl Into<String>, total: usize) {
        *self.lock() = ProgressState { what: what.into(), done: 0, total };
    }

    /// One more unit of the stage finished.
    pub fn advance(&self) {
        self.advance_by(1);
    }

    /// `n` more units finished (or skipped).
    pub fn advance_by(&self, n: usize) {
        self.lock().done += n;
    }

    /// The last report.
    pub fn snapshot(&self) -> ProgressState {
        self.lock().clone()
    }

    /// Asks the worker to stop at its next check.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Whether [`cancel`](Self::cancel) was called.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, ProgressState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_count_and_cancel_sticks() {
        let p = Progress::new();
        assert_eq!(p.snapshot().fraction(), 0.0, "unknown total");
        p.stage("κ_τ ladder", 4);
        p.advance();
        p.advance();
        let s = p.snapshot();
        assert_eq!((s.what.as_str(), s.done, s.total), ("κ_τ ladder", 2, 4));
        assert_eq!(s.fraction(), 0.5);
        assert_eq!(s.to_string(), "κ_τ ladder 2/4");
        p.advance_by(2);
        assert_eq!(p.snapshot().done, 4);
        assert!(!p.is_cancelled());
        p.cancel();
        p.stage("next", 1);
        assert!(p.is_cancelled(), "a new stage does not undo a cancel");
    }
}
