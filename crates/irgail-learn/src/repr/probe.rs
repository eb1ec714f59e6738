//! The invariance report: how much of the robot's configuration a freshly trained probe can
//! read from the representation, against the same probe on the raw inputs.
//!
//! The probe is an MLP (64-64 ReLU, Adam 1e-3, 1500 steps of minibatch 256) regressing the
//! standardised configuration from standardised features; it is fitted on one half of the
//! held-out transitions and scored on the other half by R² = 1 − SSE/SST, averaged over the
//! configuration's dimensions (those that vary). R² near 0: the features carry no recoverable
//! information about c; near 1: c can be read off.
use super::active::posterior_snr;
use super::data::gather;
use super::model::Standardizer;
use super::train::ReprTrainer;
use crate::adam::Adam;
use crate::mlp::{Activation, Mlp};
use crate::Result;
use candle_core::{Device, Tensor};
use candle_nn::VarMap;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::Serialize;

/// R² of an MLP probe predicting `targets` (`[N, tdim]`) from `features` (`[N, fdim]`),
/// averaged over the target dimensions that vary.
pub fn probe_r2(
    features: &[f32],
    fdim: usize,
    targets: &[f32],
    tdim: usize,
    seed: u64,
) -> Result<f64> {
    Ok(mean_r2(&probe_r2_per_dim(
        features, fdim, targets, tdim, seed,
    )?))
}

/// The mean of the per-dimension R² values that exist (0 when none does).
pub fn mean_r2(r2s: &[Option<f64>]) -> f64 {
    let r: Vec<f64> = r2s.iter().flatten().copied().collect();
    if r.is_empty() {
        0.0
    } else {
        r.iter().sum::<f64>() / r.len() as f64
    }
}

/// The probe of [`probe_r2`], its R² for each target dimension (`None` where the dimension does
/// not vary on the test half).
pub fn probe_r2_per_dim(
    features: &[f32],
    fdim: usize,
    targets: &[f32],
    tdim: usize,
    seed: u64,
) -> Result<Vec<Option<f64>>> {
    let n = features.len() / fdim;
    let mut rng = rand_pcg::Pcg32::seed_from_u64(seed);
    let mut idx: Vec<usize> = (0..n).collect();
    idx.shuffle(&mut rng);
    let (fit, test) = idx.split_at(n / 2);
    let norm = Standardizer::fit(&gather(features, fdim, fit), fdim);
    let dev = Device::Cpu;
    let vars = VarMap::new();
    let net = Mlp::new_default_init(
        &vars,
        "probe",
        &[fdim, 64, 64, tdim],
        Activation::Relu,
        &mut rng,
        &dev,
    )?;
    let mut opt = Adam::new(
        vars.data()
            .lock()
            .expect("lock")
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect(),
        1e-3,
        1e-8,
    )?;
    let xs = norm.apply(&gather(features, fdim, fit));
    let ys = gather(targets, tdim, fit);
    let mb = 256.min(fit.len()).max(1);
    let mut order: Vec<usize> = (0..fit.len()).collect();
    let mut k = order.len();
    for _ in 0..1500 {
        if k + mb > order.len() {
            order.shuffle(&mut rng);
            k = 0;
        }
        let b = &order[k..k + mb];
        k += mb;
        let x = Tensor::from_vec(gather(&xs, fdim, b), (mb, fdim), &dev)?;
        let y = Tensor::from_vec(gather(&ys, tdim, b), (mb, tdim), &dev)?;
        let loss = net.forward(&x)?.sub(&y)?.sqr()?.mean_all()?;
        opt.step(&loss.backward()?, None)?;
    }
    let xt = Tensor::from_vec(
        norm.apply(&gather(features, fdim, test)),
        (test.len(), fdim),
        &dev,
    )?;
    let pred = net.forward(&xt)?.flatten_all()?.to_vec1::<f32>()?;
    let yt = gather(targets, tdim, test);
    let mut r2s = Vec::with_capacity(tdim);
    for d in 0..tdim {
        let col: Vec<f64> = yt.iter().skip(d).step_by(tdim).map(|&v| v as f64).collect();
        let mean = col.iter().sum::<f64>() / col.len() as f64;
        let sst: f64 = col.iter().map(|v| (v - mean).powi(2)).sum();
        if sst < 1e-9 {
            r2s.push(None);
            continue;
        }
        let sse: f64 = col
            .iter()
            .zip(pred.iter().skip(d).step_by(tdim))
            .map(|(y, &p)| (y - p as f64).powi(2))
            .sum();
        r2s.push(Some(1.0 - sse / sst));
    }
    Ok(r2s)
}

