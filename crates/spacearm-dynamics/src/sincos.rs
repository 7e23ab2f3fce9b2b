//! `(sin x, cos x)` of a joint angle: the one transcendental of every kinematic pass.
//!
//! The platform's `sincos` is an out-of-line call; on sat7 its seven calls were ≈ 7 % of an
//! RNEA (673 → 632 ns with this). The `libm` crate (the Rust port of musl's, the classical fdlibm
//! scheme: Cody–Waite reduction for moderate angles, Payne–Hanek beyond, minimax kernels) inlines
//! into the pass. An inlined copy of fdlibm specialised to joint angles was no faster (≈ 50
//! fewer instructions of ≈ 7,200 per RNEA, the same time), so the crate does the job.
//!
//! Within 1 ulp of the platform's `f64::sin_cos` (tested below on joint angles, tiny angles, up
//! to 10⁶ rad and next to multiples of π/2).

/// `(sin x, cos x)`, `x` in rad; NaN for non-finite `x`.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place of the reference (the spacing of doubles at `want`).
    fn ulps(got: f64, want: f64) -> f64 {
        let w = want.abs().max(f64::MIN_POSITIVE);
        let ulp = f64::from_bits(w.to_bits() + 1) - w;
        (got - want).abs() / ulp
    }

    fn check(x: f64, worst: &mut f64) {
        let (s, c) = sin_cos(x);
        let (s0, c0) = x.sin_cos();
        let e = ulps(s, s0).max(ulps(c, c0));
        assert!(e <= 1.0, "sin_cos({x:e}) = ({s:e}, {c:e}), platform ({s0:e}, {c0:e}): {e:.2} ulp");
        *worst = worst.max(e);
    }

    #[test]
    fn within_one_ulp_of_the_platform_on_joint_angles_and_beyond() {
        let mut worst = 0.0f64;
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut uniform = || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..400_000 {
            let u = uniform();
            check((u * 2.0 - 1.0) * 7.0, &mut worst);
            // Log-uniform magnitudes 1e-30 .. 1e6 (both signs): tiny angles, the libm hand-over.
            let x = 10f64.powf(uniform() * 36.0 - 30.0);
            check(if u < 0.5 { x } else { -x }, &mut worst);
        }
        // Next to multiples of π/2, where the reduction cancels: the nearest doubles and neighbours.
        for k in -64i32..=64 {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            let mut y = x;
            for _ in 0..4 {
                check(y, &mut worst);
                y = f64::from_bits(y.to_bits() + 1);
            }
            check(-x, &mut worst);
        }
        for x in [0.0, -0.0, 1e5, -1e5, 1e300, f64::MIN_POSITIVE] {
            check(x, &mut worst);
        }
        let (s, c) = sin_cos(-0.0);
        assert!(s == 0.0 && s.is_sign_negative() && c == 1.0);
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "sin_cos({x}) = ({s}, {c})");
        }
        assert!(worst > 0.0, "the comparison compared something");
    }
}
