//! IK and per-sample checks along a path on two threads ([`rpar_sdk::fork`]),
//! with the result of the one-thread run to the bit.
//!
//! [`BranchIk`] is sequential: each sample is seeded by the previous
//! solution. But a sample's result depends only on its pose and the
//! branch's state (the previous solution), so the second half can start
//! early from a guessed state — the IK of its first pose's predecessor
//! seeded by the start, which on a continuous branch is that predecessor's
//! true solution — while the first half runs. When the first half ends in
//! the same state, the second half stands as computed; otherwise it is
//! re-run in order until its state meets the guessed run's again (from
//! there on both runs agree), so a wrong guess costs time, never a
//! different answer. The checks of a sample see only its index and its IK
//! solution, and are re-run wherever the IK is.

use rpar_sdk::JointVector;
use rpar_sdk::Pose;
use rpar_sdk::mode::IssueReason;

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::BranchIk;

/// Fewer samples than this run on one thread (a thread costs tens of µs).
pub const PARALLEL_MIN_SAMPLES: usize = 64;

/// One sample: the IK on the branch ([`BranchIk::next`]) and the checks.
#[derive(Clone, Debug)]
pub struct Sampled<T> {
    /// The solution, if there is one.
    pub q: Option<JointVector>,
    /// Why the IK failed, or a branch jump.
    pub problem: Option<IssueReason>,
    /// What the checks of this sample returned.
    pub checked: T,
}

/// Runs `branch` over `poses` in order and `check(k, q_k, scratch)` on
/// each sample: on two threads when the machine has them and there are at
/// least [`PARALLEL_MIN_SAMPLES`], with the one-thread result either way.
/// The first error of a check, in sample order, ends the run. `S` is the
/// checks' scratch space, one per thread.
pub fn sample_branch<T, E, S, C>(branch: BranchIk<'_>, poses: &[Pose], check: C) -> Result<Vec<Sampled<T>>, E>
where
    T: Send,
    E: Send,
    S: Default,
    C: Fn(usize, Option<&JointVector>, &mut S) -> Result<T, E> + Sync,
{
    let two = poses.len() >= PARALLEL_MIN_SAMPLES && rpar_sdk::fork::helper().is_some();
    if two { on_two_threads(branch, poses, &check, None).0 } else { merge(Vec::new(), branch, None, poses, &check).0 }
}

/// The second run: where it started (`from`), the branch it started from
/// (guessed), its samples with the branch after each, and the check error
/// that ended it early (at sample `from + samples.len()`).
struct Guessed<'a, T, E> {
    from: usize,
    start: BranchIk<'a>,
    samples: Vec<(Sampled<T>, BranchIk<'a>)>,
    error: Option<E>,
}

impl<'a, T, E> Guessed<'a, T, E> {
    /// The second run's branch before sample `k`, if it got there.
    fn before(&self, k: usize) -> Option<&BranchIk<'a>> {
        match k.checked_sub(self.from)? {
            0 => Some(&self.start),
            j => self.samples.get(j - 1).map(|(_, after)| after),
        }
    }
}

/// A second run shorter than this is not started.
const MIN_SECOND_RUN: usize = 16;

/// What the two runs share: where the second starts (`split`; `n` until
/// it is chosen), how far the first has claimed samples, and a stop for the
/// second when the first failed.
struct Split {
    split: AtomicUsize,
    claimed: AtomicUsize,
    stop: AtomicBool,
}