/// Held-out measurements of a trained representation.
#[derive(Debug, Clone, Serialize)]
pub struct InvarianceReport {
    /// Held-out transitions used.
    pub holdout_transitions: usize,
    /// ½‖ŝ − s‖² with mean encodings (standardised units).
    pub rec_state: f64,
    /// ½‖â − a‖² with mean encodings.
    pub rec_action: f64,
    /// `rec_state` split by observation dimension: ½(ŝ_d − s_d)² averaged over the rows, in
    /// standardised units (0 is exact; 0.5 is what predicting the mean would give). Sums to
    /// `rec_state`; says which parts of the state the codes keep.
    pub rec_state_per_dim: Vec<f64>,
    /// `rec_action` split by action dimension, as `rec_state_per_dim`.
    pub rec_action_per_dim: Vec<f64>,
    /// ½‖F(μ_s, μ_a) − μ_s'‖².
    pub dynamics: f64,
    /// Probe R² for c from sampled z_s (lower is more invariant).
    pub r2_c_from_z_state: f64,
    /// Probe R² for c from z_a.
    pub r2_c_from_z_action: f64,
    /// Probe R² for c from the mean encoding μ_s (what a downstream user of the means sees).
    pub r2_c_from_mean_z_state: f64,
    /// Probe R² for c from the mean encoding μ_a.
    pub r2_c_from_mean_z_action: f64,
    /// Probe R² for c from the raw state.
    pub r2_c_from_state: f64,
    /// Probe R² for c from the raw action.
    pub r2_c_from_action: f64,
    /// Probe R² for each state dimension from sampled z_s alone (no c): how much of the state
    /// the codes a latent-space discriminator sees carry (`None`: constant dimension).
    pub r2_state_from_z_state_per_dim: Vec<Option<f64>>,
    /// The same probe from the mean encodings μ_s (what `imitate --latent mean` feeds it).
    pub r2_state_from_mean_z_state_per_dim: Vec<Option<f64>>,
    /// The c-probes on the held-out rows of the random-policy robots only (with
    /// `mine_rows = random`; absent otherwise): the rows the disentangle term sees, where c is
    /// independent of behaviour. On every row the probe also reads which expert a row comes
    /// from (each expert robot's rows are its own gait), which that term leaves in the codes by
    /// design.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub random_rows: Option<RandomRowsReport>,
    /// Var(μ_d) / E[σ_d²] of each state-code dimension on the held-out rows, as the codes are
    /// used (a pruned dimension reads 0): which dimensions carry anything in their samples.
    pub snr_state: Vec<f64>,
    /// The same of each action-code dimension.
    pub snr_action: Vec<f64>,
    /// The pruning of inactive dimensions (`prune_snr > 0`; absent otherwise): the threshold
    /// and the training rows' ratios that decide the kept dimensions.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pruned: Option<super::active::ActiveDims>,
    /// With the per-robot alignment (`align_robots`; absent otherwise): how many robots it
    /// knows. The c-probes and the state probes above then read the aligned codes;
    /// reconstruction, latent dynamics and the ratios are of the codes before it (the alignment
    /// is invertible given c).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aligned_robots: Option<usize>,
}

