//! `irgail separate`: how well a fresh discriminator tells one dataset's transitions from
//! another's, on the features GAIL (raw) or IR-GAIL (the codes) would give it.
//!
//! A diagnostic of what a representation keeps and drops. Two uses:
//! - the demonstrations against a target robot's own expert (e.g. `irgail collect --experts`
//!   on an experiment's `references/`): an accuracy near ½ means the target's best behaviour
//!   looks like the demonstrations, so the imitation reward can lead there; near 1, the
//!   features keep what tells the robots apart and the reward pushes away from it;
//! - the demonstrations against random-policy rows: an accuracy near 1 means the features keep
//!   what tells expert from non-expert behaviour.
//!
//! The discriminator is the imitation's (same network, loss, input standardisation and
//! settings, `--disc`), trained for `--iterations` × `updates` Adam steps on three quarters of
//! each side's episodes (those whose id is not 3 mod 4) and scored on the rest; sampled codes
//! are drawn anew every iteration, as in the imitation, and scored as the mean over 8 draws.
use crate::imitate::{disc_config, load_data, load_repr, LatentInput};
use anyhow::{bail, Context, Result};
use candle_core::Device;
use irgail_core::dataset::{DatasetHeader, Transitions};
use irgail_learn::imitation::disc::{softplus_f64, DiscBatchSource};
use irgail_learn::imitation::{Discriminator, EncodedParts, Featurizer};
use irgail_robots::{Family, ObsMode};
use rand::SeedableRng;
use serde::Serialize;
use std::path::PathBuf;

/// Options of `irgail separate`.
#[derive(clap::Args, Clone)]
pub struct SeparateArgs {
    /// Robot family of both datasets.
    #[arg(long)]
    pub robot: Family,
    /// Observation mode of both datasets.
    #[arg(long, default_value = "angle")]
    pub obs: ObsMode,
    /// The side labelled expert (e.g. an experiment's `data/demos.safetensors`).
    #[arg(long)]
    pub expert: PathBuf,
    /// The other side (labelled agent).
    #[arg(long)]
    pub other: PathBuf,
    /// Keep only these robot ids of `--expert` (comma separated; default: all).
    #[arg(long, value_delimiter = ',')]
    pub expert_robots: Vec<u32>,
    /// Keep only these robot ids of `--other` (comma separated; default: all).
    #[arg(long, value_delimiter = ',')]
    pub other_robots: Vec<u32>,
    /// A representation from `irgail train-repr`: the discriminator reads its codes, as
    /// IR-GAIL's does (default: raw (s, a), as GAIL's).
    #[arg(long)]
    pub repr: Option<PathBuf>,
    /// With `--repr`: posterior samples or means.
    #[arg(long, default_value = "sample")]
    pub latent: LatentInput,
    /// With `--repr`: which of the state and action are encoded (both, state, action).
    #[arg(long, default_value = "both")]
    pub encode: EncodedParts,
    /// Discriminator setting overrides, `field=value` (repeatable), as `irgail imitate --disc`.
    #[arg(long = "disc")]
    pub disc_sets: Vec<String>,
    /// Training iterations (each `updates` Adam steps).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 150)]
    pub iterations: usize,
    /// A third dataset the trained discriminator scores but never trains on (all its rows),
    /// e.g. a target robot's own expert after training against its random-policy rows: does
    /// the target's best behaviour get the demonstrations' reward?
    #[arg(long)]
    pub score: Option<PathBuf>,
    /// Keep only these robot ids of `--score` (comma separated; default: all).
    #[arg(long, value_delimiter = ',')]
    pub score_robots: Vec<u32>,
    /// Seed of the discriminator's start, its minibatches and the posterior draws.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Held-out scores of one side, or of one robot of it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SideScore {
    /// Robot id in its dataset (`None`: the whole side).
    pub robot: Option<u32>,
    /// The robot's configuration factors (`None` for the whole side).
    pub config: Option<Vec<f64>>,
    /// Held-out rows.
    pub rows: usize,
    /// Fraction classified as this side (D > ½ for the expert side, D < ½ for the other).
    pub accuracy: f64,
    /// Mean D.
    pub mean_d: f64,
    /// Mean imitation reward −log(1 − D).
    pub mean_reward: f64,
}

