//! What an experiment's `--protocol` and `--set` choose, beyond the budget: where the
//! representation's random robots come from, the representation's and the discriminator's
//! settings, PPO overrides; and the targets named with `--targets`.
//!
//! `--set` takes `data.FIELD=V` ([`DataSettings`]), `repr.FIELD=V` (`irgail train-repr --set`;
//! `repr.tries=K` is [`ReprTrySettings`]),
//! `disc.FIELD=V` (`irgail imitate --disc`), `imitate.FIELD=V` ([`ImitateSettings`]),
//! `expert.FIELD=V` ([`ExpertSettings`]), `plan.FIELD=V` (the budget's numbers, `budget::Plan`),
//! and
//! `FIELD=V` or `ppo.FIELD=V` (PPO, experts and learners alike). They apply after the
//! protocol's own, so they override it.
use crate::imitate::LatentInput;
use anyhow::{bail, Context, Result};
use irgail_learn::imitation::EncodedParts;
use irgail_robots::sampling::Ball;
use irgail_robots::{Family, RobotConfig};
use serde::{Deserialize, Serialize};

/// A named set of method settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Protocol {
    /// The paper's: random robots in B only, c z-scored with B's statistics, MINE on every row
    /// (random and expert rollouts) measuring posterior samples, reward −log(1 − D).
    Paper,
    /// Ours: the paper's, with random robots also drawn from the whole configuration space,
    /// random-policy rollouts of the target robots too, and MINE on random-policy rows only
    /// (docs/results.md, "Extrapolation: the A/B of issue 12", arm `targets`: the only arm
    /// above GAIL and TPIL in all four pooled cells of IDP and Hopper; without the targets'
    /// rollouts it is arm `ours2`, this protocol before 2026-12-15), and 40 discriminator steps
    /// per iteration where the discriminator reads the codes (IR-GAIL and its ablations; GAIL
    /// and TPIL keep the authors' 10: docs/results.md, "The discriminator's strength decides
    /// the failed seeds"; 10 for every method before 2026-12-17), and 8 reward samples for
    /// those (since 2026-12-20). On IDPend and Hopper also the codes shifted per robot and
    /// pruned at a signal-to-noise ratio of 0.1 (`ours_aligned`; since 2026-12-21): it meets
    /// the invariance goal there. On IDPend every PPO run (experts, references, learners) cuts
    /// its training episodes at 200 steps (`ours_ppo`; since 2026-12-22), and its state
    /// reconstruction weight is 10 (`ours_recon`; 5 from 318e1f36, both 2026-12-25). The 40
    /// steps hold on IDPend too (its 10 steps lost the table's extrapolation: docs/results.md,
    /// "Draw 2 chooses, draw 3 tests"; 20 did not pass on draws 12–16, and at weight 10 passed
    /// on draws 0, 18 and 19 but failed its confirmation on draw 20). Elsewhere not
    /// the pruning of the codes' dead dimensions (`repr.prune_snr`): it makes the means
    /// invariant, but IR-GAIL imitated a little worse with it in all six cells measured at 0.01
    /// (docs/results.md, "Pruning the codes' dead dimensions"; the default at a3d58d0 only).
    Ours,
}

impl std::fmt::Display for Protocol {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Protocol::Paper => "paper",
            Protocol::Ours => "ours",
        })
    }
}

impl Protocol {
    /// The protocol's settings for `family` as `--set` lines (applied before the user's).
    pub fn sets(self, family: Family) -> Vec<String> {
        let paper = [
            "data.random_region=ball",
            "data.target_rollouts=false",
            "repr.c_scaling=batch",
            "repr.mine_rows=all",
            "repr.mine_input=sample",
            "disc.reward=gail",
        ];
        let ours = [
            "data.random_region=ball_and_space",
            "data.target_rollouts=true",
            "repr.c_scaling=batch",
            "repr.mine_rows=random",
            "repr.mine_input=sample",
            "disc.reward=gail",
            "imitate.latent_disc_updates=40",
            "imitate.latent_reward_samples=8",
        ];
        match self {
            Protocol::Paper => paper.map(String::from).to_vec(),
            Protocol::Ours => ours
                .iter()
                .chain(ours_aligned(family))
                .chain(ours_recon(family))
                .chain(ours_ppo(family))
                .map(|l| l.to_string())
                .collect(),
        }
    }
}

