//! A kernel independence penalty between the posterior means and c (`hsic > 0`; a labelled
//! deviation from the paper, issue 12): the unbiased estimate of the Hilbert–Schmidt
//! independence criterion on one batch (Song et al., JMLR 2012, eq. 5),
//! HSIC(μ, c) = [tr(K̃L̃) + 1ᵀK̃1·1ᵀL̃1/((n−1)(n−2)) − 2/(n−2)·1ᵀK̃L̃1] / (n(n−3)),
//! with Gaussian kernels K_ij = exp(−‖μ̃_i − μ̃_j‖² / h_z) on the batch-standardised means μ̃ and
//! L_ij = exp(−‖c_i − c_j‖² / h_c) on the (scaled) configurations, K̃ and L̃ their copies with
//! zero diagonals. Not the biased tr(KHLH)/n² (Gretton et al. 2005): its expectation under
//! independence is a positive O(1/n) that shrinks as the codes bunch together, so its gradient
//! rewards bunching whatever the dependence (its value sat at that floor, 5e-4 on 816 rows,
//! while at λ 1000 the action code went to the prior). The unbiased estimate has no such
//! floor; at λ 1000 it emptied the action code too for the first ~1000 steps, so the weight,
//! not only the estimator, does that (docs/results.md, "HSIC on the means").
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
//! same at any scale of the codes (see [`super::adversary`] for why the scale matters). The
//! codes' kernel is either that joint Gaussian (`HsicKernel::Joint`) or the mean over the
//! code's coordinates of 1-d Gaussians, each with its own bandwidth 2 (`Coordinates`; an
//! additive kernel, so the estimate is the mean of the coordinates' own HSICs): on 17
//! standardised dimensions the joint kernel's bandwidth of 34 makes a shift of one deviation in
//! one coordinate change K by e^(−1/34), so it barely sees dependence carried by a few
//! coordinates. The additive kernel is not characteristic: it sees each coordinate's own
//! dependence on c, not dependence carried only by combinations of coordinates.
use super::config::HsicKernel;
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

