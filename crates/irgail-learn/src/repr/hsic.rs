//! A kernel independence penalty between the posterior means and c (`hsic > 0`; a labelled
//! deviation from the paper, issue 12): the biased Hilbert–Schmidt independence criterion
//! HSIC(μ, c) = tr(K H L H) / n² of one batch (Gretton et al., ALT 2005), with Gaussian kernels
//! K_ij = exp(−‖μ̃_i − μ̃_j‖² / h_z) on the batch-standardised means μ̃ and
//! L_ij = exp(−‖c_i − c_j‖² / h_c) on the (scaled) configurations, H the centring matrix.
//!
//! Why beside MINE and the adversarial probe: HSIC is a closed-form statistic of the batch,
//! with no critic network to fit. MINE's critic, on 24 rows per robot, under-read the
//! dependence a probe fitted after training finds (0.03–0.08 nats against R² ≈ 0.5), and the
//! adversarial probe, trained alongside, was fooled by codes a probe fitted once still reads
//! (docs/results.md). With a characteristic kernel HSIC is 0 exactly when μ and c are
//! independent (in the population), and its gradient is exact.
//!
//! Choices (the literature leaves them open): bandwidths are the mean squared distance of the
//! batch's rows, h = 2·Σ_k Var_k (for the standardised means h_z = 2·dim), held constant like
//! the standardisation's statistics (no gradient flows through either), so the penalty is the
//! same at any scale of the codes (see [`super::adversary`] for why the scale matters).
use super::model::Standardizer;
use crate::Result;
use candle_core::Tensor;

/// Gaussian kernel matrix (n × n, row-major) of `n` rows of `x` with bandwidth `h`.
fn gram(x: &[f32], n: usize, h: f64) -> Vec<f64> {
    let d = x.len() / n;
    let mut k = vec![1.0f64; n * n];
    for i in 0..n {
        let xi = &x[i * d..(i + 1) * d];
        for j in 0..i {
            let xj = &x[j * d..(j + 1) * d];
            let dist: f64 = xi
                .iter()
                .zip(xj)
                .map(|(a, b)| ((a - b) as f64).powi(2))
                .sum();
            let v = (-dist / h).exp();
            k[i * n + j] = v;
            k[j * n + i] = v;
        }
    }
    k
}

/// H L H for a symmetric `n` × `n` matrix `l`.
fn centred(l: &[f64], n: usize) -> Vec<f64> {
    let row: Vec<f64> = l.chunks(n).map(|r| r.iter().sum::<f64>() / n as f64).collect();
    let all = row.iter().sum::<f64>() / n as f64;
    let mut out = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            out[i * n + j] = l[i * n + j] - row[i] - row[j] + all;
        }
    }
    out
}

/// The mean squared distance of the batch's rows, 2·Σ_k Var_k (population variances).
fn mean_squared_distance(x: &[f32], n: usize) -> f64 {
    let d = x.len() / n;
    let mut total = 0.0;
    for k in 0..d {
        let col = || x.iter().skip(k).step_by(d).map(|&v| v as f64);
        let mean = col().sum::<f64>() / n as f64;
        total += col().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
    }
    2.0 * total
}

/// H L H of the configurations' kernel, or `None` where every row has the same c (HSIC is
/// then 0 and has no gradient).
fn centred_c_kernel(c: &[f32], n: usize) -> Option<Vec<f64>> {
    let h = mean_squared_distance(c, n);
    (h > 0.0).then(|| centred(&gram(c, n, h), n))
}

/// HSIC(μ, c) of `n` rows and `weight`·∂HSIC/∂μ (through the kernel and the standardisation,
/// whose statistics and both bandwidths are held constant).
pub(super) fn terms(mu: &[f32], c: &[f32], n: usize, weight: f32) -> (f64, Vec<f32>) {
    let d = mu.len() / n;
    let Some(lc) = centred_c_kernel(c, n) else {
        return (0.0, vec![0.0; mu.len()]);
    };
    let norm = Standardizer::fit(mu, d);
    let x = norm.apply(mu);
    let h = 2.0 * d as f64;
    let k = gram(&x, n, h);
    let nn = (n * n) as f64;
    let value = k.iter().zip(&lc).map(|(k, l)| k * l).sum::<f64>() / nn;
    // ∂/∂x_i of Σ_ij K_ij Lc_ij / n² (K and Lc symmetric) = −4/(n² h) Σ_j Lc_ij K_ij (x_i − x_j).
    let scale = -4.0 / (nn * h) * weight as f64;
    let mut g = vec![0.0f32; mu.len()];
    let mut acc = vec![0.0f64; d];
    for i in 0..n {
        acc.iter_mut().for_each(|a| *a = 0.0);
        let xi = &x[i * d..(i + 1) * d];
        for j in 0..n {
            let w = lc[i * n + j] * k[i * n + j];
            let xj = &x[j * d..(j + 1) * d];
            acc.iter_mut()
                .zip(xi.iter().zip(xj))
                .for_each(|(a, (p, q))| *a += w * (p - q) as f64);
        }
        for ((out, a), s) in g[i * d..(i + 1) * d].iter_mut().zip(&acc).zip(&norm.std) {
            *out = (scale * a / *s as f64) as f32;
        }
    }
    (value, g)
}