/// [`InvarianceReport::random_rows`].
#[derive(Debug, Clone, Serialize)]
pub struct RandomRowsReport {
    /// Held-out transitions of the random-policy robots.
    pub transitions: usize,
    /// Probe R² for c from μ_s on those rows.
    pub r2_c_from_mean_z_state: f64,
    /// Probe R² for c from μ_a on those rows.
    pub r2_c_from_mean_z_action: f64,
    /// Probe R² for c from sampled z_s on those rows.
    pub r2_c_from_z_state: f64,
    /// Probe R² for c from the raw state on those rows.
    pub r2_c_from_state: f64,
}

/// Measures the trainer's current representation on its held-out data.
pub fn report(tr: &ReprTrainer, seed: u64) -> Result<InvarianceReport> {
    let h = &tr.holdout;
    let rows: Vec<usize> = (0..h.c.len() / h.dims.2).collect();
    let dev = tr.model.device().clone();
    let super::data::Rows {
        s,
        a,
        s_next: s2,
        c,
    } = h.batch(&rows, &dev)?;
    let m = &tr.model;
    let (gs, ga) = (m.encode_state(&s, &c)?, m.encode_action(&a, &c)?);
    let snr_state = posterior_snr(&gs, m.cfg.z_state)?;
    let snr_action = posterior_snr(&ga, m.cfg.z_action)?;
    let (ms, ma) = (gs.mean.clone(), ga.mean.clone());
    let ms2 = m.encode_state(&s2, &c)?.mean;
    let sq = |x: &Tensor, y: &Tensor| -> Result<f64> {
        Ok(x.sub(y)?.sqr()?.sum(1)?.mean_all()?.to_scalar::<f32>()? as f64 * 0.5)
    };
    let sq_per_dim = |x: &Tensor, y: &Tensor| -> Result<Vec<f64>> {
        let v = x.sub(y)?.sqr()?.mean(0)?.to_vec1::<f32>()?;
        Ok(v.into_iter().map(|e| e as f64 * 0.5).collect())
    };
    let (s_hat, a_hat) = (m.decode_state(&ms, &c)?, m.decode_action(&ma, &c)?);
    // The probe reads sampled representations z ~ Φ(·|x, c), the stochastic code the rest of
    // the system sees: a mean that moves with c by much less than the posterior's spread carries
    // (almost) no information about c, but a probe on means alone would still find it.
    let flat = |t: &Tensor| -> Result<Vec<f32>> { Ok(t.flatten_all()?.to_vec1::<f32>()?) };
    let mut rng = rand_pcg::Pcg32::seed_from_u64(seed ^ 0x5eed);
    let cv = flat(&c)?;
    // With the per-robot alignment the probes read the aligned codes (what leaves the module);
    // aligning a sample is sampling the aligned posterior, with the same draws.
    let aligned = |v: Vec<f32>, state: bool| -> Result<Vec<f32>> {
        let ones = vec![1.0; v.len()];
        Ok(m.aligned(v, ones, &cv, state)?.0)
    };
    let zs = aligned(flat(&gs.sample(&mut rng)?)?, true)?;
    let za = aligned(flat(&ga.sample(&mut rng)?)?, false)?;
    let (ms_v, ma_v) = (aligned(flat(&ms)?, true)?, aligned(flat(&ma)?, false)?);
    let (od, ad, cd) = h.dims;
    let random_rows = match random_holdout_rows(tr) {
        None => None,
        Some(r) => {
            let (zd, ad2) = (m.cfg.z_state, m.cfg.z_action);
            let (cr, sub) = (gather(&cv, cd, &r), |v: &[f32], w: usize| gather(v, w, &r));
            Some(RandomRowsReport {
                transitions: r.len(),
                r2_c_from_mean_z_state: probe_r2(&sub(&ms_v, zd), zd, &cr, cd, seed + 8)?,
                r2_c_from_mean_z_action: probe_r2(&sub(&ma_v, ad2), ad2, &cr, cd, seed + 9)?,
                r2_c_from_z_state: probe_r2(&sub(&zs, zd), zd, &cr, cd, seed + 10)?,
                r2_c_from_state: probe_r2(&sub(&h.s, od), od, &cr, cd, seed + 11)?,
            })
        }
    };
    Ok(InvarianceReport {
        holdout_transitions: rows.len(),
        rec_state: sq(&s_hat, &s)?,
        rec_action: sq(&a_hat, &a)?,
        rec_state_per_dim: sq_per_dim(&s_hat, &s)?,
        rec_action_per_dim: sq_per_dim(&a_hat, &a)?,
        dynamics: sq(&m.dynamics(&ms, &ma)?, &ms2)?,
        r2_c_from_z_state: probe_r2(&zs, m.cfg.z_state, &cv, cd, seed)?,
        r2_c_from_z_action: probe_r2(&za, m.cfg.z_action, &cv, cd, seed + 1)?,
        r2_c_from_mean_z_state: probe_r2(&ms_v, m.cfg.z_state, &cv, cd, seed + 4)?,
        r2_c_from_mean_z_action: probe_r2(&ma_v, m.cfg.z_action, &cv, cd, seed + 5)?,
        r2_c_from_state: probe_r2(&h.s, od, &cv, cd, seed + 2)?,
        r2_c_from_action: probe_r2(&h.a, ad, &cv, cd, seed + 3)?,
        r2_state_from_z_state_per_dim: probe_r2_per_dim(&zs, m.cfg.z_state, &h.s, od, seed + 6)?,
        r2_state_from_mean_z_state_per_dim: probe_r2_per_dim(
            &ms_v,
            m.cfg.z_state,
            &h.s,
            od,
            seed + 7,
        )?,
        random_rows,
        snr_state,
        snr_action,
        pruned: m.active.clone(),
        aligned_robots: m.align.as_ref().map(|a| a.robots.len()),
    })
}