/// What a state code keeps of the observation on one set of rows: per observation component,
/// the held-out R² of an MLP probe (the invariance report's) predicting it, standardised on
/// these rows, from the code, and
/// per code dimension its signal-to-noise ratio Var(μ_d) / E[σ_d²] on these rows.
#[derive(Debug, Clone, Serialize)]
pub struct StateKept {
    /// `expert`, `other` or `score`.
    pub rows_of: String,
    /// Rows.
    pub rows: usize,
    /// R² of each observation component from one posterior sample of z_s (`None`: constant).
    pub r2_from_sample: Vec<Option<f64>>,
    /// R² of each observation component from the posterior mean.
    pub r2_from_mean: Vec<Option<f64>>,
    /// Var(μ_d) / E[σ_d²] of each state-code dimension on these rows (`repr::active::snr`;
    /// +∞, printed as null, where E[σ_d²] = 0).
    pub snr: Vec<f64>,
}

/// [`StateKept`] of `t`'s rows under `model` (probe seed `seed`).
fn state_kept(
    model: &irgail_learn::repr::ReprModel,
    t: &Transitions,
    rows_of: &str,
    seed: u64,
    rng: &mut rand_pcg::Pcg32,
) -> Result<StateKept> {
    use irgail_learn::repr::probe::probe_r2_per_dim;
    use rand_distr::{Distribution, StandardNormal};
    let (mu, sd) = model.state_posteriors(&t.s, &t.c)?;
    let z = mu.len() / t.len();
    let sample: Vec<f32> = mu
        .iter()
        .zip(&sd)
        .map(|(m, s)| m + s * <StandardNormal as Distribution<f32>>::sample(&StandardNormal, rng))
        .collect();
    // The probe's targets standardised on these rows, so that a component that barely moves
    // here (cos θ of a balanced pole) is fitted at the scale it has.
    let s = irgail_learn::repr::model::Standardizer::fit(&t.s, t.obs_dim).apply(&t.s);
    Ok(StateKept {
        rows_of: rows_of.into(),
        rows: t.len(),
        r2_from_sample: probe_r2_per_dim(&sample, z, &s, t.obs_dim, seed)?,
        r2_from_mean: probe_r2_per_dim(&mu, z, &s, t.obs_dim, seed)?,
        snr: irgail_learn::repr::active::snr(&mu, &sd, z),
    })
}

/// What `irgail separate` prints.
#[derive(Debug, Clone, Serialize)]
pub struct Separation {
    /// Features: `raw` or `codes`.
    pub features: String,
    /// With codes: `sample` or `mean`, and which parts.
    pub latent: Option<String>,
    /// Balanced held-out accuracy: the mean of the two sides' accuracies.
    pub accuracy: f64,
    /// The expert side.
    pub expert: SideScore,
    /// The other side, and each of its robots.
    pub other: SideScore,
    /// Per robot of the other side.
    pub other_robots: Vec<SideScore>,
    /// `--score`'s rows (accuracy: the fraction with D > ½, taken for expert rows), whole and
    /// per robot.
    pub scored: Option<SideScore>,
    /// Per robot of `--score`.
    pub scored_robots: Vec<SideScore>,
    /// With `--repr`: what the state code keeps of each observation component, on each side's
    /// held-out rows and on `--score`'s rows.
    pub state_kept: Vec<StateKept>,
    /// Adam steps taken.
    pub steps: usize,
}

/// One side's rows, split into training and held-out episodes, and its robots.
struct Side {
    train: Transitions,
    test: Transitions,
    header: DatasetHeader,
}

