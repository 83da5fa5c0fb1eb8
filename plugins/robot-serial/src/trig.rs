//! `sin` and `cos` of a joint angle together, inline: the forward
//! dynamics evaluates five of them per call, and the library's `sincos`
//! (a call, ≈ 14 ns here) was an eighth of the call. Used by the D-H
//! kernels (forward dynamics, path coefficients), where their AVX2 build
//! overlaps the two polynomials; their plain build (CPUs without AVX2) uses
//! it too. In the general-frame joint transform and the FK/IK of the plain
//! x86-64 build it measured slower than the library call (path coefficients
//! 450 → 483 ns, IK 1.66 → 1.82 µs when tried there), so those keep libm.
//!
//! Reduction by π/2 in two parts (Cody–Waite): `π/2 = P1 + P2 + 3.5·10⁻²⁷`
//! with P1 of at most 33 significant bits, so `k·P1` is exact for |k| < 2²⁰
//! and the reduced angle is off by at most |k|·3.5·10⁻²⁷ rad. On |r| ≤ π/4
//! the Taylor polynomials to r¹⁵ (sin) and r¹⁶ (cos) truncate below
//! 7·10⁻¹⁷. The result is within 2.5·10⁻¹⁶ of the library's in absolute
//! terms; near a zero of sin or cos (x ≈ kπ/2) that is many ulps of the tiny
//! result (cos(π/2 as f64) is 6.1232339954e-17 against libm's
//! 6.1232339957e-17), which no dynamics term can tell. Outside
//! |x| ≤ [`REDUCED_RANGE`] (and for NaN, ±∞) the library call.

/// Beyond this |x| (rad) the library's `sin_cos` is used.
pub const REDUCED_RANGE: f64 = 524_288.0; // 2^19 rad: |k| < 2^19·2/π < 2^20

/// π/2 truncated to 33 bits (the last two are zero).
const P1: f64 = 1.570_796_326_734_125_6;
/// π/2 − P1 to 53 bits.
const P2: f64 = 6.077_100_506_506_192e-11;

/// `(sin x, cos x)`, within 2.5e-16 (absolute) of the library's.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if !(x.abs() <= REDUCED_RANGE) {
        return x.sin_cos();
    }
    // Round to nearest by adding and removing 1.5·2⁵² (exact for |k| < 2⁵¹):
    // `f64::round` is a library call on x86-64 without SSE4.1.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let k = (x * std::f64::consts::FRAC_2_PI + SHIFT) - SHIFT;
    let r = (x - k * P1) - k * P2;
    let r2 = r * r;
    // sin r = r Σ (−1)ⁿ r²ⁿ/(2n+1)!,  cos r = Σ (−1)ⁿ r²ⁿ/(2n)!  (Horner in r²).
    let s = r
        * (1.0
            + r2 * (-1.0 / 6.0
                + r2 * (1.0 / 120.0
                    + r2 * (-1.0 / 5040.0
                        + r2 * (1.0 / 362_880.0
                            + r2 * (-1.0 / 39_916_800.0 + r2 * (1.0 / 6_227_020_800.0 + r2 * (-1.0 / 1_307_674_368_000.0))))))));
    let c = 1.0
        + r2 * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0
                    + r2 * (1.0 / 40_320.0
                        + r2 * (-1.0 / 3_628_800.0
                            + r2 * (1.0 / 479_001_600.0 + r2 * (-1.0 / 87_178_291_200.0 + r2 * (1.0 / 20_922_789_888_000.0))))))));
    // The quadrant k mod 4 (k is an integer below 2^20 in magnitude).
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within 2.5e-16 (absolute) of the library everywhere a joint angle can be.
    #[test]
    fn agrees_with_the_library() {
        let mut worst = 0.0f64;
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            worst = worst.max((s - ls).abs()).max((c - lc).abs());
        };
        for i in -200_000..=200_000 {
            check(i as f64 * 1e-4); // ±20 rad, every 0.1 mrad
        }
        for _ in 0..200_000 {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            check((2.0 * u - 1.0) * REDUCED_RANGE);
        }
        for k in -8..=8 {
            let x = k as f64 * std::f64::consts::FRAC_PI_4;
            check(x);
            check(f64::from_bits(x.to_bits() + 1));
        }
        assert!(worst <= 2.5e-16, "worst deviation {worst:e}");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits(), "sin(−0) = −0");
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
        let big = 1e9;
        assert_eq!(sin_cos(big), big.sin_cos());
    }
}
