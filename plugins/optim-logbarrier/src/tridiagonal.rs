//! Symmetric tridiagonal solves by the Thomas algorithm (eq. B.8–B.10).
//!
//! `H = LU` with L lower bidiagonal and U unit upper bidiagonal: forward
//! substitution gives z (eq. B.9), back substitution Δb (eq. B.10). O(n).
//!
//! [`solve_spd`] runs the elimination from both ends at once (a "twisted"
//! factorisation, `H = N D Nᵀ` with N unit lower bidiagonal above the middle
//! row and unit upper bidiagonal below it): the same O(n) work as Thomas, but
//! two independent recurrences of length n/2 instead of one of length n, so
//! the divisions of the pivot recurrence overlap. By Sylvester's law of
//! inertia H is positive definite exactly when every pivot of D is positive,
//! as with Thomas.

/// Solves `H x = rhs` for the symmetric tridiagonal `H` with diagonal `diag`
/// (length n) and off-diagonal `off` (length n−1), writing x into `x`.
/// `scratch` needs length n. Returns `false` if a pivot is not positive and
/// finite (H not positive definite, or singular): then `x` is unspecified.
///
/// ```
/// use rpar_optim_logbarrier::tridiagonal::solve_spd;
/// // [2 1 0; 1 2 1; 0 1 2] x = [4, 8, 8] → x = [1, 2, 3]
/// let mut x = [0.0; 3];
/// let mut w = [0.0; 3];
/// assert!(solve_spd(&[2.0, 2.0, 2.0], &[1.0, 1.0], &[4.0, 8.0, 8.0], &mut x, &mut w));
/// assert!((x[0] - 1.0).abs() < 1e-14 && (x[1] - 2.0).abs() < 1e-14 && (x[2] - 3.0).abs() < 1e-14);
/// ```
pub fn solve_spd(diag: &[f64], off: &[f64], rhs: &[f64], x: &mut [f64], scratch: &mut [f64]) -> bool {
    let n = diag.len();
    if n == 0 {
        return true;
    }
    if off.len() + 1 != n || rhs.len() != n || x.len() < n || scratch.len() < n {
        return false;
    }
    let (x, scratch) = (&mut x[..n], &mut scratch[..n]);
    let good = |p: f64| p > 0.0 && p.is_finite();
    // Twist row t: rows 0..t are eliminated downwards, rows t+1..n upwards.
    let t = n / 2;
    // scratch[k] = 1/pivot_k; x[k] holds the eliminated right-hand side.
    // Top: pivot_0 = d_0, pivot_k = d_k − e_{k−1}²/pivot_{k−1} (k < t).
    // Bottom: pivot_{n−1} = d_{n−1}, pivot_k = d_k − e_k²/pivot_{k+1} (k > t).
    let mut ok = true;
    // The pivot recurrence divides by the previous pivot directly (its
    // inverse, for the substitutions, is off the critical path).
    let (mut p_top, mut ip_top, mut z_top) = (1.0, 0.0, 0.0);
    let (mut p_bot, mut ip_bot, mut z_bot) = (1.0, 0.0, 0.0);
    let steps = t.max(n - 1 - t);
    for s in 0..steps {
        if s < t {
            let k = s;
            let (p, z) = if k == 0 { (diag[0], rhs[0]) } else { (diag[k] - off[k - 1] * off[k - 1] / p_top, rhs[k] - off[k - 1] * ip_top * z_top) };
            ok &= good(p);
            p_top = p;
            ip_top = 1.0 / p;
            z_top = z;
            scratch[k] = ip_top;
            x[k] = z;
        }
        if s < n - 1 - t {
            let k = n - 1 - s;
            let (p, z) = if s == 0 { (diag[k], rhs[k]) } else { (diag[k] - off[k] * off[k] / p_bot, rhs[k] - off[k] * ip_bot * z_bot) };
            ok &= good(p);
            p_bot = p;
            ip_bot = 1.0 / p;
            z_bot = z;
            scratch[k] = ip_bot;
            x[k] = z;
        }
    }
    // The twist row couples both halves.
    let mut p = diag[t];
    let mut z = rhs[t];
    if t > 0 {
        p -= off[t - 1] * off[t - 1] * scratch[t - 1];
        z -= off[t - 1] * scratch[t - 1] * x[t - 1];
    }
    if t + 1 < n {
        p -= off[t] * off[t] * scratch[t + 1];
        z -= off[t] * scratch[t + 1] * x[t + 1];
    }
    if !(ok && good(p)) {
        return false;
    }
    x[t] = z / p;
    // Back substitution outwards from the twist.
    for k in (0..t).rev() {
        x[k] = (x[k] - off[k] * x[k + 1]) * scratch[k];
    }
    for k in t + 1..n {
        x[k] = (x[k] - off[k - 1] * x[k - 1]) * scratch[k];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_random_diagonally_dominant_system() {
        let n = 50;
        let diag: Vec<f64> = (0..n).map(|k| 3.0 + (k as f64 * 0.37).sin()).collect();
        let off: Vec<f64> = (0..n - 1).map(|k| (k as f64 * 0.91).cos()).collect();
        let truth: Vec<f64> = (0..n).map(|k| (k as f64).sqrt() - 2.0).collect();
        let rhs: Vec<f64> = (0..n)
            .map(|k| {
                let mut r = diag[k] * truth[k];
                if k > 0 {
                    r += off[k - 1] * truth[k - 1];
                }
                if k + 1 < n {
                    r += off[k] * truth[k + 1];
                }
                r
            })
            .collect();
        let (mut x, mut w) = (vec![0.0; n], vec![0.0; n]);
        assert!(solve_spd(&diag, &off, &rhs, &mut x, &mut w));
        for k in 0..n {
            assert!((x[k] - truth[k]).abs() < 1e-12);
        }
    }

    #[test]
    fn every_size_matches_the_product_and_indefinite_halves_are_refused() {
        for n in 1usize..12 {
            let diag: Vec<f64> = (0..n).map(|k| 2.5 + (k as f64 * 0.7).cos()).collect();
            let off: Vec<f64> = (0..n.saturating_sub(1)).map(|k| 0.9 * (k as f64 * 1.3).sin()).collect();
            let truth: Vec<f64> = (0..n).map(|k| 1.0 - 0.3 * k as f64).collect();
            let rhs: Vec<f64> = (0..n)
                .map(|k| diag[k] * truth[k] + if k > 0 { off[k - 1] * truth[k - 1] } else { 0.0 } + if k + 1 < n { off[k] * truth[k + 1] } else { 0.0 })
                .collect();
            let (mut x, mut w) = (vec![0.0; n], vec![0.0; n]);
            assert!(solve_spd(&diag, &off, &rhs, &mut x, &mut w), "n = {n}");
            for k in 0..n {
                assert!((x[k] - truth[k]).abs() < 1e-12, "n = {n}, k = {k}");
            }
            // A negative pivot in either half, or at the twist, is detected.
            for bad in 0..n {
                let mut d = diag.clone();
                d[bad] = -1.0;
                assert!(!solve_spd(&d, &off, &rhs, &mut x, &mut w), "n = {n}, bad = {bad}");
            }
        }
    }

    #[test]
    fn refuses_an_indefinite_matrix() {
        let (mut x, mut w) = ([0.0; 2], [0.0; 2]);
        assert!(!solve_spd(&[1.0, 1.0], &[2.0], &[1.0, 1.0], &mut x, &mut w));
        assert!(!solve_spd(&[f64::NAN, 1.0], &[0.0], &[1.0, 1.0], &mut x, &mut w));
    }
}
