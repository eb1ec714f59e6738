//! Pictures of an experiment: robot renderings, the coupling figure, the latent space, learning
//! curves, and a report page that puts them together with the table and the settings.
pub mod coupling;
pub mod curves;
pub mod latent;
pub mod render_cmd;
pub mod rollout;

use crate::experiment::results::{Reference, Results};
use crate::experiment::{Mode, Setup};
use anyhow::{bail, Context, Result};
use irgail_core::dataset;
use irgail_robots::render;
use irgail_robots::{ObsMode, RobotConfig, RobotEnv};
use std::path::{Path, PathBuf};

/// `irgail figure …`.
#[derive(clap::Subcommand)]
pub enum FigureCommand {
    /// States of several robots that the representation couples together (Figure 3).
    Coupling(FigureArgs),
    /// PCA of encoded states coloured by robot, next to the raw observations.
    Latent(FigureArgs),
    /// Normalised return against steps, mean and band per algorithm, per target mode.
    Curves(FigureArgs),
}

/// Options of every figure.
#[derive(clap::Args)]
pub struct FigureArgs {
    /// An experiment directory (from `irgail experiment`).
    #[arg(long)]
    pub experiment: PathBuf,
    /// Output PNG (default: <experiment>/report/<figure>.png).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Options of `irgail report`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// An experiment directory (from `irgail experiment`).
    #[arg(long)]
    pub experiment: PathBuf,
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).with_context(|| {
        format!(
            "cannot read {} (is this an experiment directory?)",
            path.display()
        )
    })?;
    serde_json::from_str(&text).with_context(|| format!("{} is not valid", path.display()))
}

fn setup(dir: &Path) -> Result<Setup> {
    read_json(&dir.join("experiment.json"))
}

fn out_path(a: &FigureArgs, name: &str) -> Result<PathBuf> {
    let p = a
        .out
        .clone()
        .unwrap_or_else(|| a.experiment.join("report").join(format!("{name}.png")));
    if let Some(d) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d)?;
    }
    Ok(p)
}

/// Draws the coupling figure; returns the robots of its rows.
pub fn coupling_figure(dir: &Path, out: &Path, groups: usize, steps: usize) -> Result<Vec<String>> {
    let s = setup(dir)?;
    let repr = crate::imitate::load_repr(
        &crate::experiment::repr_dir(dir, "full", 1),
        s.family,
        s.obs,
    )?;
    let mut robots: Vec<(String, RobotConfig, PathBuf)> = s
        .experts
        .iter()
        .enumerate()
        .map(|(i, c)| {
            (
                format!("expert {i}"),
                c.clone(),
                dir.join(format!("experts/expert_{i}")),
            )
        })
        .collect();
    for mode in [Mode::Interpolation, Mode::Extrapolation] {
        for (t, c) in s.targets(mode).iter().enumerate() {
            robots.push((
                format!("{} target {t} (IR-GAIL seed 1)", mode.key()),
                c.clone(),
                dir.join(format!("runs/{}_{t}/irgail/seed_1", mode.key())),
            ));
        }
    }
    let zs = repr.cfg.z_state;
    let mut encoded = Vec::new();
    for (_, config, policy) in &robots {
        let expert = crate::expert::load_dir(policy)?;
        let mut env = RobotEnv::new(config, s.obs)?;
        let v = rollout::visit(&expert, &mut env, steps, 0)?;
        let c: Vec<f32> = (0..v.states.len())
            .flat_map(|_| config.values().iter().map(|&x| x as f32))
            .collect();
        let z = repr.encode_states(&v.obs, &c)?;
        encoded.push((v.states, z));
    }
    let anchor_rows = coupling::farthest_points(&encoded[0].1, zs, groups);
    let anchors: Vec<f32> = anchor_rows
        .iter()
        .flat_map(|&i| encoded[0].1[i * zs..(i + 1) * zs].iter().copied())
        .collect();
    let mut frames = Vec::new();
    for ((_, config, _), (states, z)) in robots.iter().zip(&encoded) {
        let mut draw = RobotEnv::new(config, ObsMode::Angle)?;
        let row = coupling::nearest(&anchors, z, zs)
            .into_iter()
            .map(|i| render::render(&mut draw, &states[i]))
            .collect::<Result<Vec<_>, _>>()?;
        frames.push(row);
    }
    let grid = coupling::grid(&frames, 0.5, 6).context("nothing to draw")?;
    let labels: Vec<String> = robots
        .iter()
        .map(|(n, c, _)| {
            let short: Vec<String> = s
                .family
                .params()
                .iter()
                .zip(c.values())
                .map(|(p, v)| format!("{} {v:.2}", p.name))
                .collect();
            let lines: Vec<String> = short.chunks(2).map(|c| c.join(", ")).collect();
            format!("{n}\n{}", lines.join("\n"))
        })
        .collect();
    let pm = coupling::labelled(&grid, frames.len(), &labels, 260).context("label column")?;
    pm.save_png(out)
        .with_context(|| format!("cannot write {}", out.display()))?;
    Ok(robots.iter().map(|(n, c, _)| format!("{n}: {c}")).collect())
}

