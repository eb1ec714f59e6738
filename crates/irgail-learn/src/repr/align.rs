//! Per-robot alignment of the codes after training (`ReprConfig::align_robots`; a labelled
//! deviation, not in the paper).
//!
//! The trained encoders leave small c-dependent offsets in the posterior means (a probe reads
//! c from μ_s with R² 0.2–0.7 where it reads almost nothing from the samples). The alignment
//! removes each robot's first and second moments: for every robot with random-policy rows,
//! shift_d = the mean of μ_d over those rows and scale_d = the standard deviation of the code's
//! samples there, √(Var(μ_d) + E[σ_d²]); from then on the code of a row of that robot is
//! N((μ − shift)/scale, (σ/scale)²). It is the per-domain normalisation of domain adaptation
//! (AdaBN, Li et al. 2016) on a behaviour that is the same for every robot (the random
//! policy), so what it takes out is the robot, not what the robot does. The map is affine and
//! invertible given c, so it loses nothing the decoders use: reconstruction and latent dynamics
//! are measured before it. A robot without random-policy rows has no alignment, and encoding
//! its rows is an error naming its configuration.
use super::data::gather;
use super::model::ReprModel;
use crate::{LearnError, Result};
use irgail_core::dataset::Transitions;
use serde::{Deserialize, Serialize};

/// Two configurations (standardised, as the networks read them) closer than this in every
/// factor are the same robot.
const SAME_ROBOT: f32 = 1e-4;

/// One robot's moments of the trained codes on its random-policy rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotMoments {
    /// The robot's configuration, standardised as the networks read it (the key).
    pub c: Vec<f32>,
    /// The rows the moments are measured on.
    pub rows: usize,
    /// Mean of μ_s per dimension.
    pub state_shift: Vec<f32>,
    /// √(Var(μ_s) + E[σ_s²]) per dimension.
    pub state_scale: Vec<f32>,
    /// The same of the action code.
    pub action_shift: Vec<f32>,
    /// The same of the action code.
    pub action_scale: Vec<f32>,
}

/// The alignment: the moments of every robot it knows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotAlignment {
    /// One entry per robot, in the order they were measured.
    pub robots: Vec<RobotMoments>,
}

/// Shift and scale of codes given as rows of `dim` means and standard deviations: the mean of
/// each dimension's means, and the standard deviation of its samples √(Var(μ) + E[σ²])
/// (population variance; floored at 1e-6).
pub fn moments(mean: &[f32], sd: &[f32], dim: usize) -> (Vec<f32>, Vec<f32>) {
    super::active::posterior_columns(mean, sd, dim)
        .into_iter()
        .map(|(mu, var, noise)| (mu as f32, ((var + noise).sqrt() as f32).max(1e-6)))
        .unzip()
}

impl RobotMoments {
    /// The same shifts with scales of 1 (`align_scale = false`).
    pub fn shift_only(mut self) -> Self {
        self.state_scale.iter_mut().for_each(|s| *s = 1.0);
        self.action_scale.iter_mut().for_each(|s| *s = 1.0);
        self
    }
}

impl RobotAlignment {
    /// The alignment of `model`'s codes (as the encoders give them) to every robot of
    /// `sources`: each source a dataset and the rows of it to measure on (random-policy rows),
    /// grouped by the dataset's robot id; a configuration measured twice keeps its first
    /// measurement. Shift only with `cfg.align_scale = false`, onto the robots' average
    /// moments with `cfg.align_keep_pooled` ([`RobotAlignment::keep_pooled`]).
    pub fn fit(model: &ReprModel, sources: &[(&Transitions, Vec<usize>)]) -> Result<Self> {
        let mut al = RobotAlignment { robots: Vec::new() };
        for (t, rows) in sources {
            let mut by: std::collections::BTreeMap<u32, Vec<usize>> = Default::default();
            for &i in rows {
                by.entry(t.robot[i]).or_default().push(i);
            }
            for rows in by.values() {
                let m = model.robot_moments(
                    &gather(&t.s, t.obs_dim, rows),
                    &gather(&t.a, t.act_dim, rows),
                    &gather(&t.c, t.cfg_dim, rows),
                )?;
                al.insert(if model.cfg.align_scale {
                    m
                } else {
                    m.shift_only()
                });
            }
        }
        if al.robots.is_empty() {
            return Err(LearnError::config(
                "align_robots",
                true,
                "random-policy rows to align the codes with (the data has none)",
            ));
        }
        Ok(if model.cfg.align_keep_pooled {
            al.keep_pooled()
        } else {
            al
        })
    }

