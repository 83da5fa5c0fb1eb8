//! Damped Newton's method on the first-order conditions J(b) = 0 (eq. B.4),
//! with the tridiagonal Hessian (eq. B.5, B.8–B.10) and a backtracking line
//! search that never leaves the strictly feasible set (App. B, steps 2–5).

use crate::barrier::{BarrierProblem, Weights};
use crate::tridiagonal;

/// Line-search and stopping parameters (Table B-1: ξ, δ, η, γ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonSettings {
    /// ξ: stop when ‖J(b)‖₂ < ξ.
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// η ∈ (0, 1): step shrink factor.
    pub shrink: f64,
    /// γ: Armijo sufficient-decrease parameter.
    pub armijo: f64,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        Self { tolerance: 1e-9, max_iterations: 200, shrink: 0.5, armijo: 1e-4 }
    }
}

/// What a Newton run did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonReport {
    /// Newton steps taken.
    pub iterations: usize,
    /// ‖J(b)‖₂ at the returned b.
    pub grad_norm: f64,
    /// Whether the tolerance was met.
    pub converged: bool,
}

/// Reusable buffers (no allocation inside the loop).
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    grad: Vec<f64>,
    diag: Vec<f64>,
    off: Vec<f64>,
    dir: Vec<f64>,
    rhs: Vec<f64>,
    scratch: Vec<f64>,
    trial: Vec<f64>,
    tgrad: Vec<f64>,
    tdiag: Vec<f64>,
    toff: Vec<f64>,
    inv: Vec<f64>,
    tinv: Vec<f64>,
}

impl Workspace {
    fn resize(&mut self, m: usize, n: usize) {
        for v in [&mut self.grad, &mut self.diag, &mut self.dir, &mut self.rhs, &mut self.scratch, &mut self.tgrad, &mut self.tdiag] {
            v.resize(m, 0.0);
        }
        self.off.resize(m.saturating_sub(1), 0.0);
        self.toff.resize(m.saturating_sub(1), 0.0);
        self.trial.resize(n + 1, 0.0);
    }

    fn resize_inv(&mut self, len: usize) {
        self.inv.resize(len, 0.0);
        self.tinv.resize(len, 0.0);
    }

    /// Bytes held by the buffers (capacity).
    pub(crate) fn capacity_bytes(&self) -> usize {
        [
            &self.grad, &self.diag, &self.off, &self.dir, &self.rhs, &self.scratch, &self.trial, &self.tgrad, &self.tdiag, &self.toff, &self.inv,
            &self.tinv,
        ]
        .iter()
        .map(|v| v.capacity())
        .sum::<usize>()
            * size_of::<f64>()
    }

    /// The gradient at the last evaluated point (free variables).
    pub fn gradient(&self) -> &[f64] {
        &self.grad
    }

    /// The Hessian (diagonal, off-diagonal) at the last evaluated point.
    pub fn hessian(&self) -> (&[f64], &[f64]) {
        (&self.diag, &self.off)
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Minimises Ω(b) from the strictly feasible `b` (modified in place).
/// Returns `None` if `b` is not strictly feasible.
pub fn minimize(
    p: &BarrierProblem,
    w: Weights,
    b: &mut [f64],
    s: &NewtonSettings,
    ws: &mut Workspace,
) -> Option<NewtonReport> {
    let m = p.n_free();
    ws.resize(m, p.n);
    ws.resize_inv(3 * p.n * p.ndof);
    let mut f = p.evaluate_fused(b, w, &mut ws.grad, &mut ws.diag, &mut ws.off, &mut ws.inv)?;
    let mut iterations = 0;
    loop {
        let gn = norm(&ws.grad);
        if gn < s.tolerance || m == 0 {
            return Some(NewtonReport { iterations, grad_norm: gn, converged: true });
        }
        if iterations >= s.max_iterations {
            return Some(NewtonReport { iterations, grad_norm: gn, converged: false });
        }
        // Newton direction: H Δb = −J (eq. B.5), regularised if H is not PD.
        for k in 0..m {
            ws.rhs[k] = -ws.grad[k];
        }
        let mut reg = 0.0;
        let dmax = ws.diag.iter().fold(0.0f64, |a, d| a.max(d.abs())).max(1e-300);
        // Bounded: 1e-12 · 100^k passes 1e6 within 10 tries, and a
        // non-finite diagonal (overflowing weights) ends it at once.
        for _ in 0..12 {
            let solved = if reg > 0.0 {
                for k in 0..m {
                    ws.tdiag[k] = ws.diag[k] + reg;
                }
                tridiagonal::solve_spd(&ws.tdiag, &ws.off, &ws.rhs, &mut ws.dir, &mut ws.scratch)
            } else {
                tridiagonal::solve_spd(&ws.diag, &ws.off, &ws.rhs, &mut ws.dir, &mut ws.scratch)
            };
            if solved {
                break;
            }
            reg = if reg == 0.0 { 1e-12 * dmax } else { reg * 100.0 };
            if !(reg.is_finite() && reg <= 1e6 * dmax) {
                // Fall back to steepest descent.
                ws.dir.copy_from_slice(&ws.rhs);
                break;
            }
        }
        let mut slope: f64 = ws.grad.iter().zip(&ws.dir).map(|(g, d)| g * d).sum();
        if slope.is_nan() || slope >= 0.0 {
            ws.dir.copy_from_slice(&ws.rhs);
            slope = -gn * gn;
        }
        // Backtracking from the largest strictly feasible step ≤ 1.
        let mut delta = p.max_step_cached(b, &ws.dir, 1.0, &ws.inv);
        let mut accepted = false;
        for _ in 0..80 {
            ws.trial.copy_from_slice(b);
            for k in 0..m {
                ws.trial[k + 1] += delta * ws.dir[k];
            }
            // One evaluation with derivatives per trial (most first trials are accepted).
            if let Some(ft) = p.evaluate_fused(&ws.trial, w, &mut ws.tgrad, &mut ws.tdiag, &mut ws.toff, &mut ws.tinv) {
                let sufficient = ft <= f + s.armijo * delta * slope;
                // Near the optimum the decrease drowns in round-off: then
                // accept a step that reduces the gradient norm instead.
                let roundoff = 64.0 * f64::EPSILON * f.abs().max(1.0);
                if sufficient || (ft <= f + roundoff && norm(&ws.tgrad) < gn) {
                    b.copy_from_slice(&ws.trial);
                    std::mem::swap(&mut ws.grad, &mut ws.tgrad);
                    std::mem::swap(&mut ws.diag, &mut ws.tdiag);
                    std::mem::swap(&mut ws.off, &mut ws.toff);
                    std::mem::swap(&mut ws.inv, &mut ws.tinv);
                    f = ft;
                    accepted = true;
                    break;
                }
            }
            delta *= s.shrink;
            if delta < 1e-18 {
                break;
            }
        }
        iterations += 1;
        if !accepted {
            return Some(NewtonReport { iterations, grad_norm: gn, converged: false });
        }
    }
}