/// [`sample_branch`] on two threads; also where the runs met: `Some(0)` the
/// guess held, `Some(j)` after `j` samples re-run, `None` never (or there
/// was no second run, or the first run's check failed).
///
/// The first run goes from sample 0 on this thread; the second takes the
/// middle of what is left when it starts on the helper thread
/// ([`rpar_sdk::fork`]; how soon it starts varies), or `fixed`. The first stops where the second began (a sequentially
/// consistent claim: it may overlap the second — by as many samples as it
/// runs while the helper is between its read and its write — never leave a gap).
fn on_two_threads<T, E, S, C>(branch: BranchIk<'_>, poses: &[Pose], check: &C, fixed: Option<usize>) -> (Result<Vec<Sampled<T>>, E>, Option<usize>)
where
    T: Send,
    E: Send,
    S: Default,
    C: Fn(usize, Option<&JointVector>, &mut S) -> Result<T, E> + Sync,
{
    let n = poses.len();
    let shared = Split { split: AtomicUsize::new(fixed.unwrap_or(n)), claimed: AtomicUsize::new(0), stop: AtomicBool::new(false) };
    let guess = branch.clone();
    let (first, second) = rpar_sdk::fork::join(
        || {
            let first = first_run(branch, poses, check, &shared);
            if first.is_err() {
                shared.stop.store(true, Ordering::Relaxed);
            }
            first
        },
        || second_run(guess, poses, check, &shared, fixed),
    );
    match first {
        Ok((out, state)) => merge(out, state, second, poses, check),
        Err(e) => (Err(e), None),
    }
}

/// The first run's samples `out` (from 0, ending in branch `state`) and
/// the second run, into the whole run, with where they met (as
/// [`on_two_threads`]). From where the first run stopped, the second run's
/// samples stand from the first sample before which both runs are in the
/// same state; until then samples are re-run in order (also where the runs
/// overlap, or where there is no second run: from no samples and no second
/// run, this is the one-thread run).
fn merge<'a, T, E, S, C>(mut out: Vec<Sampled<T>>, mut state: BranchIk<'a>, mut second: Option<Guessed<'a, T, E>>, poses: &[Pose], check: &C) -> (Result<Vec<Sampled<T>>, E>, Option<usize>)
where
    S: Default,
    C: Fn(usize, Option<&JointVector>, &mut S) -> Result<T, E>,
{
    let mut scratch = S::default();
    let mut k = out.len();
    let mut rerun = 0;
    loop {
        if second.as_ref().and_then(|g| g.before(k)).is_some_and(|b| state.same_state(b))
            && let Some(Guessed { from, samples, error, .. }) = second.take()
        {
            out.extend(samples.into_iter().skip(k - from).map(|(s, _)| s));
            return (error.map_or(Ok(out), Err), Some(rerun));
        }
        if k == poses.len() {
            return (Ok(out), None);
        }
        let (q, problem) = state.next(&poses[k]);
        match check(k, q.as_ref(), &mut scratch) {
            Ok(checked) => out.push(Sampled { q, problem, checked }),
            Err(e) => return (Err(e), None),
        }
        k += 1;
        rerun += 1;
    }
}

/// The first run: samples from 0 until the one the second run starts at.
fn first_run<'a, T, E, S, C>(mut branch: BranchIk<'a>, poses: &[Pose], check: &C, shared: &Split) -> Result<(Vec<Sampled<T>>, BranchIk<'a>), E>
where
    S: Default,
    C: Fn(usize, Option<&JointVector>, &mut S) -> Result<T, E>,
{
    let mut out = Vec::with_capacity(poses.len());
    let mut scratch = S::default();
    for (k, pose) in poses.iter().enumerate() {
        // Claim k, then look whether the second run starts at or before it.
        shared.claimed.store(k + 1, Ordering::SeqCst);
        if k >= shared.split.load(Ordering::SeqCst) {
            break;
        }
        let (q, problem) = branch.next(pose);
        let checked = check(k, q.as_ref(), &mut scratch)?;
        out.push(Sampled { q, problem, checked });
    }
    Ok((out, branch))
}

/// The second run, from the middle of the samples the first has not
/// claimed (or `fixed`), seeded by the guess: the start's branch after the
/// sample before it. `None` when too little is left.
fn second_run<'a, T, E, S, C>(mut guess: BranchIk<'a>, poses: &[Pose], check: &C, shared: &Split, fixed: Option<usize>) -> Option<Guessed<'a, T, E>>
where
    S: Default,
    C: Fn(usize, Option<&JointVector>, &mut S) -> Result<T, E>,
{
    let n = poses.len();
    let from = match fixed {
        Some(s) => s,
        None => {
            let a = shared.claimed.load(Ordering::SeqCst).min(n);
            let s = a + (n - a) / 2;
            if n - s < MIN_SECOND_RUN {
                return None;
            }
            // Every sample the first run claims from here on sees `s`.
            shared.split.store(s, Ordering::SeqCst);
            s
        }
    };
    if from == 0 || from >= n {
        return None;
    }
    guess.next(&poses[from - 1]);
    let mut run = Guessed { from, start: guess.clone(), samples: Vec::with_capacity(n - from), error: None };
    let mut scratch = S::default();
    for (k, pose) in poses.iter().enumerate().skip(from) {
        if shared.stop.load(Ordering::Relaxed) {
            break;
        }
        let (q, problem) = guess.next(pose);
        match check(k, q.as_ref(), &mut scratch) {
            Ok(checked) => run.samples.push((Sampled { q, problem, checked }, guess.clone())),
            Err(e) => {
                run.error = Some(e);
                break;
            }
        }
    }
    Some(run)
}

