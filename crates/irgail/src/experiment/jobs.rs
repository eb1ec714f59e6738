//! The experiment as a graph of jobs: what each job runs, what it reads and writes, what it
//! waits for, and how it is known to be finished. The sequential run, `--jobs N`, `--plan`,
//! `--status` and the Slurm executor all use this one list.
use super::{
    expert, reference, reference_dir, repr_dir, repr_sets, run_args, run_dir, Mode, Setup, Variant,
};
use crate::collect::{self, CollectArgs};
use crate::train_repr::TrainReprArgs;
use anyhow::Result;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The pipeline's stages, in the order they depend on each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// PPO experts on the training robots and on each target (the per-target reference).
    Experts,
    /// Demonstrations, representation data, TPIL negatives.
    Collect,
    /// The representation module and its ablations, one per seed.
    Repr,
    /// `reference.json`: the reference returns.
    Reference,
    /// The imitation runs.
    Imitate,
    /// `results.json` and `table.md`.
    Results,
}

impl Stage {
    /// Every stage in dependency order.
    pub const ALL: [Stage; 6] = [
        Stage::Experts,
        Stage::Collect,
        Stage::Repr,
        Stage::Reference,
        Stage::Imitate,
        Stage::Results,
    ];
    /// Its name in ids and file names.
    pub fn key(self) -> &'static str {
        match self {
            Stage::Experts => "experts",
            Stage::Collect => "collect",
            Stage::Repr => "repr",
            Stage::Reference => "reference",
            Stage::Imitate => "imitate",
            Stage::Results => "results",
        }
    }
}