/// The per-robot alignment of the codes in `ours`, for the families where it was measured to
/// meet issue 12's invariance goal (R²(c | μ_s), R²(c | μ_a) ≤ 0.2 on every representation,
/// reconstruction no worse) with IR-GAIL above GAIL and TPIL in every cell: each robot's codes
/// shifted by their mean on its random-policy rows, dimensions with a posterior
/// signal-to-noise ratio under 0.1 pruned, the decoders and F refitted for 2000 steps
/// (docs/results.md, "All six IDPend and Hopper representations under 0.2"). Not on Swimmer
/// (K), where the shift leaves R²(c | μ_s) at 0.36–0.50 and slows the interpolation gaits
/// (337 → 298 over six seeds), nor on families never measured with it.
fn ours_aligned(family: Family) -> &'static [&'static str] {
    match family {
        Family::InvertedDoublePendulum | Family::Hopper => &[
            "repr.align_robots=true",
            "repr.align_scale=false",
            "repr.prune_snr=0.1",
            "repr.prune_refit_steps=2000",
        ],
        _ => &[],
    }
}

/// The state reconstruction weight of `ours` per family. On IDPend 10 (`repr.lambda_recon=10`,
/// since 57c1f440; 5 from 318e1f36; both 2026-12-25): at weight 1 one posterior sample of z_s
/// keeps only 0.41–0.66 of the balanced poles' angles (held-out probe R², `irgail separate`);
/// with 5 IR-GAIL's interpolation rose on all four AVX-512 held-out draws in an exact A/B, and 10
/// against 5 passed a second one on draws 12–16 (docs/results.md, "Five times the state
/// reconstruction weight on IDPend" and "Ten times the state reconstruction weight").
fn ours_recon(family: Family) -> &'static [&'static str] {
    match family {
        Family::InvertedDoublePendulum => &["repr.lambda_recon=10"],
        _ => &[],
    }
}

/// PPO settings of `ours` per family, for experts, references and learners alike. On IDPend
/// training episodes end after 200 steps (`train_horizon`, bootstrapped; evaluation keeps
/// 1000): its policies fall from the harder reset states, which a balancing run otherwise
/// meets about twice per 2048-step rollout; with the horizon the experts at c = 1 last in 96 %
/// of episodes against 61 % (six seeds), and IR-GAIL's returns rose in both modes over the
/// table's targets and held-out draw 1 (docs/results.md, "Training episodes cut at 200 steps").
fn ours_ppo(family: Family) -> &'static [&'static str] {
    match family {
        Family::InvertedDoublePendulum => &["ppo.train_horizon=200"],
        _ => &[],
    }
}

/// Where the representation data's random-policy robots come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RandomRegion {
    /// `random_robots` robots in B (the paper).
    Ball,
    /// Those, and `space_robots` more drawn uniformly from the whole configuration space: a
    /// labelled deviation from the paper. They need no expert and no reward, and they put
    /// extrapolation targets' c inside the range the encoders are trained on.
    BallAndSpace,
}

/// The `data.*` settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataSettings {
    /// Where the random-policy robots come from.
    pub random_region: RandomRegion,
    /// Robots drawn from the whole space with `ball_and_space`.
    pub space_robots: usize,
    /// Random-policy rollouts of every target robot too (`random_steps` each): the encoders
    /// then see the targets' c in training. A deviation from the paper; the learner interacts
    /// with its target anyway, and no reward is used. Missing in older experiments: false.
    #[serde(default)]
    pub target_rollouts: bool,
}

impl Default for DataSettings {
    fn default() -> Self {
        Self {
            random_region: RandomRegion::Ball,
            space_robots: 16,
            target_rollouts: false,
        }
    }
}

impl DataSettings {
    /// Robots from the whole space to collect.
    pub fn space_robot_count(&self) -> usize {
        match self.random_region {
            RandomRegion::Ball => 0,
            RandomRegion::BallAndSpace => self.space_robots,
        }
    }
}

