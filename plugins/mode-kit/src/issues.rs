//! Failed checks merged into parameter ranges: a sample that fails for the
//! same reason as a run ending at most `gap` samples before it extends the
//! run, otherwise it opens a new one (one [`PathIssue`] per run).

use rpar_sdk::mode::{IssueReason, PathIssue};

/// Runs of failed samples, per reason.
#[derive(Clone, Debug, Default)]
pub struct IssueRuns {
    runs: Vec<(PathIssue, usize)>,
}

impl IssueRuns {
    /// No issue yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sample `k` at path parameter `s` failed for `reason`. `gap` is the
    /// sample stride of the check (1 when every sample is checked).
    pub fn push(&mut self, reason: IssueReason, k: usize, s: f64, gap: usize) {
        if let Some((issue, last)) = self.runs.iter_mut().rev().find(|(i, _)| i.reason == reason)
            && k >= *last
            && k <= *last + gap.max(1)
        {
            issue.s_end = s;
            *last = k;
            return;
        }
        self.runs.push((PathIssue { s_start: s, s_end: s, reason }, k));
    }

    /// Whether nothing failed.
    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }

    /// The issues, in the order their runs started.
    pub fn into_issues(self) -> Vec<PathIssue> {
        self.runs.into_iter().map(|(i, _)| i).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours_merge_and_gaps_split() {
        let mut r = IssueRuns::new();
        for k in [3, 4, 5, 9] {
            r.push(IssueReason::Unreachable, k, k as f64 / 10.0, 1);
        }
        r.push(IssueReason::Obstacle { index: 2 }, 4, 0.4, 2);
        r.push(IssueReason::Obstacle { index: 2 }, 6, 0.6, 2);
        let issues = r.into_issues();
        assert_eq!(issues.len(), 3);
        assert_eq!((issues[0].s_start, issues[0].s_end), (0.3, 0.5));
        assert_eq!((issues[1].s_start, issues[1].s_end), (0.9, 0.9));
        assert_eq!((issues[2].s_start, issues[2].s_end), (0.4, 0.6));
    }
}