/// What a job does.
#[derive(Debug, Clone, PartialEq)]
pub enum Work {
    /// Expert `i` on the training robot `i` (seed 100 + i + `expert.seed_offset`).
    Expert(usize),
    /// The reference expert of target `t` of `mode` (seed 300 + k, k counting the targets).
    TargetExpert(Mode, usize, u64),
    /// `collect` (seed 0).
    Collect,
    /// Representation `name` with seed `seed`.
    Repr(&'static str, u64),
    /// `reference.json`.
    Reference,
    /// One imitation run.
    Imitate(Mode, usize, Variant, u64),
    /// `results.json` and `table.md`.
    Results,
}

/// One job of the experiment.
#[derive(Debug, Clone, Serialize)]
pub struct Job {
    /// Unique, stable id, e.g. `imitate_ext_1_irgail_seed_2`.
    pub id: String,
    /// Its stage.
    pub stage: Stage,
    /// The command that runs this job alone (given its dependencies are done).
    pub command: Vec<String>,
    /// Files and folders it reads.
    pub inputs: Vec<PathBuf>,
    /// Files and folders it writes.
    pub outputs: Vec<PathBuf>,
    /// Ids of the jobs that must have finished first.
    pub deps: Vec<String>,
    /// Estimated cost in environment steps (the progress bar's unit).
    pub cost_steps: u64,
    /// The file whose existence says the job finished (written last by the job).
    pub done_marker: PathBuf,
    /// What it does.
    #[serde(skip)]
    pub work: Work,
}

impl Job {
    /// Whether the job has finished (its completion marker exists).
    pub fn is_done(&self) -> bool {
        self.done_marker.exists()
    }
}

fn expert_dir(out: &Path, i: usize) -> PathBuf {
    out.join("experts").join(format!("expert_{i}"))
}

/// Every job of the experiment in `out`, in an order that respects the dependencies (the
/// sequential run's order).
pub fn jobs(out: &Path, s: &Setup) -> Vec<Job> {
    let p = &s.plan;
    let cmd = |id: &str| {
        vec![
            "irgail".to_string(),
            "experiment".into(),
            "--out".into(),
            out.display().to_string(),
            "--job".into(),
            id.to_string(),
        ]
    };
    let mut jobs = Vec::new();
    let mut push = |id: String,
                    stage: Stage,
                    work: Work,
                    inputs: Vec<PathBuf>,
                    outputs: Vec<PathBuf>,
                    deps: Vec<String>,
                    cost_steps: u64,
                    done_marker: PathBuf| {
        jobs.push(Job {
            command: cmd(&id),
            id,
            stage,
            inputs,
            outputs,
            deps,
            cost_steps,
            done_marker,
            work,
        })
    };
    let experiment_json = out.join("experiment.json");
    let mut expert_ids = Vec::new();
    let expert_cost = p.expert_steps * s.settings.expert.tries as u64;
    for i in 0..s.experts.len() {
        let dir = expert_dir(out, i);
        let id = format!("expert_{i}");
        expert_ids.push(id.clone());
        push(
            id,
            Stage::Experts,
            Work::Expert(i),
            vec![experiment_json.clone()],
            vec![dir.clone()],
            vec![],
            expert_cost,
            dir.join("policy.json"),
        );
    }
    let (mut reference_ids, mut reference_dirs) = (Vec::new(), Vec::new());
    let mut k = 0;
    for mode in [Mode::Interpolation, Mode::Extrapolation] {
        for t in 0..s.targets(mode).len() {
            let dir = reference_dir(out, mode, t);
            let id = format!("target_expert_{}_{t}", mode.key());
            reference_ids.push(id.clone());
            reference_dirs.push(dir.clone());
            push(
                id,
                Stage::Experts,
                Work::TargetExpert(mode, t, k),
                vec![experiment_json.clone()],
                vec![dir.clone()],
                vec![],
                expert_cost,
                dir.join("policy.json"),
            );
            k += 1;
        }
    }
    let data = out.join("data");
    push(
        "collect".into(),
        Stage::Collect,
        Work::Collect,
        (0..s.experts.len()).map(|i| expert_dir(out, i)).collect(),
        vec![data.clone()],
        expert_ids,
        0,
        data.join("repr.safetensors"),
    );
    let mut repr_ids = Vec::new();
    for seed in 1..=s.seeds {
        for v in &s.variants {
            let Some(name) = v.repr() else { continue };
            let dir = repr_dir(out, name, seed);
            let id = format!("repr_{name}_seed_{seed}");
            repr_ids.push((name, seed, id.clone()));
            push(
                id,
                Stage::Repr,
                Work::Repr(name, seed),
                vec![data.clone()],
                vec![dir.clone()],
                vec!["collect".into()],
                0,
                // written last by `train_repr::train` (by `repr_tries::train` with
                // `repr.tries` > 1, after the chosen try's files and tries.json)
                dir.join("invariance.json"),
            );
        }
    }
    let mut ref_deps = reference_ids.clone();
    ref_deps.push("collect".into());
    let mut ref_inputs: Vec<PathBuf> = vec![data.join("demos.safetensors")];
    ref_inputs.extend(reference_dirs);
    push(
        "reference".into(),
        Stage::Reference,
        Work::Reference,
        ref_inputs,
        vec![out.join("reference.json")],
        ref_deps,
        0,
        out.join("reference.json"),
    );
    let mut run_ids = Vec::new();
    for seed in 1..=s.seeds {
        for mode in [Mode::Interpolation, Mode::Extrapolation] {
            for t in 0..s.targets(mode).len() {
                for &v in &s.variants {
                    let dir = run_dir(out, mode, t, v, seed);
                    let id = format!("imitate_{}_{t}_{}_seed_{seed}", mode.key(), v.key());
                    let mut deps = vec!["collect".to_string()];
                    let mut inputs = vec![data.clone()];
                    if let Some(name) = v.repr() {
                        let (_, _, rid) = repr_ids
                            .iter()
                            .find(|(n, s, _)| *n == name && *s == seed)
                            .expect("every representation a variant uses is a job");
                        deps.push(rid.clone());
                        inputs.push(repr_dir(out, name, seed));
                    }
                    run_ids.push(id.clone());
                    push(
                        id,
                        Stage::Imitate,
                        Work::Imitate(mode, t, v, seed),
                        inputs,
                        vec![dir.clone()],
                        deps,
                        p.imitation_steps * s.settings.imitate.tries as u64,
                        dir.join("result.json"),
                    );
                }
            }
        }
    }
    let mut deps = run_ids;
    deps.push("reference".into());
    push(
        "results".into(),
        Stage::Results,
        Work::Results,
        vec![out.join("reference.json"), out.join("runs")],
        vec![out.join("results.json"), out.join("table.md")],
        deps,
        0,
        out.join("table.md"),
    );
    jobs
}

/// Runs one job (its dependencies must be done). `overall` counts environment steps.
pub fn run_job(
    out: &Path,
    s: &Setup,
    job: &Job,
    quiet: bool,
    overall: &indicatif::ProgressBar,
) -> Result<()> {
    // A finished job is never redone (the executors read the same marker).
    if job.is_done() {
        overall.inc(job.cost_steps);
        return Ok(());
    }
    let p = &s.plan;
    match &job.work {
        Work::Expert(i) => expert(
            s,
            &s.experts[*i],
            s.settings.expert.expert_seed(*i),
            &expert_dir(out, *i),
            quiet,
            overall,
        ),
        Work::TargetExpert(mode, t, k) => expert(
            s,
            &s.targets(*mode)[*t],
            300 + k,
            &reference_dir(out, *mode, *t),
            quiet,
            overall,
        ),
        Work::Collect => collect::collect(&CollectArgs {
            robot: s.family,
            obs: s.obs,
            experts: (0..s.experts.len()).map(|i| expert_dir(out, i)).collect(),
            out: out.join("data"),
            trajectories: p.trajectories,
            random_robots: p.random_robots,
            random_steps: p.random_steps,
            space_robots: s.settings.data.space_robot_count(),
            extra_robots: if s.settings.data.target_rollouts {
                s.interpolation
                    .iter()
                    .chain(&s.extrapolation)
                    .map(|c| c.to_string())
                    .collect()
            } else {
                Vec::new()
            },
            expert_repr_steps: p.expert_repr_steps,
            negative_steps: p.negative_steps,
            seed: 0,
        })
        .map(|o| {
            if let Some(w) = o.weak_expert_warning() {
                overall.suspend(|| eprintln!("{w}"));
            }
        }),
        Work::Repr(name, seed) => crate::repr_tries::train(
            &TrainReprArgs {
                data: out.join("data"),
                out: repr_dir(out, name, *seed),
                sets: repr_sets(s, name),
                seed: *seed,
                checkpoint_every: 500,
                quiet,
            },
            s.settings.repr_choice.tries,
        )
        .map(|_| ()),
        Work::Reference => reference(out, s).map(|_| ()),
        Work::Imitate(mode, t, v, seed) => {
            let a = run_args(out, s, *mode, *t, *v, *seed, quiet);
            crate::imitation_tries::train(&a, s.settings.imitate.tries, Some(overall)).map(|_| ())
        }
        Work::Results => super::write_results(out).map(|_| ()),
    }
}
