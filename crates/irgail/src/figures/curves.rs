//! Learning curves of an experiment: normalised return against environment steps, mean and a
//! ±1 std band over seeds × targets per algorithm, one panel per target mode.
use crate::experiment::results::Reference;
use crate::experiment::{Mode, Setup, Variant};
use anyhow::{Context, Result};
use plotters::prelude::*;
use std::path::Path;

/// (step, mean, std) of one logged update.
pub type Point = (f64, f64, f64);

/// (step, mean, std) per logged update of one (mode, variant), over the runs found on disk.
pub fn aggregate(
    dir: &Path,
    s: &Setup,
    r: &Reference,
    mode: Mode,
    v: Variant,
) -> Vec<(f64, f64, f64)> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    for t in 0..s.targets(mode).len() {
        for seed in 1..=s.seeds {
            let csv = dir
                .join("runs")
                .join(format!("{}_{t}", mode.key()))
                .join(v.key())
                .join(format!("seed_{seed}"))
                .join("progress.csv");
            if let Ok(curve) = crate::plot::read_curve(&csv) {
                runs.push(
                    curve
                        .into_iter()
                        .map(|(x, y)| (x, r.normalize(mode, t, y)))
                        .collect(),
                );
            }
        }
    }
    let len = runs.iter().map(|c| c.len()).max().unwrap_or(0);
    (0..len)
        .filter_map(|i| {
            let pts: Vec<(f64, f64)> = runs.iter().filter_map(|c| c.get(i).copied()).collect();
            if pts.is_empty() {
                return None;
            }
            let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
            let (m, sd) = irgail_learn::ppo::eval::mean_std(&ys);
            Some((pts[0].0, m, sd))
        })
        .collect()
}

/// Draws the figure to `out`.
pub fn draw(dir: &Path, s: &Setup, r: &Reference, out: &Path) -> Result<()> {
    crate::plot::fonts();
    let root = BitMapBackend::new(out, (1400, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let (title, body) = root.split_vertically(40);
    title.draw_text(
        &format!(
            "{} ({}), budget {}: normalised return (mean ± std over {} seed(s) × {} target(s))",
            s.family, s.obs, s.budget, s.seeds, s.plan.targets_per_mode
        ),
        &("sans-serif", 20).into_font().color(&BLACK),
        (12, 10),
    )?;
    let panels = body.split_evenly((1, 2));
    for (panel, mode) in panels
        .iter()
        .zip([Mode::Interpolation, Mode::Extrapolation])
    {
        let series: Vec<(Variant, Vec<Point>)> = Variant::ALL
            .iter()
            .map(|&v| (v, aggregate(dir, s, r, mode, v)))
            .collect();
        let x1 = series
            .iter()
            .flat_map(|(_, c)| c.iter().map(|p| p.0))
            .fold(1.0f64, f64::max);
        let (mut y0, mut y1) = (0.0f64, 1.0f64);
        for (_, c) in &series {
            for p in c {
                y0 = y0.min(p.1 - p.2);
                y1 = y1.max(p.1 + p.2);
            }
        }
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{mode:?} targets"), ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..x1, (y0 - 0.05)..(y1 + 0.05))?;
        chart
            .configure_mesh()
            .x_desc("environment steps")
            .y_desc("normalised return")
            .x_label_formatter(&|x| format!("{:.0}k", x / 1000.0))
            .label_style(("sans-serif", 13))
            .draw()?;
        for (i, (v, c)) in series.iter().enumerate() {
            if c.is_empty() {
                continue;
            }
            let colour = Palette99::pick(i).to_rgba();
            let mut band: Vec<(f64, f64)> = c.iter().map(|p| (p.0, p.1 + p.2)).collect();
            band.extend(c.iter().rev().map(|p| (p.0, p.1 - p.2)));
            chart.draw_series(std::iter::once(Polygon::new(
                band,
                colour.mix(0.15).filled(),
            )))?;
            chart
                .draw_series(LineSeries::new(
                    c.iter().map(|p| (p.0, p.1)),
                    colour.stroke_width(2),
                ))?
                .label(v.label())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()?;
    }
    root.present()
        .with_context(|| format!("cannot write {}", out.display()))?;
    Ok(())
}
