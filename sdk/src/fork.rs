//! Splitting a few hundred µs of work in two: this thread does one share,
//! one helper thread the other.
//!
//! A re-plan does this twice (the path's samples, T* next to the
//! simulation). Two things make the obvious tools slow at this size on
//! the machines rpar runs on: starting a thread costs tens of µs, and so
//! does waking a sleeping one — on a virtual machine as much as the split
//! saves. So the helper is one persistent thread (a rayon pool of one:
//! this thread plus it never oversubscribe a two-core machine, as a pool
//! of one thread per core next to the caller would), and [`join`] waits
//! for its share spinning for a bounded time ([`SPIN_BUDGET`]) before it
//! blocks.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// How long [`spin_until`] spins before giving up (the caller then blocks
/// as it would have).
pub const SPIN_BUDGET: Duration = Duration::from_micros(300);

/// The helper thread: `None` on a one-core machine or when it cannot be
/// started (then [`join`] runs both shares here).
pub fn helper() -> Option<&'static rayon::ThreadPool> {
    static HELPER: OnceLock<Option<rayon::ThreadPool>> = OnceLock::new();
    HELPER
        .get_or_init(|| {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            if cores < 2 {
                return None;
            }
            rayon::ThreadPoolBuilder::new().num_threads(1).thread_name(|_| "rpar-helper".into()).build().ok()
        })
        .as_ref()
}

/// How long a [`warm_up`] keeps the helper awake at most.
pub const WARM_BUDGET: Duration = Duration::from_micros(600);

/// Joins under way or about to hand the helper their share.
static JOINING: AtomicUsize = AtomicUsize::new(0);

/// A join under way, counted in [`JOINING`] until it ends (or unwinds).
struct Joining;

impl Joining {
    fn new() -> Self {
        JOINING.fetch_add(1, Ordering::AcqRel);
        Self
    }
}

impl Drop for Joining {
    fn drop(&mut self) {
        JOINING.fetch_sub(1, Ordering::AcqRel);
    }
}

/// Wakes the helper ahead of a [`join`] expected within [`WARM_BUDGET`]:
/// it spins until a join hands it work (or the budget passes), so that
/// join's share starts at once instead of after a wake-up. What a host
/// calls before a stage that forks; a no-op without a helper.
pub fn warm_up() {
    let Some(pool) = helper() else { return };
    pool.spawn(|| {
        let start = Instant::now();
        while JOINING.load(Ordering::Acquire) == 0 && start.elapsed() < WARM_BUDGET {
            for _ in 0..64 {
                std::hint::spin_loop();
            }
        }
    });
}

/// Runs `here` on this thread and `there` on the [helper](helper) at once
/// (both here, one after the other, without a helper); a panic in either
/// reaches the caller.
pub fn join<A, B>(here: impl FnOnce() -> A, there: impl FnOnce() -> B + Send) -> (A, B)
where
    B: Send,
{
    let Some(pool) = helper() else {
        let a = here();
        return (a, there());
    };
    let done = AtomicBool::new(false);
    let mut b = None;
    // A warming helper stops spinning and takes `there` next.
    let _joining = Joining::new();
    let a = pool.in_place_scope(|scope| {
        let (b, done) = (&mut b, &done);
        scope.spawn(move |_| {
            *b = Some(there());
            done.store(true, Ordering::Release);
        });
        let a = here();
        spin_until(done);
        a
    });
    // The scope returns only once `there` has run (or re-raises its panic).
    let Some(b) = b else { unreachable!("the scope ran the helper's share") };
    (a, b)
}

/// Spins until `done` is set (`Acquire`) or [`SPIN_BUDGET`] has passed;
/// whether it was set.
pub fn spin_until(done: &AtomicBool) -> bool {
    let start = Instant::now();
    loop {
        for _ in 0..64 {
            if done.load(Ordering::Acquire) {
                return true;
            }
            std::hint::spin_loop();
        }
        if start.elapsed() > SPIN_BUDGET {
            return done.load(Ordering::Acquire);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_shares_run_once_the_helper_elsewhere_and_panics_reach_the_caller() {
        let here_id = std::thread::current().id();
        let (a, b) = join(|| (1..=100u64).sum::<u64>(), || (std::thread::current().id(), (1..=10u64).product::<u64>()));
        assert_eq!(a, 5050);
        assert_eq!(b.1, 3_628_800);
        assert_eq!(b.0 != here_id, helper().is_some(), "the helper's share runs on the helper when there is one");
        let caught = std::panic::catch_unwind(|| join(|| 1, || -> u32 { panic!("in the helper") }));
        assert!(caught.is_err());
        // The helper is still there afterwards.
        assert_eq!(join(|| 2, || 3), (2, 3));
    }

    #[test]
    fn spinning_sees_a_flag_set_elsewhere_and_gives_up_on_one_never_set() {
        let done = AtomicBool::new(false);
        std::thread::scope(|s| {
            s.spawn(|| done.store(true, Ordering::Release));
            while !spin_until(&done) {}
        });
        let never = AtomicBool::new(false);
        let t = Instant::now();
        assert!(!spin_until(&never));
        assert!(t.elapsed() >= SPIN_BUDGET);
    }
}
