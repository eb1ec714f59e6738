//! The latent-space figure: a 2-D PCA of encoded states coloured by robot instance, next to the
//! same projection of the raw (standardised) observations. The raw one should separate robots,
//! the latent one mix them; the k-nearest-neighbour accuracy of predicting the robot from a point
//! (higher = more separated) puts a number on it.
use anyhow::{Context, Result};
use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

/// The top `k` principal directions of rows `x [n, d]` (power iteration with deflation), and the
/// rows projected on them `[n, k]`.
pub fn pca(x: &[f32], d: usize, k: usize) -> (Vec<Vec<f64>>, Vec<f64>) {
    let n = x.len() / d;
    let mut mean = vec![0.0f64; d];
    for r in x.chunks(d) {
        r.iter()
            .zip(&mut mean)
            .for_each(|(v, m)| *m += *v as f64 / n as f64);
    }
    let mut cov = vec![0.0f64; d * d];
    for r in x.chunks(d) {
        for i in 0..d {
            let a = r[i] as f64 - mean[i];
            for j in 0..d {
                cov[i * d + j] += a * (r[j] as f64 - mean[j]) / n as f64;
            }
        }
    }
    let mut dirs = Vec::new();
    for c in 0..k {
        let mut v: Vec<f64> = (0..d).map(|i| 1.0 + (i * 7 + c * 3) as f64 % 5.0).collect();
        for _ in 0..500 {
            let mut w = vec![0.0; d];
            for i in 0..d {
                w[i] = (0..d).map(|j| cov[i * d + j] * v[j]).sum();
            }
            let norm = w.iter().map(|a| a * a).sum::<f64>().sqrt().max(1e-300);
            v = w.into_iter().map(|a| a / norm).collect();
        }
        let lambda: f64 = (0..d)
            .map(|i| v[i] * (0..d).map(|j| cov[i * d + j] * v[j]).sum::<f64>())
            .sum();
        for i in 0..d {
            for j in 0..d {
                cov[i * d + j] -= lambda * v[i] * v[j];
            }
        }
        dirs.push(v);
    }
    let proj = x
        .chunks(d)
        .flat_map(|r| {
            dirs.iter()
                .map(|v| (0..d).map(|i| (r[i] as f64 - mean[i]) * v[i]).sum::<f64>())
                .collect::<Vec<_>>()
        })
        .collect();
    (dirs, proj)
}

/// Fraction of rows whose robot is the majority among their `k` nearest other rows.
pub fn knn_accuracy(x: &[f32], d: usize, labels: &[u32], k: usize) -> f64 {
    let n = labels.len();
    let mut hits = 0;
    for i in 0..n {
        let mut dist: Vec<(f32, u32)> = (0..n)
            .filter(|&j| j != i)
            .map(|j| {
                let s: f32 = (0..d).map(|q| (x[i * d + q] - x[j * d + q]).powi(2)).sum();
                (s, labels[j])
            })
            .collect();
        dist.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut votes = std::collections::BTreeMap::new();
        for (_, l) in dist.iter().take(k) {
            *votes.entry(*l).or_insert(0) += 1;
        }
        let best = votes.iter().max_by_key(|(_, c)| **c).map(|(l, _)| *l);
        if best == Some(labels[i]) {
            hits += 1;
        }
    }
    hits as f64 / n.max(1) as f64
}

/// Numbers printed with the figure.
#[derive(Debug, Clone, Serialize)]
pub struct LatentStats {
    /// Robots shown.
    pub robots: usize,
    /// Points per robot.
    pub per_robot: usize,
    /// 5-NN robot accuracy on the standardised raw observations.
    pub knn_raw: f64,
    /// The same on the state representation z_s.
    pub knn_latent: f64,
    /// Chance level (1 / robots).
    pub chance: f64,
}

/// Draws raw and latent PCA scatters side by side; `raw` and `latent` are row sets with one robot
/// label per row.
pub fn draw(
    raw: &[f32],
    d_raw: usize,
    latent: &[f32],
    d_lat: usize,
    labels: &[u32],
    title: &str,
    out: &Path,
) -> Result<()> {
    crate::plot::fonts();
    let root = BitMapBackend::new(out, (1300, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let (head, body) = root.split_vertically(40);
    head.draw_text(
        title,
        &("sans-serif", 20).into_font().color(&BLACK),
        (12, 10),
    )?;
    let panels = body.split_evenly((1, 2));
    for (panel, (x, d, name)) in panels.iter().zip([
        (raw, d_raw, "raw observations (standardised), PCA"),
        (latent, d_lat, "state representation z_s, PCA"),
    ]) {
        let (_, p) = pca(x, d, 2);
        let pts: Vec<(f64, f64)> = p.chunks(2).map(|c| (c[0], c[1])).collect();
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(a, b) in &pts {
            x0 = x0.min(a);
            x1 = x1.max(a);
            y0 = y0.min(b);
            y1 = y1.max(b);
        }
        let pad = |a: f64, b: f64| ((b - a) * 0.05).max(1e-6);
        let (px, py) = (pad(x0, x1), pad(y0, y1));
        let mut chart = ChartBuilder::on(panel)
            .caption(name, ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(32)
            .y_label_area_size(48)
            .build_cartesian_2d((x0 - px)..(x1 + px), (y0 - py)..(y1 + py))?;
        chart
            .configure_mesh()
            .x_desc("PC 1")
            .y_desc("PC 2")
            .label_style(("sans-serif", 12))
            .draw()?;
        chart.draw_series(pts.iter().zip(labels).map(|(&(a, b), &l)| {
            Circle::new((a, b), 3, Palette99::pick(l as usize).mix(0.7).filled())
        }))?;
    }
    root.present()
        .with_context(|| format!("cannot write {}", out.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points spread along (1, 1)/√2 with a little spread along (1, −1), uncorrelated: the
    /// principal directions are ±(0.7071, 0.7071) and ±(0.7071, −0.7071).
    #[test]
    fn pca_finds_the_main_direction() {
        // t ∈ [−25, 25], e = ±0.1 by |t|'s parity: Σ t·e = 0, so (1, 1) and (1, −1) are exact.
        let x: Vec<f32> = (-25i32..=25)
            .flat_map(|t| {
                let e = if t.abs() % 2 == 0 { 0.1 } else { -0.1 };
                [t as f32 + e, t as f32 - e]
            })
            .collect();
        let (dirs, proj) = pca(&x, 2, 2);
        assert!(
            (dirs[0][0].abs() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-4
                && (dirs[0][1].abs() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-4
        );
        assert!((dirs[0][0] * dirs[1][0] + dirs[0][1] * dirs[1][1]).abs() < 1e-6);
        assert_eq!(proj.len(), 102);
    }

    #[test]
    fn knn_accuracy_separates_clusters_from_mixtures() {
        // Two robots: far-apart clusters vs the same interleaved points.
        let sep: Vec<f32> = (0..20)
            .map(|i| {
                if i < 10 {
                    i as f32 * 0.01
                } else {
                    5.0 + i as f32 * 0.01
                }
            })
            .collect();
        let labels: Vec<u32> = (0..20).map(|i| u32::from(i >= 10)).collect();
        assert_eq!(knn_accuracy(&sep, 1, &labels, 3), 1.0);
        let mixed: Vec<f32> = (0..20).map(|i| i as f32).collect();
        let alternating: Vec<u32> = (0..20).map(|i| i % 2).collect();
        assert!(knn_accuracy(&mixed, 1, &alternating, 2) < 0.5);
    }
}