/// The weights W of the unbiased estimate written as Σ_ij K_ij W_ij, for the configurations'
/// kernel `l` (`n` × `n`, symmetric): with L̃ = `l` with a zero diagonal, ℓ its row sums and
/// S = Σ ℓ, W_ij = [L̃_ij + S/((n−1)(n−2)) − (ℓ_i + ℓ_j)/(n−2)] / (n(n−3)) off the diagonal,
/// 0 on it (1ᵀK̃L̃1 = Σ_ij K̃_ij ℓ_j, symmetrised).
fn weights(l: &[f64], n: usize) -> Vec<f64> {
    let off = |i: usize, j: usize| if i == j { 0.0 } else { l[i * n + j] };
    let row: Vec<f64> = (0..n).map(|i| (0..n).map(|j| off(i, j)).sum()).collect();
    let total: f64 = row.iter().sum();
    let (nf, mut w) = (n as f64, vec![0.0; n * n]);
    let norm = 1.0 / (nf * (nf - 3.0));
    for i in 0..n {
        for j in (0..n).filter(|&j| j != i) {
            w[i * n + j] = norm
                * (off(i, j) + total / ((nf - 1.0) * (nf - 2.0)) - (row[i] + row[j]) / (nf - 2.0));
        }
    }
    w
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

/// The weights W of the configurations' kernel ([`weights`]), or `None` where every row has
/// the same c or there are fewer than 4 rows (HSIC is then taken as 0, with no gradient).
fn c_weights(c: &[f32], n: usize) -> Option<Vec<f64>> {
    let h = mean_squared_distance(c, n);
    (h > 0.0 && n >= 4).then(|| weights(&gram(c, n, h), n))
}

/// HSIC(μ, c) of `n` rows and `weight`·∂HSIC/∂μ (through the kernel and the standardisation,
/// whose statistics and both bandwidths are held constant).
pub(super) fn terms(
    mu: &[f32],
    c: &[f32],
    n: usize,
    kernel: HsicKernel,
    weight: f32,
) -> (f64, Vec<f32>) {
    let d = mu.len() / n;
    let Some(lc) = c_weights(c, n) else {
        return (0.0, vec![0.0; mu.len()]);
    };
    let norm = Standardizer::fit(mu, d);
    let x = norm.apply(mu);
    let mut g = vec![0.0f64; mu.len()];
    let mut value = 0.0;
    match kernel {
        HsicKernel::Joint => {
            let h = 2.0 * d as f64;
            let k = gram(&x, n, h);
            value = k.iter().zip(&lc).map(|(k, l)| k * l).sum::<f64>();
            // ∂/∂x_i of Σ_ij K_ij W_ij (K, W symmetric) = −4/h Σ_j W_ij K_ij (x_i − x_j).
            for i in 0..n {
                for j in 0..i {
                    let w = -4.0 / h * lc[i * n + j] * k[i * n + j];
                    for t in 0..d {
                        let delta = w * (x[i * d + t] - x[j * d + t]) as f64;
                        g[i * d + t] += delta;
                        g[j * d + t] -= delta;
                    }
                }
            }
        }
        HsicKernel::Coordinates => {
            // K_ij = (1/d) Σ_t exp(−Δ_ijt² / 2): ∂/∂x_it = −(2/d) Σ_j W_ij e_ijt Δ_ijt.
            let inv_d = 1.0 / d as f64;
            for i in 0..n {
                for j in 0..i {
                    let w = lc[i * n + j];
                    for t in 0..d {
                        let diff = (x[i * d + t] - x[j * d + t]) as f64;
                        let e = (-0.5 * diff * diff).exp();
                        value += 2.0 * w * e * inv_d;
                        let delta = -2.0 * inv_d * w * e * diff;
                        g[i * d + t] += delta;
                        g[j * d + t] -= delta;
                    }
                }
            }
        }
    }
    let g = g
        .chunks(d)
        .flat_map(|row| {
            row.iter()
                .zip(&norm.std)
                .map(|(v, s)| (weight as f64 * v / *s as f64) as f32)
                .collect::<Vec<_>>()
        })
        .collect();
    (value, g)
}

/// [`terms`]'s value as a candle graph (the reference of the tests, and the path for non-CPU
/// devices): `mu [n, dz]`, `c [n, dc]`.
pub(super) fn graph(mu: &Tensor, c: &Tensor, kernel: HsicKernel) -> Result<Tensor> {
    let (n, d) = mu.dims2()?;
    let dev = mu.device();
    let c_rows = c.flatten_all()?.to_vec1::<f32>()?;
    let Some(lc) = c_weights(&c_rows, n) else {
        return Ok(Tensor::zeros((), candle_core::DType::F32, dev)?);
    };
    let lc = Tensor::from_vec(
        lc.iter().map(|&v| v as f32).collect::<Vec<_>>(),
        (n, n),
        dev,
    )?;
    let x = super::model::standardised_graph(mu)?;
    // Differences, not ‖x_i‖² + ‖x_j‖² − 2x_i·x_j: that form cancels in f32.
    let diff = x.unsqueeze(1)?.broadcast_sub(&x.unsqueeze(0)?)?;
    let k = match kernel {
        HsicKernel::Joint => (diff.sqr()?.sum(2)? * (-1.0 / (2.0 * d as f64)))?.exp()?,
        HsicKernel::Coordinates => (diff.sqr()? * -0.5)?.exp()?.mean(2)?,
    };
    Ok((k * lc)?.sum_all()?)
}

/// HSIC(μ, c) of `n` rows with the codes' `kernel`, on the CPU (for reports and tests).
pub fn hsic_with(mu: &[f32], c: &[f32], n: usize, kernel: HsicKernel) -> f64 {
    terms(mu, c, n, kernel, 1.0).0
}

/// HSIC(μ, c) with the joint kernel.
pub fn hsic(mu: &[f32], c: &[f32], n: usize) -> f64 {
    hsic_with(mu, c, n, HsicKernel::Joint)
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;
    use rand::{Rng, SeedableRng};

    /// The estimate equals Song et al.'s formula evaluated literally (traces and sums of the
    /// zero-diagonal kernel matrices, built here from scratch), on 6 rows of 2-d codes.
    #[test]
    fn the_estimate_is_song_et_als_formula() {
        let n = 6;
        let mu = [
            0.3f32, -1.0, 2.0, 0.5, -0.7, 0.1, 1.4, 1.1, -0.2, 0.9, 0.8, -1.6,
        ];
        let c = [0.0f32, 0.0, 1.0, 1.0, 2.0, 2.5];
        // Standardise the codes per column (population deviation) and build both kernels.
        let col = |k: usize| -> Vec<f64> { (0..n).map(|i| mu[2 * i + k] as f64).collect() };
        let z: Vec<Vec<f64>> = (0..2)
            .map(|k| {
                let v = col(k);
                let m = v.iter().sum::<f64>() / n as f64;
                let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n as f64).sqrt();
                v.iter().map(|x| (x - m) / sd).collect()
            })
            .collect();
        let cm = c.iter().map(|&v| v as f64).sum::<f64>() / n as f64;
        let hc = 2.0 * c.iter().map(|&v| (v as f64 - cm).powi(2)).sum::<f64>() / n as f64;
        let kt = |i: usize, j: usize| -> f64 {
            let d = (z[0][i] - z[0][j]).powi(2) + (z[1][i] - z[1][j]).powi(2);
            if i == j {
                0.0
            } else {
                (-d / 4.0).exp()
            }
        };
        let lt = |i: usize, j: usize| -> f64 {
            let d = (c[i] as f64 - c[j] as f64).powi(2);
            if i == j {
                0.0
            } else {
                (-d / hc).exp()
            }
        };
        let (mut tr, mut sk, mut sl, mut kl1) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            for j in 0..n {
                tr += kt(i, j) * lt(j, i);
                sk += kt(i, j);
                sl += lt(i, j);
                for k in 0..n {
                    kl1 += kt(i, j) * lt(j, k);
                }
            }
        }
        let nf = n as f64;
        let want =
            (tr + sk * sl / ((nf - 1.0) * (nf - 2.0)) - 2.0 / (nf - 2.0) * kl1) / (nf * (nf - 3.0));
        let got = hsic(&mu, &c, n);
        assert!(
            (got - want).abs() < 1e-6 * want.abs().max(1e-3),
            "{got} vs {want}"
        );
        // Every row with the same c: independent by definition.
        assert_eq!(hsic(&mu, &[0.5; 6], n), 0.0);
        // The additive kernel's estimate is the mean of each coordinate's own (a 1-d joint
        // kernel has bandwidth 2, the coordinates' own).
        let column = |k: usize| -> Vec<f32> { (0..n).map(|i| mu[2 * i + k]).collect() };
        let mean_of_columns = (hsic(&column(0), &c, n) + hsic(&column(1), &c, n)) / 2.0;
        let additive = hsic_with(&mu, &c, n, HsicKernel::Coordinates);
        assert!(
            (additive - mean_of_columns).abs() < 1e-9,
            "{additive} vs {mean_of_columns}"
        );
    }

    /// Unbiased: over many batches of codes drawn independently of c the estimates average to
    /// about 0 (well inside their spread), while codes that carry c score far above that, at any
    /// scale of the codes (the standardisation).
    #[test]
    fn hsic_reads_dependence_at_any_scale_and_is_unbiased() {
        let mut rng = rand_pcg::Pcg32::seed_from_u64(3);
        let n = 60;
        let c: Vec<f32> = (0..n).map(|i| (i % 10) as f32 / 10.0).collect();
        let draws: Vec<f64> = (0..300)
            .map(|_| {
                let z: Vec<f32> = (0..2 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
                hsic(&z, &c, n)
            })
            .collect();
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        let sd = (draws.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 299.0).sqrt();
        assert!(
            mean.abs() < 3.0 * sd / 300f64.sqrt(),
            "mean {mean}, sd {sd}"
        );
        let noise: Vec<f32> = (0..2 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let carried: Vec<f32> = (0..n)
            .flat_map(|i| [c[i] + 0.1 * noise[2 * i], noise[2 * i + 1]])
            .collect();
        let tiny: Vec<f32> = carried.iter().map(|v| v * 1e-2).collect();
        let dep = hsic(&carried, &c, n);
        assert!(dep > 10.0 * sd, "dependent {dep}, independent spread {sd}");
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
        for kernel in [HsicKernel::Joint, HsicKernel::Coordinates] {
            let (value, g) = terms(&mu, &c, n, kernel, 3.0);
            let mu_t =
                candle_core::Var::from_tensor(&Tensor::from_vec(mu.clone(), (n, d), &dev).unwrap())
                    .unwrap();
            let c_t = Tensor::from_vec(c.clone(), (n, 2), &dev).unwrap();
            let loss = graph(mu_t.as_tensor(), &c_t, kernel).unwrap();
            let got = loss.to_scalar::<f32>().unwrap() as f64;
            assert!(
                (got - value).abs() < 1e-5 * (1.0 + value.abs()),
                "{got} vs {value}"
            );
            let grads = (loss * 3.0).unwrap().backward().unwrap();
            let want = grads.get(mu_t.as_tensor()).unwrap();
            let want = want.flatten_all().unwrap().to_vec1::<f32>().unwrap();
            let scale = want.iter().fold(0.0f32, |m, v| m.max(v.abs()));
            assert!(scale > 0.0);
            for (x, y) in g.iter().zip(&want) {
                assert!(
                    (x - y).abs() < 1e-4 * scale,
                    "{kernel:?}: {g:?} vs {want:?}"
                );
            }
        }
    }
}