    /// The entry of the robot with standardised configuration `c`.
    pub fn find(&self, c: &[f32]) -> Option<&RobotMoments> {
        self.robots.iter().find(|r| {
            r.c.len() == c.len() && r.c.iter().zip(c).all(|(x, y)| (x - y).abs() < SAME_ROBOT)
        })
    }

    /// Adds a robot's moments unless a robot with its configuration is there already (the first
    /// measurement wins); returns whether it was added.
    pub fn insert(&mut self, m: RobotMoments) -> bool {
        if self.find(&m.c).is_some() {
            return false;
        }
        self.robots.push(m);
        true
    }

    /// The alignment onto the robots' average moments instead of mean 0 and spread 1: each
    /// entry's map (μ − shift)/scale followed by the same map for every robot, x·s̄ + m̄, with m̄
    /// and s̄ the means over the entries of the shifts and scales, so that a robot whose
    /// moments are the average ones keeps its codes as they are. Stored as one affine map per
    /// robot again: scale' = scale/s̄, shift' = shift − m̄·scale'. A probe that standardises its
    /// features reads the same from either (the second map is the same for every robot).
    pub fn keep_pooled(mut self) -> Self {
        let n = self.robots.len().max(1) as f32;
        let mean_of = |f: &dyn Fn(&RobotMoments) -> &Vec<f32>| -> Vec<f32> {
            let d = self.robots.first().map_or(0, |r| f(r).len());
            (0..d)
                .map(|k| self.robots.iter().map(|r| f(r)[k]).sum::<f32>() / n)
                .collect()
        };
        let (ms, ss) = (mean_of(&|r| &r.state_shift), mean_of(&|r| &r.state_scale));
        let (ma, sa) = (mean_of(&|r| &r.action_shift), mean_of(&|r| &r.action_scale));
        let remap = |shift: &mut [f32], scale: &mut [f32], m: &[f32], s: &[f32]| {
            for k in 0..shift.len() {
                scale[k] /= s[k];
                shift[k] -= m[k] * scale[k];
            }
        };
        for r in &mut self.robots {
            remap(&mut r.state_shift, &mut r.state_scale, &ms, &ss);
            remap(&mut r.action_shift, &mut r.action_scale, &ma, &sa);
        }
        self
    }

    /// Aligns rows of posteriors in place: `mean` and `sd` rows of `z` numbers of the state
    /// (`state`) or action code, `c` the rows' standardised configurations (`cd` each) and
    /// `raw_c` a function giving a row's raw configuration for the error message.
    pub fn apply(
        &self,
        mean: &mut [f32],
        sd: &mut [f32],
        c: &[f32],
        (z, cd): (usize, usize),
        state: bool,
        raw_c: impl Fn(usize) -> Vec<f32>,
    ) -> Result<()> {
        let mut last: Option<(usize, &RobotMoments)> = None;
        for (i, (m, s)) in mean.chunks_mut(z).zip(sd.chunks_mut(z)).enumerate() {
            let ci = &c[i * cd..(i + 1) * cd];
            // Rows come in runs of one robot: look the robot up again only when c changes.
            let r = match last {
                Some((j, r)) if c[j * cd..(j + 1) * cd] == *ci => r,
                _ => self.find(ci).ok_or_else(|| {
                    LearnError::config(
                        "configuration",
                        format!("{:?}", raw_c(i)),
                        format!(
                            "a robot the representation's alignment knows (repr.align_robots: \
                             one of its {} robots with random-policy rows; an experiment adds \
                             the targets' with data.target_rollouts=true)",
                            self.robots.len()
                        ),
                    )
                })?,
            };
            last = Some((i, r));
            let (shift, scale) = if state {
                (&r.state_shift, &r.state_scale)
            } else {
                (&r.action_shift, &r.action_scale)
            };
            for d in 0..z {
                m[d] = (m[d] - shift[d]) / scale[d];
                s[d] /= scale[d];
            }
        }
        Ok(())
    }