/// The `imitate.*` settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImitateSettings {
    /// What IR-GAIL's discriminator sees of the encoders: posterior samples or means.
    pub latent: LatentInput,
    /// Which of s and a the discriminator sees encoded (`both`, the paper's; `state`, `action`:
    /// diagnostics). Missing in experiments from before it: `both`.
    #[serde(default)]
    pub encode: EncodedParts,
    /// IR-GAIL's discriminator with TPIL's domain head and negatives (`irgail imitate
    /// --confuse-domains`; a deviation from the paper). Missing in older experiments: false.
    #[serde(default)]
    pub confuse_domains: bool,
    /// Seeds per imitation run, the one whose discriminator ends most confused kept
    /// (`crate::imitation_tries`; every method alike, chosen without the target's reward).
    /// 1: one seed, as the paper. Missing in older experiments: 1.
    #[serde(default = "one")]
    pub tries: usize,
    /// Discriminator steps per iteration for the variants that read the representation's codes
    /// (IR-GAIL and its ablations), given before the `disc.` lines (so `--set disc.updates=N`
    /// still sets every method's); 0: `disc.updates` for them too. On Swimmer (K) 3 / 10 / 20 /
    /// 40 / 80 steps gave IR-GAIL 0.22 / 0.67 / 0.84 / 1.01 / 0.83 at interpolation over six
    /// seeds, while 40 left GAIL level and TPIL lower than the authors' 10; on IDPend 40 is
    /// level with 10. Missing in older experiments: 0.
    #[serde(default)]
    pub latent_disc_updates: usize,
    /// Posterior samples that each learner transition's reward averages over for the variants
    /// that read the codes (`disc.reward_samples`, given before the `disc.` lines like
    /// `latent_disc_updates`); 0: the `disc.` setting (1 unless set). On Swimmer (K) 8 samples
    /// removed IR-GAIL's slow interpolation gaits over twelve seeds (lowest return 323.6
    /// against 255.0) and left extrapolation level (docs/results.md). Missing in older
    /// experiments: 0.
    #[serde(default)]
    pub latent_reward_samples: usize,
}

fn one() -> usize {
    1
}

impl Default for ImitateSettings {
    fn default() -> Self {
        Self {
            latent: LatentInput::Sample,
            encode: EncodedParts::Both,
            confuse_domains: false,
            tries: 1,
            latent_disc_updates: 0,
            latent_reward_samples: 0,
        }
    }
}

/// The `expert.*` settings (`tries`: experts and per-target reference experts alike;
/// `seed_offset`: the experts only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpertSettings {
    /// PPO seeds per expert; the one with the best deterministic return on its own robot is
    /// kept (`crate::best_of`). 1: one seed, as the paper.
    pub tries: usize,
    /// Added to the demonstrating experts' PPO seeds (100 + i + offset), so that one host can
    /// sample other sets of experts and demonstrations on the same robots; the per-target
    /// reference experts keep theirs (300 + k), so scores stay comparable across offsets.
    /// Missing in older experiments: 0.
    #[serde(default)]
    pub seed_offset: u64,
}

/// The largest `expert.seed_offset`: the seeds stay far from overflowing with
/// `expert.tries`' steps of 1000.
pub const MAX_EXPERT_SEED_OFFSET: u64 = 1_000_000_000;

impl Default for ExpertSettings {
    fn default() -> Self {
        Self {
            tries: 1,
            seed_offset: 0,
        }
    }
}

impl ExpertSettings {
    /// The PPO seed of demonstrating expert `i`.
    pub fn expert_seed(&self, i: usize) -> u64 {
        100 + i as u64 + self.seed_offset
    }
}

/// `--set FIELD=n` of a several-seed stage: 1 to [`crate::tries::MAX_TRIES`] tries.
fn check_tries(field: &str, n: usize, what: &str) -> Result<()> {
    let max = crate::tries::MAX_TRIES;
    if !(1..=max).contains(&n) {
        bail!("--set {field}={n}: must be 1 to {max} ({what})");
    }
    Ok(())
}

/// How each representation is chosen, beyond its own settings (`--set repr.tries=K`; the other
/// `repr.` lines configure the trainer).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReprTrySettings {
    /// Seeds per representation; the one whose mean codes carry the least c on the held-out
    /// rows is kept (`crate::repr_tries`). 1: one seed, as the paper.
    pub tries: usize,
}