/// [`terms`]'s value as a candle graph (the reference of the tests, and the path for non-CPU
/// devices): `mu [n, dz]`, `c [n, dc]`.
pub(super) fn graph(mu: &Tensor, c: &Tensor) -> Result<Tensor> {
    let (n, d) = mu.dims2()?;
    let dev = mu.device();
    let c_rows = c.flatten_all()?.to_vec1::<f32>()?;
    let Some(lc) = centred_c_kernel(&c_rows, n) else {
        return Ok(Tensor::zeros((), candle_core::DType::F32, dev)?);
    };
    let lc = Tensor::from_vec(
        lc.iter().map(|&v| v as f32).collect::<Vec<_>>(),
        (n, n),
        dev,
    )?;
    // Standardizer's statistics, held constant, deviation floored at 1e-3.
    let m = mu.mean_keepdim(0)?.detach();
    let centred = mu.broadcast_sub(&m)?;
    let std = centred
        .detach()
        .sqr()?
        .mean_keepdim(0)?
        .sqrt()?
        .maximum(1e-3)?;
    let x = centred.broadcast_div(&std)?;
    // Differences, not ‖x_i‖² + ‖x_j‖² − 2x_i·x_j: that form cancels in f32.
    let diff = x.unsqueeze(1)?.broadcast_sub(&x.unsqueeze(0)?)?;
    let dist = diff.sqr()?.sum(2)?;
    let k = (dist * (-1.0 / (2.0 * d as f64)))?.exp()?;
    Ok(((k * lc)?.sum_all()? / (n * n) as f64)?)
}

/// HSIC(μ, c) of `n` rows, on the CPU (for reports and tests).
pub fn hsic(mu: &[f32], c: &[f32], n: usize) -> f64 {
    terms(mu, c, n, 1.0).0
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;
    use rand::{Rng, SeedableRng};

    /// Two rows in one dimension, worked out by hand: μ̃ = ±1, so ‖μ̃_1 − μ̃_2‖² = 4 and h_z = 2;
    /// c = 0 and 1, so h_c = 2·¼ = ½; K_12 = L_12 = e⁻². With r = (1 + e⁻²)/2 the row mean of L,
    /// HLH = L − r, and Σ K∘HLH = 2·(1 − r) + 2·e⁻²·(e⁻² − r) = (1 − e⁻²)², over n² = 4.
    #[test]
    fn two_rows_give_the_worked_out_value() {
        let e2 = (-2.0f64).exp();
        let want = (1.0 - e2).powi(2) / 4.0;
        let got = hsic(&[3.0, 7.0], &[0.0, 1.0], 2);
        assert!((got - want).abs() < 1e-7, "{got} vs {want}");
        // Every row with the same c: independent by definition.
        assert_eq!(hsic(&[3.0, 7.0], &[0.5, 0.5], 2), 0.0);
    }

    /// Codes that carry c score far above codes drawn independently of it, at any scale of the
    /// codes (the standardisation).
    #[test]
    fn hsic_reads_dependence_at_any_scale() {
        let mut rng = rand_pcg::Pcg32::seed_from_u64(3);
        let n = 200;
        let c: Vec<f32> = (0..n).map(|i| (i % 10) as f32 / 10.0).collect();
        let noise: Vec<f32> = (0..2 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let carried: Vec<f32> = (0..n)
            .flat_map(|i| [c[i] + 0.1 * noise[2 * i], noise[2 * i + 1]])
            .collect();
        let tiny: Vec<f32> = carried.iter().map(|v| v * 1e-2).collect();
        let (dep, indep) = (hsic(&carried, &c, n), hsic(&noise, &c, n));
        assert!(dep > 10.0 * indep, "dependent {dep}, independent {indep}");
        assert!((hsic(&tiny, &c, n) - dep).abs() < 1e-3 * dep);
    }

    /// The hand gradient equals candle's on the same rows.
    #[test]
    fn the_hand_gradient_is_the_graphs() {
        let dev = Device::Cpu;
        let mut rng = rand_pcg::Pcg32::seed_from_u64(5);
        let (n, d) = (9, 3);
        let mu: Vec<f32> = (0..n * d).map(|_| rng.random_range(-2.0..2.0)).collect();
        let c: Vec<f32> = (0..n * 2).map(|i| ((i / 6) as f32) * 0.7).collect();
        let (value, g) = terms(&mu, &c, n, 3.0);
        let mu_t = candle_core::Var::from_tensor(&Tensor::from_vec(mu, (n, d), &dev).unwrap())
            .unwrap();
        let c_t = Tensor::from_vec(c, (n, 2), &dev).unwrap();
        let loss = graph(mu_t.as_tensor(), &c_t).unwrap();
        let got = loss.to_scalar::<f32>().unwrap() as f64;
        assert!((got - value).abs() < 1e-5 * (1.0 + value.abs()), "{got} vs {value}");
        let grads = (loss * 3.0).unwrap().backward().unwrap();
        let want = grads.get(mu_t.as_tensor()).unwrap();
        let want = want.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let scale = want.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        assert!(scale > 0.0);
        for (x, y) in g.iter().zip(&want) {
            assert!((x - y).abs() < 1e-4 * scale, "{g:?} vs {want:?}");
        }
    }
}
