//! `irgail train-repr`: the invariant representation module on a dataset from `irgail collect`.
//!
//! The output directory holds `losses.csv` (every step: total loss, each term, both MI
//! estimates, with `c_adversary` the adversarial probes' errors and with `hsic` HSIC(μ, c) of
//! each code, NaN without), `checkpoint.{safetensors,json}` (every `--checkpoint-every` steps, atomically;
//! restarted with the same options a killed run resumes from it, the CSV cut back to its step),
//! and at the end `repr.{safetensors,json}` and `invariance.json` (the held-out report).
use crate::csv_log;
use crate::expert::code_version;
use anyhow::{bail, Result};
use candle_core::Device;
use irgail_core::dataset::{self, Transitions};
use irgail_learn::repr::align::RobotAlignment;
use irgail_learn::repr::data::split_holdout;
use irgail_learn::repr::probe::{mean_r2, report, InvarianceReport};
use irgail_learn::repr::{DataInfo, ReprConfig, ReprLosses, ReprTrainer};
use irgail_robots::Family;
use std::io::Write;
use std::path::PathBuf;

/// Options of `irgail train-repr`.
#[derive(clap::Args)]
pub struct TrainReprArgs {
    /// A directory from `irgail collect` (its repr.safetensors is used).
    #[arg(long)]
    pub data: PathBuf,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Settings, `field=value` (repeatable), e.g. --set steps=2000 --set lambda_dyn=0.
    #[arg(long = "set")]
    pub sets: Vec<String>,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Steps between checkpoints.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 500)]
    pub checkpoint_every: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Representation settings from `field=value` overrides.
pub fn config(sets: &[String]) -> Result<ReprConfig> {
    let cfg: ReprConfig =
        crate::overrides::apply(&ReprConfig::default(), sets, "--set", "representation")?;
    cfg.validate()?;
    Ok(cfg)
}

/// What the trainer reads from a dataset's header: the family's configuration bounds (for
/// `c_scaling = space`) and which robots are random-policy rollouts (for `mine_rows = random`).
pub fn data_info(family: Family, header: &dataset::DatasetHeader) -> DataInfo {
    DataInfo {
        c_bounds: Some((
            family.params().iter().map(|p| p.low).collect(),
            family.params().iter().map(|p| p.high).collect(),
        )),
        random_robot: Some(
            header
                .robots
                .iter()
                .map(|r| r.policy_kind == "random")
                .collect(),
        ),
    }
}

/// The per-robot alignment of `tr`'s trained codes (`repr.align_robots`): each random-policy
/// robot of the data measured on its training rows (not the held-out ones the report reads),
/// and the experts' robots on the random-policy rollouts of the data folder's TPIL negatives
/// (`negatives.safetensors`, when it is there).
fn alignment(
    tr: &ReprTrainer,
    data: &Transitions,
    info: &DataInfo,
    dir: &std::path::Path,
    family: Family,
    obs_mode: &str,
) -> Result<RobotAlignment> {
    let random = info.random_robot.as_deref().unwrap_or(&[]);
    let (train_rows, _) = split_holdout(data, tr.model.cfg.holdout_fraction);
    let rows: Vec<usize> = train_rows
        .into_iter()
        .filter(|&i| random.get(data.robot[i] as usize) == Some(&true))
        .collect();
    let path = dir.join("negatives.safetensors");
    let negatives = if path.exists() {
        let (n, h) = dataset::load(&path)?;
        if h.family != family.name() || h.obs_mode != obs_mode {
            bail!(
                "{}: negatives of {} ({}) beside representation data of {family} ({obs_mode})",
                path.display(),
                h.family,
                h.obs_mode
            );
        }
        Some(n)
    } else {
        None
    };
    let mut sources = vec![(data, rows)];
    if let Some(n) = &negatives {
        sources.push((n, (0..n.robot.len()).collect()));
    }
    Ok(RobotAlignment::fit(&tr.model, &sources)?)
}

/// `irgail train-repr`: trains and prints the invariance report.
pub fn run(args: &TrainReprArgs) -> Result<()> {
    let rep = train(args)?;
    println!(
        "invariance report (held-out, {} transitions):",
        rep.holdout_transitions
    );
    println!(
        "  reconstruction: state {:.4}, action {:.4}; latent dynamics {:.4}",
        rep.rec_state, rep.rec_action, rep.dynamics
    );
    println!(
        "  probe R² for c: from z_s {:.3} (raw states {:.3}); from z_a {:.3} (raw actions {:.3})",
        rep.r2_c_from_z_state, rep.r2_c_from_state, rep.r2_c_from_z_action, rep.r2_c_from_action
    );
    println!(
        "  probe R² for c from the mean encodings: μ_s {:.3}, μ_a {:.3}",
        rep.r2_c_from_mean_z_state, rep.r2_c_from_mean_z_action
    );
    println!(
        "  probe R² for the state (mean over its dimensions; per dimension in invariance.json): from z_s {:.3}, from μ_s {:.3}",
        mean_r2(&rep.r2_state_from_z_state_per_dim),
        mean_r2(&rep.r2_state_from_mean_z_state_per_dim)
    );
    Ok(())
}

/// Trains (or resumes) the representation of `args`; returns its invariance report (also
/// written to `invariance.json`, last: the stage's completion marker).
pub fn train(args: &TrainReprArgs) -> Result<InvarianceReport> {
    train_inner(args, None)
}