/// Draws the latent figure; returns its numbers.
pub fn latent_figure(dir: &Path, out: &Path) -> Result<latent::LatentStats> {
    let s = setup(dir)?;
    let repr = crate::imitate::load_repr(
        &crate::experiment::repr_dir(dir, "full", 1),
        s.family,
        s.obs,
    )?;
    let (t, _) = dataset::load(&dir.join("data/repr.safetensors"))?;
    let robots: Vec<u32> = (0..s.plan.random_robots as u32)
        .step_by(2)
        .take(8)
        .collect();
    let per = 150;
    let (od, cd) = (t.obs_dim, t.cfg_dim);
    let (mut raw, mut c, mut labels) = (Vec::new(), Vec::new(), Vec::new());
    for (k, &r) in robots.iter().enumerate() {
        let rows: Vec<usize> = (0..t.len()).filter(|&i| t.robot[i] == r).collect();
        let stride = (rows.len() / per).max(1);
        for &i in rows.iter().step_by(stride).take(per) {
            raw.extend_from_slice(&t.s[i * od..(i + 1) * od]);
            c.extend_from_slice(&t.c[i * cd..(i + 1) * cd]);
            labels.push(k as u32);
        }
    }
    if labels.is_empty() {
        bail!(
            "{}: no random-robot rows",
            dir.join("data/repr.safetensors").display()
        );
    }
    let z = repr.encode_states(&raw, &c)?;
    let std = irgail_learn::repr::model::Standardizer::fit(&raw, od).apply(&raw);
    let stats = latent::LatentStats {
        robots: robots.len(),
        per_robot: labels.len() / robots.len(),
        knn_raw: latent::knn_accuracy(&std, od, &labels, 5),
        knn_latent: latent::knn_accuracy(&z, repr.cfg.z_state, &labels, 5),
        chance: 1.0 / robots.len() as f64,
    };
    latent::draw(
        &std,
        od,
        &z,
        repr.cfg.z_state,
        &labels,
        &format!(
            "{} ({}): {} random-policy robots from B; 5-NN robot accuracy raw {:.2}, latent {:.2} (chance {:.2})",
            s.family, s.obs, stats.robots, stats.knn_raw, stats.knn_latent, stats.chance
        ),
        out,
    )?;
    Ok(stats)
}

/// `irgail figure …`.
pub fn run(cmd: &FigureCommand) -> Result<()> {
    match cmd {
        FigureCommand::Coupling(a) => {
            let out = out_path(a, "coupling")?;
            let rows = coupling_figure(&a.experiment, &out, 5, 300)?;
            println!("wrote {} (rows: {})", out.display(), rows.join("; "));
        }
        FigureCommand::Latent(a) => {
            let out = out_path(a, "latent")?;
            let st = latent_figure(&a.experiment, &out)?;
            println!("wrote {}: {}", out.display(), serde_json::to_string(&st)?);
        }
        FigureCommand::Curves(a) => {
            let out = out_path(a, "curves")?;
            let s = setup(&a.experiment)?;
            let r: Reference = read_json(&a.experiment.join("reference.json"))?;
            curves::draw(&a.experiment, &s, &r, &out)?;
            println!("wrote {}", out.display());
        }
    }
    Ok(())
}

/// `irgail report`: `<experiment>/report/report.md` with the table, the figures and the settings.
pub fn report(a: &ReportArgs) -> Result<()> {
    let dir = &a.experiment;
    let s = setup(dir)?;
    let results: Results = read_json(&dir.join("results.json"))?;
    let out = dir.join("report");
    std::fs::create_dir_all(&out)?;
    curves::draw(dir, &s, &results.reference, &out.join("curves.png"))?;
    let lat = latent_figure(dir, &out.join("latent.png"))?;
    let rows = coupling_figure(dir, &out.join("coupling.png"), 5, 300)?;
    let mut md = format!(
        "# {} ({}), budget {}\n\nWritten by `irgail report --experiment {}` ({}).\n\n## Table\n\n{}\n",
        s.family,
        s.obs,
        s.budget,
        dir.display(),
        crate::expert::code_version(),
        crate::table::markdown(std::slice::from_ref(&results))
    );
    md.push_str("## Learning curves\n\n![learning curves](curves.png)\n\nNormalised return of the learner's recent training episodes (stochastic policy) against environment steps; the table scores the deterministic policy at the end.\n\n");
    md.push_str(&format!(
        "## Latent space\n\n![latent space](latent.png)\n\n5-nearest-neighbour accuracy of telling the robot ({} robots, {} points each, chance {:.2}) from a point: raw observations {:.2}, state representation {:.2}.\n\n",
        lat.robots, lat.per_robot, lat.chance, lat.knn_raw, lat.knn_latent
    ));
    md.push_str("## Coupled states\n\n![coupling](coupling.png)\n\nColumns: anchor points in the state representation (farthest-point sampling over expert 0's encoded states); each row's picture is that robot's visited state nearest to the anchor. Rows:\n\n");
    for r in &rows {
        md.push_str(&format!("- {r}\n"));
    }
    md.push_str(&format!(
        "\n## Settings\n\n```json\n{}\n```\n",
        serde_json::to_string_pretty(&s)?
    ));
    irgail_learn::checkpoint::write_atomic(&out.join("report.md"), md.as_bytes())?;
    println!("wrote {}", out.join("report.md").display());
    Ok(())
}