    /// That every entry fits codes of `z` (state, action) dimensions and configurations of
    /// `cd` factors.
    pub fn check(&self, z: (usize, usize), cd: usize) -> std::result::Result<(), String> {
        for (i, r) in self.robots.iter().enumerate() {
            let lens = [
                r.state_shift.len(),
                r.state_scale.len(),
                r.action_shift.len(),
                r.action_scale.len(),
                r.c.len(),
            ];
            if lens != [z.0, z.0, z.1, z.1, cd] {
                return Err(format!(
                    "alignment entry {i}: moments of {:?} numbers for codes of {} and {} \
                     dimensions and {cd} configuration factors",
                    lens, z.0, z.1
                ));
            }
            if r.state_scale
                .iter()
                .chain(&r.action_scale)
                .any(|&s| s.is_nan() || s <= 0.0)
            {
                return Err(format!("alignment entry {i}: a scale that is not positive"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Means (1, 3) and standard deviations (0, 0) → shift 2, scale √(Var μ + E σ²) = √1 = 1;
    /// means (0, 0), standard deviations (3, 4) → shift 0, scale √((9 + 16)/2) = √12.5.
    #[test]
    fn moments_by_hand() {
        let (shift, scale) = moments(&[1.0, 0.0, 3.0, 0.0], &[0.0, 3.0, 0.0, 4.0], 2);
        assert_eq!(shift, vec![2.0, 0.0]);
        assert!((scale[0] - 1.0).abs() < 1e-6, "{scale:?}");
        assert!((scale[1] - 12.5f32.sqrt()).abs() < 1e-5, "{scale:?}");
    }

    fn robot(c: f32, shift: f32, scale: f32) -> RobotMoments {
        RobotMoments {
            c: vec![c],
            rows: 1,
            state_shift: vec![shift],
            state_scale: vec![scale],
            action_shift: vec![-shift],
            action_scale: vec![1.0],
        }
    }

    /// Each row is shifted and scaled by its own robot's moments: robot c = 0 (shift 1,
    /// scale 2) maps mean 3, sd 1 to 1, 0.5; robot c = 1 (shift −1, scale 1) maps mean 3 to 4.
    /// A row of a robot it does not know is an error that names its configuration.
    #[test]
    fn rows_are_aligned_with_their_own_robots_moments() {
        let mut al = RobotAlignment { robots: vec![] };
        assert!(al.insert(robot(0.0, 1.0, 2.0)));
        assert!(al.insert(robot(1.0, -1.0, 1.0)));
        assert!(
            !al.insert(robot(1.0 + 1e-6, 5.0, 5.0)),
            "the same robot twice"
        );
        let (mut m, mut s) = (vec![3.0, 3.0, 3.0], vec![1.0, 1.0, 1.0]);
        al.apply(&mut m, &mut s, &[0.0, 1.0, 0.0], (1, 1), true, |_| vec![])
            .unwrap();
        assert_eq!(m, vec![1.0, 4.0, 1.0]);
        assert_eq!(s, vec![0.5, 1.0, 0.5]);
        let (mut m, mut s) = (vec![3.0], vec![1.0]);
        al.apply(&mut m, &mut s, &[0.0], (1, 1), false, |_| vec![])
            .unwrap();
        assert_eq!(
            m,
            vec![4.0],
            "the action code has its own shift (−1, scale 1)"
        );
        let e = al
            .apply(&mut [0.0], &mut [1.0], &[0.5], (1, 1), true, |_| vec![7.5])
            .unwrap_err()
            .to_string();
        assert!(e.contains("[7.5]") && e.contains("2 robots"), "{e}");
        assert!(al.check((1, 1), 1).is_ok());
        assert!(al.check((2, 1), 1).is_err());
        // Onto the average moments: robots (shift 1, scale 2) and (−1, 1) average (0, 1.5);
        // robot 0's mean 3 → (3 − 1)/2·1.5 + 0 = 1.5, robot 1's → (3 + 1)/1·1.5 = 6; sd 1 →
        // 0.75 and 1.5.
        let pooled = al.clone().keep_pooled();
        let (mut m, mut s) = (vec![3.0, 3.0], vec![1.0, 1.0]);
        pooled
            .apply(&mut m, &mut s, &[0.0, 1.0], (1, 1), true, |_| vec![])
            .unwrap();
        assert!(
            (m[0] - 1.5).abs() < 1e-6 && (m[1] - 6.0).abs() < 1e-6,
            "{m:?}"
        );
        assert!(
            (s[0] - 0.75).abs() < 1e-6 && (s[1] - 1.5).abs() < 1e-6,
            "{s:?}"
        );
        // Shift only: the same shifts, scales 1.
        let s = robot(0.0, 1.0, 2.0).shift_only();
        assert_eq!(
            (s.state_shift, s.state_scale, s.action_shift, s.action_scale),
            (vec![1.0], vec![1.0], vec![-1.0], vec![1.0])
        );
    }

    /// The model's alignment fitted on three robots' rows (an untrained model, whose means move
    /// with c): afterwards each robot's codes have mean 0 and sample spread
    /// √(Var(μ) + E[σ²]) = 1 in every dimension, measured from the posteriors the model now
    /// gives; another robot's rows are an error; the alignment survives the checkpoint.
    #[test]
    fn each_robots_codes_are_centred_and_scaled_and_the_alignment_is_saved() {
        use crate::repr::{ReprConfig, ReprModel, ReprTrainer};
        use candle_core::Device;
        let t = crate::repr::train::tests::robots(3);
        let mut tr = ReprTrainer::new(ReprConfig::default(), &t, 1, &Device::Cpu).unwrap();
        let rows_of =
            |r: u32| -> Vec<usize> { (0..t.robot.len()).filter(|&i| t.robot[i] == r).collect() };
        // Robot 2's rows listed twice: a configuration measured twice keeps one entry.
        let all: Vec<usize> = (0..t.robot.len()).collect();
        let al = RobotAlignment::fit(&tr.model, &[(&t, all), (&t, rows_of(2))]).unwrap();
        assert_eq!(al.robots.len(), 3);
        assert_eq!(
            al.robots.iter().map(|r| r.rows).collect::<Vec<_>>(),
            (0..3).map(|r| rows_of(r).len()).collect::<Vec<_>>()
        );
        let before = tr.model.state_posteriors(&t.s[..2], &t.c[..1]).unwrap();
        tr.model.align = Some(al);
        assert_ne!(
            tr.model.state_posteriors(&t.s[..2], &t.c[..1]).unwrap(),
            before
        );
        for r in 0..3 {
            let rows = rows_of(r);
            let c = gather(&t.c, 1, &rows);
            for (state, z) in [(true, 12), (false, 8)] {
                let (m, sd) = if state {
                    tr.model
                        .state_posteriors(&gather(&t.s, 2, &rows), &c)
                        .unwrap()
                } else {
                    tr.model
                        .action_posteriors(&gather(&t.a, 1, &rows), &c)
                        .unwrap()
                };
                let cols = crate::repr::active::posterior_columns(&m, &sd, z);
                for (d, &(mean, var, noise)) in cols.iter().enumerate() {
                    assert!(
                        mean.abs() < 1e-4,
                        "robot {r} state {state} dim {d}: mean {mean}"
                    );
                    let spread = (var + noise).sqrt();
                    assert!(
                        (spread - 1.0).abs() < 1e-4,
                        "robot {r} dim {d}: spread {spread}"
                    );
                }
            }
        }
        let e = tr
            .model
            .state_posteriors(&[0.0, 0.0], &[5.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("[5.0]") && e.contains("3 robots"), "{e}");

        let tensors: std::collections::HashMap<_, _> = tr.tensors().unwrap().into_iter().collect();
        let frozen = ReprModel::from_checkpoint(&tensors, &tr.state_json(), &Device::Cpu).unwrap();
        assert_eq!(frozen.align, tr.model.align);
        assert_eq!(
            frozen.action_posteriors(&t.a[..3], &t.c[..3]).unwrap(),
            tr.model.action_posteriors(&t.a[..3], &t.c[..3]).unwrap()
        );
        let mut state = tr.state_json();
        state["align"]["robots"][0]["state_scale"][0] = serde_json::json!(0.0);
        let e = ReprModel::from_checkpoint(&tensors, &state, &Device::Cpu)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("not positive"), "{e}");
    }
}
