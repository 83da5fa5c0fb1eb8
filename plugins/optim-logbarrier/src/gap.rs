//! The certified lower bound from the barrier's duality gap.
//!
//! Write the discretised problem (midpoint formulation, no viscous friction)
//! as `min f0(b) s.t. f_k(b) ≤ 0, b ≥ 0` with `f0(b) = Σ 2Δs/(√b_i + √b_{i+1})`
//! (convex on b ≥ 0: √b_i + √b_{i+1} is concave and positive, and 1/u is
//! convex decreasing) and every `f_k` affine in b (τ̄ − τ, τ − τ̲ and
//! q̇max² − q'² b̄). The barrier problem is `min f0 + Σ_k w_k (−log(−f_k))`
//! with `w_k = κ_τ/(2·ndof·N)` for the two terms of every moving torque and
//! `κ_v/(2·ndof·N)` for every velocity term (eq. 4.20–4.24: the constants
//! inside the logarithms do not matter).
//!
//! At the barrier minimiser `b̂` the gradient is `r = ∇f0 + Σ λ̂_k ∇f_k` with
//! `λ̂_k = w_k / (−f_k(b̂)) > 0`, and `r = 0` exactly at the minimiser. For any
//! feasible b (in particular the optimum b*), since `L(·, λ̂) = f0 + Σ λ̂_k f_k`
//! is convex and `λ̂_k f_k(b) ≤ 0`:
//!
//! ```text
//! T* = f0(b*) ≥ L(b*, λ̂) ≥ L(b̂, λ̂) + r·(b* − b̂) = f0(b̂) − Σ_k w_k + r·(b* − b̂)
//! ```
//!
//! because `λ̂_k f_k(b̂) = −w_k`. With the exact ranges `0 ≤ b*_i ≤ B_i` of the
//! feasible set (from the reachability passes), `r·(b* − b̂) ≥ −ε` with
//! `ε = Σ_i max(r_i b̂_i, −r_i (B_i − b̂_i))`, so
//!
//! ```text
//! T* ≥ T(b̂) − Σ_k w_k − ε  ≥  T(b̂) − (κ_τ + κ_v/2) − ε.
//! ```
//!
//! `Σ_k w_k ≤ κ_τ + κ_v/2` (N·ndof·2 torque terms of weight κ_τ/(2·ndof·N),
//! N·ndof velocity terms of κ_v/(2·ndof·N)): the thesis' reading of κ as
//! "the maximum gap" (§4.4.4.1) is exact for the torque barrier; the velocity
//! barrier adds κ_v/2.
//!
//! With viscous friction `τ = … + v√b̄` is concave (v > 0) or convex (v < 0)
//! in b, so one of `τ ≤ τ̄`, `τ ≥ τ̲` is not a convex constraint, the problem
//! is not convex and no bound is certified (`None`).

use crate::barrier::{BarrierProblem, Weights};

/// The certified bound and its parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GapCertificate {
    /// T(b̂), the duration at the barrier solution.
    pub duration: f64,
    /// The certified lower bound on T* (s).
    pub lower_bound: f64,
    /// Σ w_k over the non-constant barrier terms.
    pub barrier_weights: f64,
    /// ε, the term for the non-zero residual gradient.
    pub residual_term: f64,
}

impl GapCertificate {
    /// The absolute gap bound T(b̂) − lower bound (s).
    pub fn gap(&self) -> f64 {
        self.duration - self.lower_bound
    }
}

/// Certifies `b` (a barrier iterate with gradient `grad` over the free
/// variables b_1 … b_{N−1}) against the upper bounds `upper` (length N+1).
pub fn certify(p: &BarrierProblem, w: Weights, b: &[f64], grad: &[f64], upper: &[f64]) -> Option<GapCertificate> {
    if p.viscous || grad.len() + 1 != p.n || upper.len() != p.n + 1 {
        return None;
    }
    let eps = residual_term(b, grad, upper);
    if !eps.is_finite() {
        return None;
    }
    let duration = p.duration(b);
    let barrier_weights = p.barrier_weight_sum(w);
    let roundoff = roundoff(p, duration);
    Some(GapCertificate {
        duration,
        // T* ≥ 0 holds trivially; a negative bound (large κ) says nothing more.
        lower_bound: (duration - barrier_weights - eps - roundoff).max(0.0),
        barrier_weights,
        residual_term: eps,
    })
}

/// ε = Σ_i max(r_i b_i, −r_i (B_i − b_i)): how far the linear term r·(b* − b)
/// can fall below 0 over the box 0 ≤ b* ≤ B, for the residual `grad` over
/// the free variables b_1 … b_{N−1}.
pub(crate) fn residual_term(b: &[f64], grad: &[f64], upper: &[f64]) -> f64 {
    grad.iter()
        .enumerate()
        .map(|(k, r)| {
            let (bi, ub) = (b[k + 1], upper[k + 1]);
            if *r >= 0.0 { r * bi } else { -r * (ub - bi).max(0.0) }
        })
        .sum()
}

/// A few ulps of the sum T(b) = Σ 2Δs/(√b_i + √b_{i+1}): the bound's guard
/// against round-off in the duration itself.
pub(crate) fn roundoff(p: &BarrierProblem, duration: f64) -> f64 {
    4.0 * p.n as f64 * f64::EPSILON * duration
}