/// The held-out rows (positions in `tr.holdout`) of the robots the disentangle term sees, where
/// that is not every robot (`mine_rows = random`); `None` otherwise.
fn random_holdout_rows(tr: &ReprTrainer) -> Option<Vec<usize>> {
    let mask = tr.mine_robots.as_ref()?;
    let ids: Vec<u32> = tr
        .train
        .robot_ids
        .iter()
        .zip(mask)
        .filter(|(_, &m)| m)
        .map(|(&id, _)| id)
        .collect();
    let h = &tr.holdout;
    let rows: Vec<usize> = h
        .robot_ids
        .iter()
        .zip(&h.by_robot)
        .filter(|(id, _)| ids.contains(id))
        .flat_map(|(_, rows)| rows.iter().copied())
        .collect();
    (!rows.is_empty()).then_some(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    /// Targets worked out from the features: dimension 0 is 2·x₀ − x₁ (a probe reads it, R² ≈ 1),
    /// dimension 1 is noise drawn independently of them (R² ≈ 0), dimension 2 is constant (no
    /// R²). The averaged R² is the mean of the two that vary.
    #[test]
    fn the_per_dimension_probe_reads_what_the_features_determine() {
        crate::single_threaded_numerics();
        let mut rng = rand_pcg::Pcg32::seed_from_u64(3);
        let n = 2000;
        let (mut f, mut t) = (Vec::new(), Vec::new());
        for _ in 0..n {
            let (x0, x1): (f32, f32) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            f.extend([x0, x1]);
            t.extend([2.0 * x0 - x1, rng.random_range(-1.0..1.0), 0.5]);
        }
        let r2 = probe_r2_per_dim(&f, 2, &t, 3, 1).unwrap();
        assert_eq!(r2.len(), 3);
        let (r0, r1) = (r2[0].unwrap(), r2[1].unwrap());
        assert!(r0 > 0.95, "2·x0 − x1 is read from (x0, x1): R² {r0}");
        assert!(r1.abs() < 0.1, "independent noise is not: R² {r1}");
        assert_eq!(r2[2], None, "a constant dimension has no R²");
        let mean = probe_r2(&f, 2, &t, 3, 1).unwrap();
        assert!(
            (mean - (r0 + r1) / 2.0).abs() < 1e-12,
            "{mean} vs {r0}, {r1}"
        );
    }
}
