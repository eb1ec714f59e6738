//! tanh as a candle custom op with a rational approximation (Eigen's `generic_fast_tanh_float`,
//! accurate to a few float ulps) that the compiler vectorises.
//!
//! Why: candle's CPU `tanh` calls libm's scalar `tanhf` per element; profiling PPO's update on
//! 64-64 tanh networks showed `tanhf` and the `expm1f` it calls taking 36 % of all time.
use candle_core::{CpuStorage, CustomOp1, Layout, Result, Shape, Tensor};

/// Elementwise tanh of an f32 slice (8-wide AVX2 where the CPU has it; same result either way,
/// as for [`crate::fast_exp::elu_in_place`]).
pub fn tanh_slice(x: &[f32], out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 was just detected.
        return unsafe { tanh_avx2(x, out) };
    }
    tanh_portable(x, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn tanh_avx2(x: &[f32], out: &mut [f32]) {
    tanh_portable(x, out)
}

#[inline(always)]
fn tanh_portable(x: &[f32], out: &mut [f32]) {
    const A: [f32; 7] = [
        4.893_524_6e-3,
        6.372_619_3e-4,
        1.485_722_4e-5,
        5.122_297e-8,
        -8.604_672e-11,
        2.000_188e-13,
        -2.760_768_5e-16,
    ];
    const B: [f32; 4] = [4.893_525e-3, 2.268_434_6e-3, 1.185_347e-4, 1.198_258_4e-6];
    for (o, &a) in out.iter_mut().zip(x) {
        let x = a.clamp(-7.905_311, 7.905_311);
        let x2 = x * x;
        let mut p = x2 * A[6] + A[5];
        p = x2 * p + A[4];
        p = x2 * p + A[3];
        p = x2 * p + A[2];
        p = x2 * p + A[1];
        p = x2 * p + A[0];
        p *= x;
        let mut q = x2 * B[3] + B[2];
        q = x2 * q + B[1];
        q = x2 * q + B[0];
        *o = if a.abs() < 4e-4 { a } else { p / q };
    }
}

/// The custom op; its gradient is grad · (1 − tanh²).
pub struct FastTanh;

impl CustomOp1 for FastTanh {
    fn name(&self) -> &'static str {
        "fast-tanh"
    }

    fn cpu_fwd(&self, storage: &CpuStorage, layout: &Layout) -> Result<(CpuStorage, Shape)> {
        let CpuStorage::F32(data) = storage else {
            candle_core::bail!("fast-tanh supports f32 only");
        };
        let Some((a, b)) = layout.contiguous_offsets() else {
            candle_core::bail!("fast-tanh needs a contiguous tensor");
        };
        let mut out = vec![0.0f32; b - a];
        tanh_slice(&data[a..b], &mut out);
        Ok((CpuStorage::F32(out), layout.shape().clone()))
    }

    fn bwd(&self, _arg: &Tensor, res: &Tensor, grad_res: &Tensor) -> Result<Option<Tensor>> {
        let one_minus = (res.sqr()?.neg()? + 1.0)?;
        Ok(Some(grad_res.mul(&one_minus)?))
    }
}

/// tanh of a tensor: the fast op on CPU f32 tensors, candle's own elsewhere (e.g. CUDA).
pub fn tanh(x: &Tensor) -> Result<Tensor> {
    if x.device().is_cpu() && x.dtype() == candle_core::DType::F32 {
        x.contiguous()?.apply_op1(FastTanh)
    } else {
        x.tanh()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};

    #[test]
    fn the_avx2_path_gives_the_portable_result() {
        let x: Vec<f32> = (-10_000..=10_000).map(|i| i as f32 * 1e-3).collect();
        let (mut a, mut b) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        tanh_slice(&x, &mut a);
        tanh_portable(&x, &mut b);
        assert!(a.iter().zip(&b).all(|(p, q)| p.to_bits() == q.to_bits()));
    }

    #[test]
    fn matches_tanh_to_float_precision() {
        let x: Vec<f32> = (-4000..=4000)
            .map(|i| i as f32 * 0.0025)
            .chain([30.0, -30.0, 1e-5])
            .collect();
        let mut y = vec![0.0; x.len()];
        tanh_slice(&x, &mut y);
        let worst = x
            .iter()
            .zip(&y)
            .map(|(&a, &b)| ((a as f64).tanh() - b as f64).abs())
            .fold(0.0, f64::max);
        // Float32's ulp just below 1 is 6e-8: the approximation stays within 7 ulps (Eigen's
        // rational form; measured worst here 3.5e-7 near |x| ≈ 1).
        assert!(worst < 4.2e-7, "max error {worst}");
    }

    #[test]
    fn gradient_is_one_minus_tanh_squared() {
        let v =
            Var::from_tensor(&Tensor::new(&[0.3f32, -1.2, 2.0], &Device::Cpu).unwrap()).unwrap();
        let y = tanh(v.as_tensor()).unwrap().sum_all().unwrap();
        let g = y
            .backward()
            .unwrap()
            .get(v.as_tensor())
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        for (gi, x) in g.iter().zip([0.3f64, -1.2, 2.0]) {
            assert!(
                (*gi as f64 - (1.0 - x.tanh().powi(2))).abs() < 1e-6,
                "{g:?}"
            );
        }
    }
}