fn check_robots(keep: &[u32], header: &DatasetHeader, what: &str) -> Result<()> {
    if let Some(&bad) = keep.iter().find(|&&r| r as usize >= header.robots.len()) {
        bail!(
            "{what}: robot id {bad} is not in the dataset, which has robots 0 to {}",
            header.robots.len() - 1
        );
    }
    Ok(())
}

fn side(t: Transitions, header: DatasetHeader, keep: &[u32], what: &str) -> Result<Side> {
    check_robots(keep, &header, what)?;
    let kept = |i: usize| keep.is_empty() || keep.contains(&t.robot[i]);
    let train = t.select(|i| kept(i) && t.episode[i] % 4 != 3);
    let test = t.select(|i| kept(i) && t.episode[i] % 4 == 3);
    if train.is_empty() || test.is_empty() {
        bail!(
            "{what}: {} training and {} held-out rows after the split (episodes 3 mod 4 held out); needs at least 4 episodes",
            train.len(),
            test.len()
        );
    }
    Ok(Side {
        train,
        test,
        header,
    })
}

/// Accuracy, mean D and mean reward of one side's held-out logits.
fn score(logits: &[f32], expert_side: bool) -> (f64, f64, f64) {
    let n = logits.len().max(1) as f64;
    let d = |l: f32| 1.0 / (1.0 + (-(l as f64)).exp());
    let acc = logits
        .iter()
        .filter(|&&l| if expert_side { l > 0.0 } else { l < 0.0 })
        .count() as f64
        / n;
    let mean_d = logits.iter().map(|&l| d(l)).sum::<f64>() / n;
    let reward = logits.iter().map(|&l| softplus_f64(l as f64)).sum::<f64>() / n;
    (acc, mean_d, reward)
}

/// The scores of `logits` (one per row of `t`) as a whole and per robot of `t`.
fn scores(
    logits: &[f32],
    t: &Transitions,
    header: &DatasetHeader,
    expert_side: bool,
) -> (SideScore, Vec<SideScore>) {
    let of = |l: &[f32], robot: Option<u32>| {
        let (accuracy, mean_d, mean_reward) = score(l, expert_side);
        SideScore {
            robot,
            config: robot.map(|r| header.robots[r as usize].config.clone()),
            rows: l.len(),
            accuracy,
            mean_d,
            mean_reward,
        }
    };
    let mut robots: Vec<u32> = t.robot.clone();
    robots.sort_unstable();
    robots.dedup();
    let per_robot = robots
        .into_iter()
        .map(|r| {
            let l: Vec<f32> = logits
                .iter()
                .zip(&t.robot)
                .filter(|(_, &id)| id == r)
                .map(|(&l, _)| l)
                .collect();
            of(&l, Some(r))
        })
        .collect();
    (of(logits, None), per_robot)
}

/// Mean logits of `t`'s rows over `draws` feature draws.
fn mean_logits(
    disc: &Discriminator,
    f: &Featurizer,
    t: &Transitions,
    draws: usize,
    rng: &mut rand_pcg::Pcg32,
) -> Result<Vec<f32>> {
    let enc = f.encode(&t.s, &t.a, &t.c)?;
    let k = if enc.is_stochastic() { draws } else { 1 };
    let mut sum = vec![0.0f32; t.len()];
    for _ in 0..k {
        for (s, l) in sum.iter_mut().zip(disc.logits(&enc.draw(rng))?) {
            *s += l / k as f32;
        }
    }
    Ok(sum)
}

