//! A vectorisable eˣ for f32 (libm's `expf`/`expm1f` are scalar calls): 2^(x·log₂e) split into
//! an integer power of two, set in the exponent bits, and 2^f for |f| ≤ ½ by its degree-6 Taylor
//! polynomial (truncation error (½·ln 2)⁷/7! ≈ 1.2e-7 relative). Rounding of x·log₂e in f32 adds
//! up to ~1e-5 relative error at |x| near 88 (measured worst 9.8e-6 over [−87, 88]); for ELU's
//! x ≤ 0 the absolute error of eˣ − 1 stays below 1e-6.
//!
//! Used for ELU in the fused layer op, where libm's `expm1f` took a third of a representation
//! training step.

/// eˣ, relative error below 1.5e-5 for x in [−87, 88] (clamped outside).
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    let t = x.clamp(-87.0, 88.0) * std::f32::consts::LOG2_E;
    // Round to nearest without a call: adding 1.5·2²³ pushes the fraction out of the mantissa,
    // whose low bits then hold n itself (bits 0x4B40_0000 + n for |n| < 2²²): reading n from
    // the bits instead of an `as i32` cast (saturating, hence scalar) keeps the loop vectorised.
    let r = t + 12_582_912.0;
    let n_int = r.to_bits() as i32 - 0x4B40_0000;
    let n = r - 12_582_912.0;
    let f = t - n;
    let p = 1.0
        + f * (std::f32::consts::LN_2
            + f * (0.240_226_5
                + f * (0.055_504_11
                    + f * (0.009_618_129 + f * (0.001_333_355 + f * 0.000_154_035_3)))));
    p * f32::from_bits(((n_int + 127) << 23) as u32)
}

crate::simd::wide_fn!(
    /// ELU (α = 1) in place: x if x > 0, else eˣ − 1. 16-wide with AVX-512F, 8-wide with AVX2
    /// where the CPU has them; the result is the same on every path (`crate::simd`).
    pub fn elu_in_place(v: &mut [f32]) => elu_portable
);

#[inline(always)]
fn elu_portable(v: &mut [f32]) {
    for x in v {
        let e = exp(x.min(0.0)) - 1.0;
        // NaN stays NaN (it fails `x <= 0`), so that it reaches the loss.
        *x = if *x <= 0.0 { e } else { *x };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wide_path_gives_the_portable_result() {
        let x: Vec<f32> = (-40_000..=40_000).map(|i| i as f32 * 1e-3).collect();
        let (mut a, mut b) = (x.clone(), x);
        elu_in_place(&mut a);
        elu_portable(&mut b);
        assert!(a.iter().zip(&b).all(|(p, q)| p.to_bits() == q.to_bits()));
    }

    #[test]
    fn matches_libm_exp() {
        let mut worst = 0.0f64;
        for i in -87_000..=88_000 {
            let x = i as f32 * 1e-3;
            let (a, b) = (exp(x) as f64, (x as f64).exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 1.5e-5, "worst relative error {worst}");
        // ELU's range: absolute error of eˣ − 1 for x in [−20, 0].
        let worst_abs = (0..=20_000)
            .map(|i| {
                let x = -(i as f32) * 1e-3;
                ((exp(x) - 1.0) as f64 - (x as f64).exp_m1()).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst_abs < 1e-6, "worst absolute error {worst_abs}");
        let mut v = vec![-20.0, -1.0, -1e-4, 0.0, 0.5, 3.0];
        elu_in_place(&mut v);
        let want = [
            (-20f64).exp_m1(),
            (-1f64).exp_m1(),
            (-1e-4f64).exp_m1(),
            0.0,
            0.5,
            3.0,
        ];
        for (a, b) in v.iter().zip(want) {
            assert!((*a as f64 - b).abs() < 2e-7, "{a} vs {b}");
        }
    }
}