impl Default for ReprTrySettings {
    fn default() -> Self {
        Self { tries: 1 }
    }
}

/// The settings of one experiment, split by what they configure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// The protocol they start from.
    pub protocol: Protocol,
    /// Data collection.
    pub data: DataSettings,
    /// `irgail train-repr --set` lines (of every representation; the ablations add theirs).
    pub repr: Vec<String>,
    /// `irgail imitate --disc` lines.
    pub disc: Vec<String>,
    /// PPO overrides of experts and learners.
    pub ppo: Vec<String>,
    /// The imitation runs' own settings (missing in experiments from before them: defaults).
    #[serde(default)]
    pub imitate: ImitateSettings,
    /// How experts are trained (missing in experiments from before it: one try).
    #[serde(default)]
    pub expert: ExpertSettings,
    /// How representations are chosen (missing in experiments from before it: one try).
    #[serde(default)]
    pub repr_choice: ReprTrySettings,
    /// `plan.FIELD=V` lines: the budget's numbers overridden (`budget::Plan`'s fields; checked
    /// against the plan by `experiment::setup`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plan: Vec<String>,
}

impl Settings {
    /// The protocol's settings, then `sets` (each `[data.|repr.|disc.|ppo.]FIELD=VALUE`).
    pub fn new(protocol: Protocol, family: Family, sets: &[String]) -> Result<Self> {
        let (mut data, mut repr, mut disc, mut ppo) = (vec![], vec![], vec![], vec![]);
        let (mut imitate, mut expert, mut plan) = (vec![], vec![], vec![]);
        let mut repr_choice = vec![];
        for s in protocol.sets(family).iter().chain(sets) {
            let (key, value) = s.split_once('=').with_context(|| {
                format!("--set {s}: expected [data.|repr.|disc.|ppo.]field=value")
            })?;
            let line = |field: &str| format!("{field}={value}");
            match key.split_once('.') {
                Some(("data", f)) => data.push(line(f)),
                Some(("repr", "tries")) => repr_choice.push(line("tries")),
                Some(("repr", f)) => repr.push(line(f)),
                Some(("disc", f)) => disc.push(line(f)),
                Some(("ppo", f)) => ppo.push(line(f)),
                Some(("imitate", f)) => imitate.push(line(f)),
                Some(("expert", f)) => expert.push(line(f)),
                Some(("plan", f)) => plan.push(line(f)),
                Some((prefix, _)) => bail!(
                    "--set {s}: unknown prefix '{prefix}'; use data., repr., disc., imitate., expert., plan. or ppo. (or none for PPO)"
                ),
                None => ppo.push(s.clone()),
            }
        }
        let data = crate::overrides::apply(&DataSettings::default(), &data, "--set data.", "data")?;
        let imitate = crate::overrides::apply(
            &ImitateSettings::default(),
            &imitate,
            "--set imitate.",
            "imitation",
        )?;
        let expert = crate::overrides::apply(
            &ExpertSettings::default(),
            &expert,
            "--set expert.",
            "expert",
        )?;
        check_tries("expert.tries", expert.tries, "PPO seeds per expert")?;
        if expert.seed_offset > MAX_EXPERT_SEED_OFFSET {
            bail!(
                "--set expert.seed_offset={}: must be 0 to {MAX_EXPERT_SEED_OFFSET}",
                expert.seed_offset
            );
        }
        let repr_choice = crate::overrides::apply(
            &ReprTrySettings::default(),
            &repr_choice,
            "--set repr.",
            "representation choice",
        )?;
        check_tries("repr.tries", repr_choice.tries, "seeds per representation")?;
        check_tries("imitate.tries", imitate.tries, "imitation seeds per run")?;
        if imitate.latent_disc_updates > 1000 {
            bail!(
                "--set imitate.latent_disc_updates={}: must be 0 (the disc. setting) to 1000",
                imitate.latent_disc_updates
            );
        }
        let max = irgail_learn::imitation::MAX_REWARD_SAMPLES;
        if imitate.latent_reward_samples > max {
            bail!(
                "--set imitate.latent_reward_samples={}: must be 0 (the disc. setting) to {max}",
                imitate.latent_reward_samples
            );
        }
        // Check the representation and discriminator lines now, not an hour into the run.
        let repr_cfg = crate::train_repr::config(&repr).context("--set repr.")?;
        if repr_cfg.align_robots && !data.target_rollouts {
            bail!(
                "--set repr.align_robots=true aligns the codes to robots with random-policy rows, \
                 and the targets have none without data.target_rollouts=true"
            );
        }
        crate::imitate::disc_config(&disc).context("--set disc.")?;
        crate::train_expert::ppo_config(irgail_learn::ppo::PpoConfig::default(), None, &ppo)
            .context("--set (PPO)")?;
        Ok(Self {
            protocol,
            data,
            repr,
            disc,
            ppo,
            imitate,
            expert,
            repr_choice,
            plan,
        })
    }