/// Trains the discriminator and scores both sides' held-out rows.
pub fn separate(args: &SeparateArgs) -> Result<Separation> {
    let load = |p: &PathBuf| {
        load_data(p, args.robot, args.obs).with_context(|| format!("reading {}", p.display()))
    };
    let (te, he) = load(&args.expert)?;
    let (to, ho) = load(&args.other)?;
    let expert = side(te, he, &args.expert_robots, "--expert")?;
    let other = side(to, ho, &args.other_robots, "--other")?;
    let featurizer = match &args.repr {
        Some(dir) => Featurizer::Latent {
            model: Box::new(load_repr(dir, args.robot, args.obs)?),
            sample: args.latent == LatentInput::Sample,
            parts: args.encode,
        },
        None => Featurizer::Raw {
            obs_dim: expert.train.obs_dim,
            act_dim: expert.train.act_dim,
        },
    };
    let (od, ad) = featurizer.input_dims();
    for (what, s) in [("--expert", &expert), ("--other", &other)] {
        if (s.train.obs_dim, s.train.act_dim) != (od, ad) {
            bail!(
                "{what} has {} observation and {} action numbers; the features take {od} and {ad}",
                s.train.obs_dim,
                s.train.act_dim
            );
        }
    }
    let cfg = disc_config(&args.disc_sets)?;
    let mut rng = rand_pcg::Pcg32::seed_from_u64(args.seed);
    let mut disc = Discriminator::new(cfg, featurizer.dim(), 0, &mut rng, &Device::Cpu)?;
    let enc_e = featurizer.encode(&expert.train.s, &expert.train.a, &expert.train.c)?;
    let enc_o = featurizer.encode(&other.train.s, &other.train.a, &other.train.c)?;
    let (mut xe, mut xo) = (enc_e.draw(&mut rng), enc_o.draw(&mut rng));
    for _ in 0..args.iterations {
        if featurizer.is_stochastic() {
            (xe, xo) = (enc_e.draw(&mut rng), enc_o.draw(&mut rng));
        }
        disc.train(
            &DiscBatchSource {
                expert: &xe,
                expert_domains: None,
                agent: &xo,
                agent_domain: 0,
                negatives: None,
            },
            &mut rng,
        )?;
    }
    let le = mean_logits(&disc, &featurizer, &expert.test, 8, &mut rng)?;
    let lo = mean_logits(&disc, &featurizer, &other.test, 8, &mut rng)?;
    let (e, _) = scores(&le, &expert.test, &expert.header, true);
    let (o, other_robots) = scores(&lo, &other.test, &other.header, false);
    let mut scored_rows = None;
    let (scored, scored_robots) = match &args.score {
        Some(p) => {
            let (t, h) = load(p)?;
            let keep = &args.score_robots;
            check_robots(keep, &h, "--score")?;
            let t = t.select(|i| keep.is_empty() || keep.contains(&t.robot[i]));
            if t.is_empty() {
                bail!("--score: no rows of robots {keep:?} in {}", p.display());
            }
            let l = mean_logits(&disc, &featurizer, &t, 8, &mut rng)?;
            let (whole, per) = scores(&l, &t, &h, true);
            scored_rows = Some(t);
            (Some(whole), per)
        }
        None => (None, Vec::new()),
    };
    let mut kept = Vec::new();
    if let Featurizer::Latent { model, .. } = &featurizer {
        let sets = [("expert", Some(&expert.test)), ("other", Some(&other.test))];
        for (what, t) in sets.into_iter().chain([("score", scored_rows.as_ref())]) {
            if let Some(t) = t {
                kept.push(state_kept(model, t, what, args.seed, &mut rng)?);
            }
        }
    }
    Ok(Separation {
        features: if args.repr.is_some() { "codes" } else { "raw" }.into(),
        latent: args.repr.as_ref().map(|_| {
            let latent = match args.latent {
                LatentInput::Sample => "sample",
                LatentInput::Mean => "mean",
            };
            let parts = format!("{:?}", args.encode).to_ascii_lowercase();
            format!("{latent}, encoded {parts}")
        }),
        accuracy: (e.accuracy + o.accuracy) / 2.0,
        expert: e,
        other: o,
        other_robots,
        scored,
        scored_robots,
        state_kept: kept,
        steps: disc.state.adam_step,
    })
}

