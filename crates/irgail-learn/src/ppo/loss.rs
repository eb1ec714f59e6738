//! PPO's losses as pure functions of tensors. Shapes: every input is `[B]`.
use crate::Result;
use candle_core::Tensor;

/// Clipped surrogate objective as a loss: mean(max(−A·r, −A·clip(r, 1−c, 1+c))) with
/// r = exp(new_logp − old_logp). Returns (loss, ratio).
pub fn clipped_surrogate(
    new_logp: &Tensor,
    old_logp: &Tensor,
    adv: &Tensor,
    clip: f64,
) -> Result<(Tensor, Tensor)> {
    let ratio = new_logp.sub(old_logp)?.exp()?;
    let unclipped = adv.neg()?.mul(&ratio)?;
    let clipped = adv.neg()?.mul(&ratio.clamp(1.0 - clip, 1.0 + clip)?)?;
    Ok((unclipped.maximum(&clipped)?.mean_all()?, ratio))
}

/// Value loss ½·mean((V − R)²), or with `clip` CleanRL's clipped form
/// ½·mean(max((V − R)², (V_old + clip(V − V_old, ±c) − R)²)).
pub fn value_loss(
    new_v: &Tensor,
    old_v: &Tensor,
    returns: &Tensor,
    clip: Option<f64>,
) -> Result<Tensor> {
    let unclipped = new_v.sub(returns)?.sqr()?;
    let per = match clip {
        None => unclipped,
        Some(c) => {
            let v_clipped = old_v.add(&new_v.sub(old_v)?.clamp(-c, c)?)?;
            unclipped.maximum(&v_clipped.sub(returns)?.sqr()?)?
        }
    };
    Ok((per.mean_all()? * 0.5)?)
}

/// Normalises advantages to zero mean and unit (population) std, as CleanRL does per minibatch
/// (with `std + 1e-8`).
pub fn normalize_advantages(adv: &[f32]) -> Vec<f32> {
    let n = adv.len() as f64;
    let mean = adv.iter().map(|&a| a as f64).sum::<f64>() / n;
    // CleanRL uses torch's unbiased std.
    let var = adv.iter().map(|&a| (a as f64 - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let std = var.sqrt() + 1e-8;
    adv.iter()
        .map(|&a| ((a as f64 - mean) / std) as f32)
        .collect()
}

/// 1 − Var(returns − values) / Var(returns): how much of the return the critic explains.
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f64 {
    let var = |x: &mut dyn Iterator<Item = f64>, n: f64| {
        let v: Vec<f64> = x.collect();
        let m = v.iter().sum::<f64>() / n;
        v.iter().map(|a| (a - m).powi(2)).sum::<f64>() / n
    };
    let n = returns.len() as f64;
    let vr = var(&mut returns.iter().map(|&r| r as f64), n);
    if vr == 0.0 {
        return f64::NAN;
    }
    1.0 - var(
        &mut returns.iter().zip(values).map(|(&r, &v)| (r - v) as f64),
        n,
    ) / vr
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    fn t(v: &[f32]) -> Tensor {
        Tensor::new(v, &Device::Cpu).unwrap()
    }

    /// ratios (1.5, 0.5, 1.1), advantages (1, 1, −1), clip 0.2:
    /// max(−1.5, −1.2) = −1.2; max(−0.5, −0.8) = −0.5; max(1.1, 1.1) = 1.1; mean = −0.2.
    #[test]
    fn clipped_surrogate_by_hand() {
        let old = t(&[0.0, 0.0, 0.0]);
        let new = t(&[1.5f32.ln(), 0.5f32.ln(), 1.1f32.ln()]);
        let (loss, ratio) = clipped_surrogate(&new, &old, &t(&[1.0, 1.0, -1.0]), 0.2).unwrap();
        assert!((loss.to_scalar::<f32>().unwrap() - -0.2).abs() < 1e-6);
        assert!((ratio.to_vec1::<f32>().unwrap()[0] - 1.5).abs() < 1e-6);
    }

    /// V = (1, 3), V_old = (0, 3), R = (2, 0), clip 0.5:
    /// unclipped (1, 9); clipped V = (0.5, 3) → (2.25, 9); max → (2.25, 9); ½·mean = 2.8125.
    /// Without clipping: ½·mean(1, 9) = 2.5.
    #[test]
    fn value_loss_by_hand() {
        let (v, old, r) = (t(&[1.0, 3.0]), t(&[0.0, 3.0]), t(&[2.0, 0.0]));
        assert!(
            (value_loss(&v, &old, &r, Some(0.5))
                .unwrap()
                .to_scalar::<f32>()
                .unwrap()
                - 2.8125)
                .abs()
                < 1e-6
        );
        assert!(
            (value_loss(&v, &old, &r, None)
                .unwrap()
                .to_scalar::<f32>()
                .unwrap()
                - 2.5)
                .abs()
                < 1e-6
        );
    }

    #[test]
    fn advantage_normalisation_and_explained_variance() {
        let a = normalize_advantages(&[1.0, 2.0, 3.0]);
        // mean 2, unbiased std 1 → (−1, 0, 1).
        assert!(
            a.iter()
                .zip([-1.0, 0.0, 1.0])
                .all(|(x, w)| (x - w).abs() < 1e-6),
            "{a:?}"
        );
        assert!((explained_variance(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]) - 1.0).abs() < 1e-12);
        // Constant prediction of the mean explains nothing.
        assert!(explained_variance(&[2.0, 2.0, 2.0], &[1.0, 2.0, 3.0]).abs() < 1e-12);
    }
}