/// [`train`], and a second held-out report whose probes use `selection_seed` (their own
/// fit/test halves and initialisations), written to `selection.json` before `invariance.json`:
/// what `crate::repr_tries` chooses by, so the reported R² is not the one it minimised.
pub fn train_with_selection(args: &TrainReprArgs, selection_seed: u64) -> Result<InvarianceReport> {
    train_inner(args, Some(selection_seed))
}

fn train_inner(args: &TrainReprArgs, selection_seed: Option<u64>) -> Result<InvarianceReport> {
    let cfg = config(&args.sets)?;
    let path = args.data.join("repr.safetensors");
    let (data, header) = dataset::load(&path)?;
    let family: Family = header.family.parse()?;
    if header.config_names.len() != family.params().len() {
        bail!(
            "{}: {} configuration columns, robot '{family}' has {}",
            path.display(),
            header.config_names.len(),
            family.params().len()
        );
    }
    std::fs::create_dir_all(&args.out)?;
    let info = data_info(family, &header);
    let mut tr = ReprTrainer::with_info(cfg.clone(), &data, &info, args.seed, &Device::Cpu)?;
    let log_path = args.out.join("losses.csv");
    let run = serde_json::json!({ "data": path.display().to_string(), "family": family.name(), "obs_mode": header.obs_mode, "seed": args.seed, "code_version": code_version() });
    if args.out.join("checkpoint.json").exists() {
        let (tensors, meta) =
            irgail_learn::checkpoint::load(&args.out, "checkpoint", &Device::Cpu)?;
        if meta["run"]["data"] != run["data"]
            || meta["run"]["seed"] != run["seed"]
            // Compared as settings, not as JSON: a checkpoint from before a setting existed
            // lacks its field, which reads as that setting's default. Only the training part:
            // the checkpoint is written before the pruning and the alignment, so a finished
            // run resumed with other post-training settings redoes those alone.
            || serde_json::from_value::<ReprConfig>(meta["trainer"]["cfg"].clone())
                .ok()
                .map(|c| c.training_part())
                != Some(cfg.training_part())
        {
            bail!(
                "{} holds a different run; use another --out or the same options",
                args.out.display()
            );
        }
        tr.restore(&tensors, &meta["trainer"])?;
        crate::csv_log::truncate(&log_path, &csv_log::header::<ReprLosses>(), tr.step)?;
        eprintln!("resuming {} at step {}", args.out.display(), tr.step);
    } else {
        std::fs::write(&log_path, csv_log::header::<ReprLosses>() + "\n")?;
    }
    let save = |tr: &ReprTrainer, stem: &str| -> Result<()> {
        let meta = serde_json::json!({ "run": run, "trainer": tr.state_json() });
        irgail_learn::checkpoint::save(&args.out, stem, &tr.tensors()?, meta)?;
        Ok(())
    };
    let bar = crate::progress::bar(cfg.steps as u64, args.quiet);
    bar.set_position(tr.step as u64);
    let mut log = std::fs::OpenOptions::new().append(true).open(&log_path)?;
    while tr.step < cfg.steps {
        let l = match tr.step() {
            Ok(l) => l,
            Err(e @ irgail_learn::LearnError::Diverged { .. }) => {
                bar.abandon();
                bail!("{e} ({}/checkpoint.*)", args.out.display());
            }
            Err(e) => return Err(e.into()),
        };
        writeln!(log, "{}", csv_log::row(&l, &[]))?;
        bar.set_position(l.step as u64);
        if l.step % 50 == 0 {
            let probe = if l.probe_state.is_nan() {
                String::new()
            } else {
                format!("  P err s {:.3} a {:.3}", l.probe_state, l.probe_action)
            };
            let hsic = |v: f64| {
                if v.is_nan() {
                    "-".into()
                } else {
                    format!("{v:.4}")
                }
            };
            let hsic = if l.hsic_state.is_nan() && l.hsic_action.is_nan() {
                String::new()
            } else {
                format!("  HSIC s {} a {}", hsic(l.hsic_state), hsic(l.hsic_action))
            };
            bar.set_message(format!(
                "rec {:.3}  dyn {:.3}  I(z_s;c) {:.3}{probe}{hsic}",
                l.rec_state, l.dynamics, l.mi_state
            ));
        }
        if l.step % args.checkpoint_every == 0 {
            log.flush()?;
            save(&tr, "checkpoint")?;
        }
    }
    bar.finish();
    log.flush()?;
    // The checkpoint holds the trained state before pruning, so that a run killed after it
    // prunes and refits again from the same state (both deterministic).
    save(&tr, "checkpoint")?;
    tr.prune_inactive()?;
    tr.refit_decoders()?;
    tr.model.align = if cfg.align_robots {
        Some(alignment(
            &tr,
            &data,
            &info,
            &args.data,
            family,
            &header.obs_mode,
        )?)
    } else {
        None
    };
    save(&tr, "repr")?;
    if let Some(seed) = selection_seed {
        let text = serde_json::to_string_pretty(&report(&tr, seed)?)?;
        irgail_learn::checkpoint::write_atomic(&args.out.join("selection.json"), text.as_bytes())?;
    }
    let rep = report(&tr, args.seed + 17)?;
    let text = serde_json::to_string_pretty(&rep)?;
    irgail_learn::checkpoint::write_atomic(&args.out.join("invariance.json"), text.as_bytes())?;
    Ok(rep)
}