/// `irgail separate`: prints the result as one JSON object.
pub fn run(args: &SeparateArgs) -> Result<()> {
    println!("{}", serde_json::to_string_pretty(&separate(args)?)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Worked by hand: logits 2, −1, 0 → D = 0.8808, 0.2689, 0.5; rewards softplus = 2.1269,
    /// 0.3133, 0.6931; as the expert side one of three is above ½ (0 is not).
    #[test]
    fn scores_are_the_held_out_rows_accuracy_mean_d_and_reward() {
        let (acc, d, r) = score(&[2.0, -1.0, 0.0], true);
        assert!((acc - 1.0 / 3.0).abs() < 1e-12);
        assert!((d - (0.880797 + 0.268941 + 0.5) / 3.0).abs() < 1e-5, "{d}");
        assert!(
            (r - (2.126928 + 0.313262 + std::f64::consts::LN_2) / 3.0).abs() < 1e-5,
            "{r}"
        );
        let (acc, _, _) = score(&[2.0, -1.0, 0.0], false);
        assert!((acc - 1.0 / 3.0).abs() < 1e-12);
    }

    /// Rows of 8 episodes × 50 steps of an inverted-pendulum-shaped dataset whose states are
    /// N(`shift`, 1) in every component (actions N(0, 1)), written to `dir/name`.
    fn synthetic(dir: &std::path::Path, name: &str, shift: f64, seed: u64) -> PathBuf {
        use irgail_core::dataset::{save, RobotSource, FORMAT_VERSION};
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_pcg::Pcg32::seed_from_u64(seed);
        let mut g = || -> f64 { StandardNormal.sample(&mut rng) };
        let mut t = Transitions::new(4, 1, 2);
        for e in 0..8u32 {
            for k in 0..50 {
                let s: Vec<f64> = (0..4).map(|_| shift + g()).collect();
                t.push(&s, &[g()], &s, &[1.0, 1.0], 1.0, false, k == 49, e, 0);
            }
        }
        let h = DatasetHeader {
            version: FORMAT_VERSION,
            family: "inverted_pendulum".into(),
            obs_mode: "angle".into(),
            config_names: vec!["pole_length".into(), "gear".into()],
            robots: vec![RobotSource {
                config: vec![1.0, 1.0],
                policy_kind: "random".into(),
                policy: None,
                seed,
            }],
            purpose: "test".into(),
            code_version: "test".into(),
        };
        let path = dir.join(name);
        save(&path, &t, &h).unwrap();
        path
    }

    /// States one standard deviation apart in each of four components (means a Mahalanobis
    /// distance 2 apart) are told apart on held-out episodes at about the Bayes accuracy
    /// Φ(2 / 2) = 0.841 (up to the held-out noise: 100 rows a side, s.e. 0.026 each); two
    /// draws of one distribution are not (½); a robot id not in the data is refused.
    #[test]
    fn separates_shifted_rows_and_not_two_draws_of_the_same() {
        let dir = std::env::temp_dir().join(format!("irgail-separate-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let a = synthetic(&dir, "a.safetensors", 0.0, 1);
        let b = synthetic(&dir, "b.safetensors", 0.0, 2);
        let far = synthetic(&dir, "far.safetensors", 1.0, 3);
        let args = |other: &PathBuf| SeparateArgs {
            robot: Family::InvertedPendulum,
            obs: ObsMode::Angle,
            expert: a.clone(),
            other: other.clone(),
            expert_robots: vec![],
            other_robots: vec![],
            repr: None,
            latent: LatentInput::Sample,
            encode: EncodedParts::Both,
            disc_sets: vec![],
            iterations: 60,
            score: None,
            score_robots: vec![],
            seed: 0,
        };
        let apart = separate(&args(&far)).unwrap();
        assert!((apart.accuracy - 0.841).abs() < 0.08, "{apart:?}");
        assert_eq!((apart.expert.rows, apart.other.rows), (100, 100));
        assert!(apart.expert.mean_reward > apart.other.mean_reward);
        let same = separate(&args(&b)).unwrap();
        assert!((same.accuracy - 0.5).abs() < 0.15, "{same:?}");
        let mut bad = args(&b);
        bad.other_robots = vec![3];
        let e = separate(&bad).unwrap_err().to_string();
        assert!(
            e.contains("robot id 3") && e.contains("robots 0 to 0"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