    /// Whether `self` and `other` choose the same values, however their lines are written: the
    /// same data, imitation and expert settings, and the same representation, discriminator and
    /// PPO configurations once their lines are applied. So an experiment made before a default
    /// changed resumes with `--set` lines that restore its values (the protocol's name and the
    /// `plan.` lines are not compared: the plan's numbers are part of the setup).
    pub fn same_choice(&self, other: &Settings) -> bool {
        if self == other {
            return true;
        }
        let repr = |s: &Settings| crate::train_repr::config(&s.repr).ok();
        let disc = |s: &Settings| crate::imitate::disc_config(&s.disc).ok();
        let ppo = |s: &Settings| {
            crate::train_expert::ppo_config(irgail_learn::ppo::PpoConfig::default(), None, &s.ppo)
                .ok()
        };
        self.data == other.data
            && self.imitate == other.imitate
            && self.expert == other.expert
            && self.repr_choice == other.repr_choice
            && repr(self).is_some_and(|c| Some(c) == repr(other))
            && disc(self).is_some_and(|c| Some(c) == disc(other))
            && ppo(self).is_some_and(|c| Some(c) == ppo(other))
    }
}

/// Targets named on the command line: `int:k=v,k=v;ext:k=v,...` (factors not named stay at
/// 1.0, Gymnasium's robot), or `@FILE` with that text (newlines count as `;`).
pub fn parse_targets(
    family: Family,
    ball: &Ball,
    spec: &str,
) -> Result<(Vec<RobotConfig>, Vec<RobotConfig>)> {
    let text = match spec.strip_prefix('@') {
        Some(path) => std::fs::read_to_string(path)
            .with_context(|| format!("--targets @{path}: cannot read the file"))?,
        None => spec.to_string(),
    };
    let (mut int, mut ext) = (Vec::new(), Vec::new());
    for entry in text
        .split([';', '\n'])
        .map(str::trim)
        .filter(|e| !e.is_empty())
    {
        let (mode, config) = entry
            .split_once(':')
            .with_context(|| format!("--targets '{entry}': expected int:k=v,... or ext:k=v,..."))?;
        let config = RobotConfig::parse(family, config.trim())
            .with_context(|| format!("--targets '{entry}'"))?;
        let d = ball.distance(&config);
        match mode.trim() {
            "int" => {
                if !ball.contains(&config) {
                    bail!(
                        "--targets '{entry}': an interpolation target must lie in B, but it is {d:.3} from B's centre (radius {}; normalised units)",
                        ball.radius
                    );
                }
                int.push(config);
            }
            "ext" => {
                if ball.contains(&config) {
                    bail!(
                        "--targets '{entry}': an extrapolation target must lie outside B, but it is {d:.3} from B's centre (radius {}; normalised units)",
                        ball.radius
                    );
                }
                ext.push(config);
            }
            other => bail!("--targets '{entry}': unknown mode '{other}'; use int or ext"),
        }
    }
    if int.is_empty() && ext.is_empty() {
        bail!("--targets '{spec}': no target named");
    }
    Ok((int, ext))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_go_to_what_they_configure_after_the_protocol() {
        let s = Settings::new(
            Protocol::Paper,
            Family::InvertedPendulum,
            &[
                "data.random_region=ball_and_space".into(),
                "repr.steps=100".into(),
                "disc.reward=logit".into(),
                "env_threads=1".into(),
                "ppo.num_envs=2".into(),
                "imitate.latent=mean".into(),
                "imitate.encode=state".into(),
            ],
        )
        .unwrap();
        assert_eq!(s.imitate.latent, LatentInput::Mean);
        assert_eq!(s.imitate.encode, EncodedParts::State);
        let both = Settings::new(Protocol::Ours, Family::InvertedPendulum, &[]).unwrap();
        assert_eq!(both.imitate.encode, EncodedParts::Both);
        let old: ImitateSettings = serde_json::from_str(r#"{"latent": "sample"}"#).unwrap();
        assert_eq!(
            (
                old.tries,
                old.latent_disc_updates,
                old.latent_reward_samples
            ),
            (1, 0, 0)
        );
        assert_eq!(
            old,
            ImitateSettings::default(),
            "an experiment.json from before the settings"
        );
        assert!(s.plan.is_empty(), "the budget's numbers unless asked for");
        let n = Settings::new(
            Protocol::Ours,
            Family::InvertedPendulum,
            &["plan.imitation_steps=450000".into()],
        )
        .unwrap();
        assert_eq!(n.plan, vec!["imitation_steps=450000"]);
        assert_eq!(s.data.random_region, RandomRegion::BallAndSpace);
        assert!(!s.data.target_rollouts, "off unless asked for");
        let t = Settings::new(
            Protocol::Ours,
            Family::InvertedPendulum,
            &["data.target_rollouts=true".into()],
        )
        .unwrap();
        assert!(t.data.target_rollouts);
        let ours = Settings::new(Protocol::Ours, Family::InvertedPendulum, &[]).unwrap();
        assert!(
            ours.data.target_rollouts,
            "ours collects the targets' rollouts"
        );
        assert_eq!(ours.data.random_region, RandomRegion::BallAndSpace);
        assert!(ours.repr.contains(&"mine_rows=random".to_string()));
        assert!(
            !ours
                .repr
                .iter()
                .chain(&s.repr)
                .any(|l| l.starts_with("prune_snr")),
            "no pruning unless asked for"
        );
        let ours2 = Settings::new(
            Protocol::Ours,
            Family::InvertedPendulum,
            &["data.target_rollouts=false".into()],
        )
        .unwrap();
        assert!(!ours2.data.target_rollouts, "the user's --set wins");
        // The per-robot alignment needs the targets' random-policy rows.
        let aligned = ["repr.align_robots=true".to_string()];
        assert!(Settings::new(Protocol::Ours, Family::InvertedPendulum, &aligned).is_ok());
        let e = Settings::new(Protocol::Paper, Family::InvertedPendulum, &aligned).unwrap_err();
        assert!(e.to_string().contains("data.target_rollouts=true"), "{e}");
        assert_eq!(s.data.space_robot_count(), 16);
        assert_eq!(s.repr.last().unwrap(), "steps=100");
        assert!(s.repr.contains(&"mine_rows=all".to_string()));
        assert_eq!(s.disc, vec!["reward=gail", "reward=logit"]);
        // The codes' discriminator: 40 steps in `ours`, the disc. setting in `paper`.
        assert_eq!(s.imitate.latent_disc_updates, 0);
        let ours40 = Settings::new(Protocol::Ours, Family::InvertedPendulum, &[]).unwrap();
        assert_eq!(ours40.imitate.latent_disc_updates, 40);
        assert!(Settings::new(
            Protocol::Ours,
            Family::InvertedPendulum,
            &["imitate.latent_disc_updates=1001".into()]
        )
        .is_err());
        assert_eq!(s.ppo, vec!["env_threads=1", "num_envs=2"]);
        let paper = Settings::new(Protocol::Paper, Family::InvertedPendulum, &[]).unwrap();
        assert_eq!(paper.data.space_robot_count(), 0);
        assert!(
            !paper.data.target_rollouts,
            "the paper collects no target rollouts"
        );
        for bad in [
            "repr.no_such=1",
            "disc.reward=nope",
            "data.random_region=moon",
            "x.y=1",
            "junk",
        ] {
            assert!(
                Settings::new(Protocol::Ours, Family::InvertedPendulum, &[bad.into()]).is_err(),
                "{bad}"
            );
        }
        let err =
            Settings::new(Protocol::Ours, Family::InvertedPendulum, &["x.y=1".into()]).unwrap_err();
        assert!(err.to_string().contains("unknown prefix 'x'"), "{err}");
    }

    #[test]
    fn ours_gives_every_familys_codes_discriminator_forty_steps_and_the_user_can_override() {
        let steps = |family, sets: &[String]| {
            Settings::new(Protocol::Ours, family, sets)
                .unwrap()
                .imitate
                .latent_disc_updates
        };
        for family in Family::ALL {
            assert_eq!(steps(family, &[]), 40, "{family:?}");
        }
        let ten = ["imitate.latent_disc_updates=10".to_string()];
        assert_eq!(steps(Family::InvertedDoublePendulum, &ten), 10);
        let paper = Settings::new(Protocol::Paper, Family::InvertedDoublePendulum, &[]).unwrap();
        assert_eq!(paper.imitate.latent_disc_updates, 0, "the disc. setting");
    }

    #[test]
    fn ours_aligns_the_codes_on_idpend_and_hopper_only() {
        let repr = |protocol, family| Settings::new(protocol, family, &[]).unwrap().repr;
        let aligned = [
            "align_robots=true",
            "align_scale=false",
            "prune_snr=0.1",
            "prune_refit_steps=2000",
        ];
        for family in [Family::InvertedDoublePendulum, Family::Hopper] {
            let lines = repr(Protocol::Ours, family);
            assert!(
                aligned.iter().all(|l| lines.contains(&l.to_string())),
                "{family:?}: {lines:?}"
            );
            let cfg = crate::train_repr::config(&lines).unwrap();
            assert!(cfg.align_robots && !cfg.align_scale, "{family:?}");
            assert_eq!(
                (cfg.prune_snr, cfg.prune_refit_steps),
                (0.1, 2000),
                "{family:?}"
            );
        }
        for family in [
            Family::InvertedPendulum,
            Family::Swimmer,
            Family::Walker2d,
            Family::HalfCheetah,
        ] {
            let cfg = crate::train_repr::config(&repr(Protocol::Ours, family)).unwrap();
            assert!(!cfg.align_robots && cfg.prune_snr == 0.0, "{family:?}");
        }
        for family in [Family::InvertedDoublePendulum, Family::Hopper] {
            let cfg = crate::train_repr::config(&repr(Protocol::Paper, family)).unwrap();
            assert!(
                !cfg.align_robots && cfg.prune_snr == 0.0,
                "the paper's: {family:?}"
            );
        }
        // The user's --set still wins over the family's lines.
        let off = Settings::new(
            Protocol::Ours,
            Family::Hopper,
            &["repr.align_robots=false".into(), "repr.prune_snr=0".into()],
        )
        .unwrap();
        let cfg = crate::train_repr::config(&off.repr).unwrap();
        assert!(!cfg.align_robots && cfg.prune_snr == 0.0);
    }

    #[test]
    fn ours_weighs_the_state_reconstruction_ten_times_on_idpend_only() {
        let weight = |protocol, family, sets: &[String]| {
            let lines = Settings::new(protocol, family, sets).unwrap().repr;
            crate::train_repr::config(&lines).unwrap().lambda_recon
        };
        assert_eq!(
            weight(Protocol::Ours, Family::InvertedDoublePendulum, &[]),
            10.0
        );
        for family in [
            Family::InvertedPendulum,
            Family::Swimmer,
            Family::Hopper,
            Family::Walker2d,
            Family::HalfCheetah,
        ] {
            assert_eq!(weight(Protocol::Ours, family, &[]), 1.0, "{family:?}");
        }
        assert_eq!(
            weight(Protocol::Paper, Family::InvertedDoublePendulum, &[]),
            1.0
        );
        // The user's --set comes after the family's line.
        let back = ["repr.lambda_recon=1".to_string()];
        assert_eq!(
            weight(Protocol::Ours, Family::InvertedDoublePendulum, &back),
            1.0
        );
    }

    #[test]
    fn repr_tries_choose_the_representation_and_stay_out_of_the_trainers_lines() {
        let plain = Settings::new(Protocol::Ours, Family::InvertedDoublePendulum, &[]).unwrap();
        assert_eq!(plain.repr_choice.tries, 1);
        let s = Settings::new(
            Protocol::Ours,
            Family::InvertedDoublePendulum,
            &["repr.tries=3".into()],
        )
        .unwrap();
        assert_eq!(s.repr_choice.tries, 3);
        // The trainer's lines are the protocol's alone: `tries` is not a trainer setting.
        assert_eq!(s.repr, plain.repr);
        assert!(!s.same_choice(&plain) && !plain.same_choice(&s));
        for bad in ["repr.tries=0", "repr.tries=9"] {
            let e = Settings::new(Protocol::Ours, Family::InvertedPendulum, &[bad.into()])
                .unwrap_err()
                .to_string();
            assert!(e.contains("repr.tries") && e.contains("1 to 8"), "{e}");
        }
        // An experiment.json from before the setting reads as one try.
        let mut v = serde_json::to_value(&plain).unwrap();
        v.as_object_mut().unwrap().remove("repr_choice");
        let old: Settings = serde_json::from_value(v).unwrap();
        assert_eq!(old, plain);
    }

    #[test]
    fn expert_tries_default_to_one_and_are_bounded() {
        assert_eq!(
            Settings::new(Protocol::Ours, Family::InvertedPendulum, &[])
                .unwrap()
                .expert
                .tries,
            1
        );
        let s = Settings::new(
            Protocol::Ours,
            Family::InvertedPendulum,
            &["expert.tries=3".into()],
        )
        .unwrap();
        assert_eq!(s.expert.tries, 3);
        let s = Settings::new(
            Protocol::Ours,
            Family::InvertedPendulum,
            &["imitate.tries=2".into()],
        )
        .unwrap();
        assert_eq!(
            (
                s.imitate.tries,
                Settings::new(Protocol::Ours, Family::InvertedPendulum, &[])
                    .unwrap()
                    .imitate
                    .tries
            ),
            (2, 1)
        );
        for bad in ["imitate.tries=0", "imitate.tries=9"] {
            let e = Settings::new(Protocol::Ours, Family::InvertedPendulum, &[bad.into()])
                .unwrap_err()
                .to_string();
            assert!(e.contains("imitate.tries") && e.contains("1 to 8"), "{e}");
        }
        for bad in ["expert.tries=0", "expert.tries=9", "expert.seeds=2"] {
            let err =
                Settings::new(Protocol::Ours, Family::InvertedPendulum, &[bad.into()]).unwrap_err();
            let text = format!("{err:#}");
            assert!(
                text.contains(bad.split('=').next().unwrap().trim_start_matches("expert.")),
                "{bad}: {text}"
            );
        }
        // An experiment.json from before the setting reads as one try.
        let mut v = serde_json::to_value(
            Settings::new(Protocol::Ours, Family::InvertedPendulum, &[]).unwrap(),
        )
        .unwrap();
        v.as_object_mut().unwrap().remove("expert");
        let old: Settings = serde_json::from_value(v).unwrap();
        assert_eq!(old.expert.tries, 1);
    }

    #[test]
    fn named_targets_are_checked_against_the_space_and_b() {
        let f = Family::InvertedDoublePendulum;
        let ball = Ball::default_for(f);
        // B's centre is the cube's centre: (2, 2, 1).
        let (int, ext) = parse_targets(
            f,
            &ball,
            "int:pole1_length=2,pole2_length=2; ext:pole1_length=2.9,pole2_length=2.9,pole2_mass=1.45",
        )
        .unwrap();
        assert_eq!(int[0].values(), &[2.0, 2.0, 1.0]);
        assert_eq!(ext[0].values(), &[2.9, 2.9, 1.45]);
        let err = parse_targets(f, &ball, "int:pole1_length=2.9").unwrap_err();
        assert!(format!("{err:#}").contains("must lie in B"), "{err:#}");
        let err = parse_targets(f, &ball, "ext:pole1_length=2,pole2_length=2").unwrap_err();
        assert!(format!("{err:#}").contains("must lie outside B"), "{err:#}");
        let err = parse_targets(f, &ball, "ext:pole1_length=9").unwrap_err();
        assert!(format!("{err:#}").contains("pole1_length"), "{err:#}");
        assert!(parse_targets(f, &ball, "mid:pole1_length=2").is_err());
    }
}