/// The one-thread run of [`sample_branch`]: the reference it equals.
pub fn sample_branch_in_order<T, E, S, C>(branch: BranchIk<'_>, poses: &[Pose], check: C) -> Result<Vec<Sampled<T>>, E>
where
    S: Default,
    C: Fn(usize, Option<&JointVector>, &mut S) -> Result<T, E>,
{
    merge(Vec::new(), branch, None, poses, &check).0
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, Isometry3};
    use rpar_sdk::robot::LinkGeometry;
    use rpar_sdk::{DynamicsTerms, Frame, Friction, IkError, JointLimit, Limits, LinkPoses, RobotError, RobotModel};
    use std::f64::consts::TAU;

    /// One turning joint whose pose gives its angle modulo 2π (as z): the
    /// IK lists the copies in range nearest the seed first, so which copy
    /// a branch follows depends on where it started.
    struct Dial {
        limits: Limits,
        friction: [Friction; 1],
    }

    impl Dial {
        fn new(min: f64, max: f64) -> Self {
            Self { limits: Limits::new(vec![JointLimit::symmetric((min, max), 1.0, 1.0)]).expect("limits"), friction: [Friction::default()] }
        }
    }

    impl RobotModel for Dial {
        fn name(&self) -> &str {
            "dial"
        }
        fn dof(&self) -> usize {
            1
        }
        fn limits(&self) -> &Limits {
            &self.limits
        }
        fn friction(&self) -> &[Friction] {
            &self.friction
        }
        fn fk(&self, q: &[f64]) -> Result<LinkPoses, RobotError> {
            let p = Isometry3::translation(0.0, 0.0, q[0].rem_euclid(TAU));
            Ok(LinkPoses { links: vec![p], flange: p, end_effector: p })
        }
        fn ik(&self, target: &Pose, seed: &[f64]) -> Result<Vec<JointVector>, IkError> {
            let z = target.translation().z;
            let l = &self.limits.joints()[0];
            let mut copies: Vec<f64> = (-4..=4).map(|k| z + TAU * f64::from(k)).filter(|x| l.contains_position(*x)).collect();
            copies.sort_by(|a, b| (a - seed[0]).abs().total_cmp(&(b - seed[0]).abs()));
            if copies.is_empty() {
                return Err(IkError::JointLimit { joint: 0, value: z });
            }
            Ok(copies.into_iter().map(|x| JointVector::from_vec(vec![x])).collect())
        }
        fn jacobian(&self, _q: &[f64]) -> Result<DMatrix<f64>, RobotError> {
            Ok(DMatrix::from_column_slice(6, 1, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
        }
        fn rnea(&self, _q: &[f64], _qd: &[f64], qdd: &[f64], _terms: DynamicsTerms, tau: &mut [f64]) -> Result<(), RobotError> {
            tau[0] = qdd[0];
            Ok(())
        }
        fn collision_geometry(&self) -> Vec<LinkGeometry> {
            Vec::new()
        }
    }

    fn poses(angles: impl Iterator<Item = f64>) -> Vec<Pose> {
        angles.map(|a| Pose::new(Frame::Base, Frame::EndEffector, Isometry3::translation(0.0, 0.0, a.rem_euclid(TAU)))).collect()
    }

    /// What the test checks return: the index, q's bits, the scratch's uses.
    type Seen = (usize, Option<u64>, usize);

    /// The checks: the sample's index and solution, a count of the
    /// scratch's uses, and an error at `fail_at`.
    fn check(fail_at: Option<usize>) -> impl Fn(usize, Option<&JointVector>, &mut usize) -> Result<Seen, String> + Sync {
        move |k, q, uses| {
            *uses += 1;
            if Some(k) == fail_at {
                return Err(format!("check failed at {k}"));
            }
            Ok((k, q.map(|v| v[0].to_bits()), *uses))
        }
    }

    fn same(a: &[Sampled<Seen>], b: &[Sampled<Seen>]) -> bool {
        let key = |s: &Sampled<Seen>| (s.q.as_ref().map(|v| v[0].to_bits()), s.problem.clone(), s.checked.0, s.checked.1);
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| key(x) == key(y))
    }

    #[test]
    fn two_threads_give_the_one_thread_result_whether_the_guess_holds_meets_or_misses() {
        let n = 200;
        // (joint range, the path's angles, what the guessed half does).
        type Angle = Box<dyn Fn(usize) -> f64>;
        type Case = (f64, f64, Angle, &'static str, fn(Option<usize>) -> bool);
        let cases: [Case; 3] = [
            (-10.0, 10.0, Box::new(|k| 0.5 * (k as f64 * 0.03).sin()), "holds: one copy near the start", |m| m == Some(0)),
            (-1.0, 7.0, Box::new(move |k| if k < n / 2 { 5.5 * k as f64 / (n / 2 - 1) as f64 } else { 5.5 + 0.02 * (k - n / 2 + 1) as f64 }), "meets: the range leaves one copy", |m| m.is_some_and(|j| j > 10 && j < 100)),
            (-30.0, 30.0, Box::new(|k| 0.1 * k as f64), "misses: the guess follows another copy to the end", |m| m.is_none()),
        ];
        for (min, max, angle, what, met) in cases {
            let dial = Dial::new(min, max);
            let path = poses((0..n).map(&angle));
            let start = || BranchIk::new(&dial, &[0.0]);
            let one = sample_branch_in_order(start(), &path, check(None)).expect("no failing check");
            let two = sample_branch(start(), &path, check(None)).expect("no failing check");
            assert!(same(&one, &two), "{what}");
            let (traced, meet) = on_two_threads(start(), &path, &check(None), Some(n / 2));
            assert!(same(&one, &traced.expect("no failing check")) && met(meet), "{what}: met at {meet:?}");
            assert!(one.iter().all(|s| s.q.is_some()), "{what}: every sample solved");
            for fail_at in [3, n / 2 - 1, n / 2, n / 2 + 7, n - 1] {
                let one = sample_branch_in_order(start(), &path, check(Some(fail_at))).map(|_| ());
                let two = sample_branch(start(), &path, check(Some(fail_at))).map(|_| ());
                assert_eq!(one, two, "{what}: the first failing check, in sample order");
                assert_eq!(two, Err(format!("check failed at {fail_at}")));
            }
        }
    }

    #[test]
    fn overlapping_runs_gaps_and_any_timing_of_the_split_give_the_one_thread_result() {
        let n = 160;
        let dial = Dial::new(-1.0, 7.0);
        let angle = |k: usize| if k < n / 2 { 5.5 * k as f64 / (n / 2 - 1) as f64 } else { 5.5 + 0.02 * (k - n / 2 + 1) as f64 };
        let path = poses((0..n).map(angle));
        let start = || BranchIk::new(&dial, &[0.0]);
        let one = sample_branch_in_order(start(), &path, check(None)).expect("ok");
        let shared = |split| Split { split: AtomicUsize::new(split), claimed: AtomicUsize::new(0), stop: AtomicBool::new(false) };
        // The first run went past where the second began (the claim race),
        // stopped short of it (no second run), or exactly at it.
        for (first_end, second_from) in [(90, 70), (120, 40), (60, 100), (80, 80), (n, 30), (5, 150)] {
            let (done, state) = first_run(start(), &path[..first_end], &check(None), &shared(n)).expect("ok");
            let second = second_run(start(), &path, &check(None), &shared(n), Some(second_from));
            let (whole, _) = merge(done, state, second, &path, &check(None));
            assert!(same(&one, &whole.expect("ok")), "first run to {first_end}, second from {second_from}");
            let (done, state) = first_run(start(), &path[..first_end], &check(None), &shared(n)).expect("ok");
            assert!(same(&one, &merge(done, state, None::<Guessed<'_, Seen, String>>, &path, &check(None)).0.expect("ok")), "no second run");
        }
        // The adaptive split under whatever timing the pool gives it.
        for _ in 0..200 {
            assert!(same(&one, &sample_branch(start(), &path, check(None)).expect("ok")));
        }
    }

    #[test]
    fn unsolved_samples_keep_the_branch_where_it_was_on_both_threads() {
        // Angles outside [0, 4] have no copy in range: no solution, and the
        // next sample is seeded by the last one solved.
        let dial = Dial::new(0.0, 4.0);
        let path = poses((0..300).map(|k| 3.0 + 2.0 * (k as f64 * 0.05).sin()));
        let one = sample_branch_in_order(BranchIk::new(&dial, &[3.0]), &path, check(None)).expect("ok");
        let two = sample_branch(BranchIk::new(&dial, &[3.0]), &path, check(None)).expect("ok");
        assert!(same(&one, &two));
        assert!(one.iter().any(|s| s.q.is_none()) && one.iter().any(|s| s.q.is_some()));
    }
}
