//! The statistics of the study report: mean and standard error, the paired
//! t-test and the Wilcoxon signed-rank test (p-values from `statrs`).

use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// Mean and standard error of the mean (sample standard deviation / √n).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanSe {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Standard error (NaN for n < 2).
    pub se: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// Mean, standard error, min and max of `xs`; `None` when empty.
pub fn mean_se(xs: &[f64]) -> Option<MeanSe> {
    let n = xs.len();
    if n == 0 {
        return None;
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    let se = if n < 2 { f64::NAN } else { (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt() / (n as f64).sqrt() };
    let (min, max) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
    Some(MeanSe { n, mean, se, min, max })
}

/// A paired test's statistic and two-sided p-value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TestResult {
    /// Pairs used.
    pub n: usize,
    /// The statistic: t for the t-test, W⁺ (sum of positive ranks) for Wilcoxon.
    pub statistic: f64,
    /// Two-sided p-value.
    pub p: f64,
}

/// Paired t-test of `a − b` (two-sided); `None` with fewer than 2 pairs or
/// identical differences (the statistic is undefined).
pub fn paired_t(a: &[f64], b: &[f64]) -> Option<TestResult> {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let s = mean_se(&d)?;
    if !(s.se.is_finite() && s.se > 0.0) {
        return None;
    }
    let t = s.mean / s.se;
    let dist = StudentsT::new(0.0, 1.0, (s.n - 1) as f64).ok()?;
    Some(TestResult { n: s.n, statistic: t, p: (2.0 * dist.cdf(-t.abs())).min(1.0) })
}

/// Wilcoxon signed-rank test of `a − b` (two-sided): zero differences
/// dropped, tied |d| given their mean rank; the exact null distribution of
/// W⁺ for n ≤ 25 without ties, else the normal approximation with the tie
/// correction and a continuity correction. `None` when every difference is zero.
pub fn wilcoxon_signed_rank(a: &[f64], b: &[f64]) -> Option<TestResult> {
    let mut d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).filter(|v| *v != 0.0).collect();
    let n = d.len();
    if n == 0 {
        return None;
    }
    d.sort_by(|x, y| x.abs().total_cmp(&y.abs()));
    let mut ranks = vec![0.0; n];
    let mut ties = Vec::new();
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && d[j + 1].abs() == d[i].abs() {
            j += 1;
        }
        let r = (i + j) as f64 / 2.0 + 1.0;
        ranks[i..=j].iter_mut().for_each(|x| *x = r);
        if j > i {
            ties.push((j - i + 1) as f64);
        }
        i = j + 1;
    }
    let w_plus: f64 = d.iter().zip(&ranks).filter(|(v, _)| **v > 0.0).map(|(_, r)| r).sum();
    let total = (n * (n + 1)) as f64 / 2.0;
    let p = if n <= 25 && ties.is_empty() {
        // Exact: counts of subsets of {1..n} by rank sum.
        let max = n * (n + 1) / 2;
        let mut counts = vec![0f64; max + 1];
        counts[0] = 1.0;
        for k in 1..=n {
            for s in (k..=max).rev() {
                counts[s] += counts[s - k];
            }
        }
        let all = 2f64.powi(n as i32);
        let w = w_plus.min(total - w_plus).round() as usize;
        let tail: f64 = counts[..=w].iter().sum::<f64>() / all;
        (2.0 * tail).min(1.0)
    } else {
        let mean = total / 2.0;
        let tie: f64 = ties.iter().map(|t| t * t * t - t).sum::<f64>() / 48.0;
        let var = (n * (n + 1) * (2 * n + 1)) as f64 / 24.0 - tie;
        let z = ((w_plus - mean).abs() - 0.5).max(0.0) / var.sqrt();
        let normal = Normal::new(0.0, 1.0).ok()?;
        (2.0 * normal.cdf(-z)).min(1.0)
    };
    Some(TestResult { n, statistic: w_plus, p })
}
