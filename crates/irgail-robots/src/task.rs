//! Gymnasium v5's observation, reward and termination for each family, from the post-step state.
use crate::mjcf::Derived;
use irgail_core::RewardTerm;

/// What a task reads from the simulation after the frame-skip loop.
pub(crate) struct PostStep<'a> {
    pub qpos: &'a [f64],
    pub qvel: &'a [f64],
    /// `qpos[0]` before the step (forward-velocity rewards).
    pub x_before: f64,
    /// Environment time step (`timestep · frame_skip`).
    pub dt: f64,
    /// The action as given (control costs use the unclipped action, as Gymnasium does).
    pub action: &'a [f64],
    /// InvertedDoublePendulum's tip site position as left by `mj_step` (stale, as Gymnasium reads it).
    pub tip: [f64; 3],
}

/// Reward, its terms and the termination flag of one step.
pub(crate) struct Outcome {
    pub reward: f64,
    pub terms: Vec<RewardTerm>,
    pub terminated: bool,
}

fn term(name: &'static str, value: f64) -> RewardTerm {
    RewardTerm { name, value }
}

/// Σa² computed as Gymnasium does with float32 actions under NumPy 2: squares and sum in
/// float32, times the weight as float32. This matters only for last-bit reward parity (≈1e-10).
fn ctrl_cost(weight: f64, action: &[f64]) -> f64 {
    let sum: f32 = action.iter().map(|&a| (a as f32) * (a as f32)).sum();
    (weight as f32 * sum) as f64
}

fn forward_and_ctrl(p: &PostStep, ctrl_weight: f64) -> (f64, f64) {
    let vx = (p.qpos[0] - p.x_before) / p.dt;
    (vx, ctrl_cost(ctrl_weight, p.action))
}

fn locomotion(p: &PostStep, ctrl_weight: f64, healthy: Option<bool>) -> Outcome {
    let (forward, ctrl) = forward_and_ctrl(p, ctrl_weight);
    match healthy {
        None => Outcome {
            reward: forward - ctrl,
            terms: vec![term("reward_forward", forward), term("reward_ctrl", -ctrl)],
            terminated: false,
        },
        Some(h) => {
            let survive = if h { 1.0 } else { 0.0 };
            Outcome {
                reward: (forward + survive) - ctrl,
                terms: vec![
                    term("reward_forward", forward),
                    term("reward_ctrl", -ctrl),
                    term("reward_survive", survive),
                ],
                terminated: !h,
            }
        }
    }
}

/// Reward and termination (v5 rules; thresholds scaled per [`Derived`]).
pub(crate) fn outcome(derived: &Derived, p: &PostStep) -> Outcome {
    match *derived {
        Derived::InvertedPendulum => {
            let finite = p.qpos.iter().chain(p.qvel).all(|x| x.is_finite());
            let terminated = !finite || p.qpos[1].abs() > 0.2;
            let r = if terminated { 0.0 } else { 1.0 };
            Outcome {
                reward: r,
                terms: vec![term("reward_survive", r)],
                terminated,
            }
        }
        Derived::InvertedDoublePendulum { height_scale: k } => {
            let (x, y) = (p.tip[0], p.tip[2]);
            let terminated = y <= k;
            let (xs, dy) = (x / k, (y - 2.0 * k) / k);
            let dist = 0.01 * xs * xs + dy * dy;
            let (v1, v2) = (p.qvel[1], p.qvel[2]);
            let vel = 1e-3 * v1 * v1 + 5e-3 * v2 * v2;
            let alive = if terminated { 0.0 } else { 10.0 };
            Outcome {
                reward: alive - dist - vel,
                terms: vec![
                    term("reward_survive", alive),
                    term("distance_penalty", -dist),
                    term("velocity_penalty", -vel),
                ],
                terminated,
            }
        }
        Derived::Hopper { z_min } => {
            let (z, angle) = (p.qpos[1], p.qpos[2]);
            let state_ok = p.qpos[2..]
                .iter()
                .chain(p.qvel)
                .all(|&s| -100.0 < s && s < 100.0);
            let healthy = state_ok && z_min < z && z < f64::INFINITY && -0.2 < angle && angle < 0.2;
            locomotion(p, 1e-3, Some(healthy))
        }
        Derived::Walker2d { z_min, z_max } => {
            let (z, angle) = (p.qpos[1], p.qpos[2]);
            let healthy = z_min < z && z < z_max && -1.0 < angle && angle < 1.0;
            locomotion(p, 1e-3, Some(healthy))
        }
        Derived::Swimmer => locomotion(p, 1e-4, None),
        Derived::HalfCheetah { .. } => locomotion(p, 0.1, None),
    }
}

fn clip10(x: f64) -> f64 {
    x.clamp(-10.0, 10.0)
}

/// Gymnasium v5's default observation ("angle" mode), appended to `out`.
/// `qfrc0` is InvertedDoublePendulum's `qfrc_constraint[0]` as left by `mj_step`.
pub(crate) fn angle_obs(
    derived: &Derived,
    qpos: &[f64],
    qvel: &[f64],
    qfrc0: f64,
    out: &mut Vec<f64>,
) {
    match derived {
        Derived::InvertedPendulum => {
            out.extend_from_slice(qpos);
            out.extend_from_slice(qvel);
        }
        Derived::InvertedDoublePendulum { .. } => {
            out.push(qpos[0]);
            out.extend(qpos[1..].iter().map(|q| q.sin()));
            out.extend(qpos[1..].iter().map(|q| q.cos()));
            out.extend(qvel.iter().copied().map(clip10));
            out.push(clip10(qfrc0));
        }
        Derived::Hopper { .. } | Derived::Walker2d { .. } => {
            out.extend_from_slice(&qpos[1..]);
            out.extend(qvel.iter().copied().map(clip10));
        }
        Derived::Swimmer => {
            out.extend_from_slice(&qpos[2..]);
            out.extend_from_slice(qvel);
        }
        Derived::HalfCheetah { .. } => {
            out.extend_from_slice(&qpos[1..]);
            out.extend_from_slice(qvel);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn post<'a>(
        qpos: &'a [f64],
        qvel: &'a [f64],
        action: &'a [f64],
        tip: [f64; 3],
    ) -> PostStep<'a> {
        PostStep {
            qpos,
            qvel,
            x_before: 0.0,
            dt: 0.008,
            action,
            tip,
        }
    }

    #[test]
    fn hopper_reward_by_hand() {
        // x moved 0.004 in dt 0.008 → vx 0.5; healthy → +1; ctrl 1e-3·(0.25+1+0) = 1.25e-3.
        let (qpos, qvel) = ([0.004, 1.2, 0.1, 0.0, 0.0, 0.0], [0.0; 6]);
        let o = outcome(
            &Derived::Hopper { z_min: 0.7 },
            &post(&qpos, &qvel, &[0.5, -1.0, 0.0], [0.0; 3]),
        );
        assert!(
            (o.reward - (0.5 + 1.0 - 1.25e-3)).abs() < 1e-9,
            "{}",
            o.reward
        );
        assert!(!o.terminated);
        // Pitch 0.25 is outside (−0.2, 0.2): terminated, no survive bonus.
        let qpos = [0.004, 1.2, 0.25, 0.0, 0.0, 0.0];
        let o = outcome(
            &Derived::Hopper { z_min: 0.7 },
            &post(&qpos, &qvel, &[0.0; 3], [0.0; 3]),
        );
        assert!(o.terminated && (o.reward - 0.5).abs() < 1e-12);
        // A scaled threshold: z 1.0 is unhealthy for z_min 1.05.
        let qpos = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        assert!(
            outcome(
                &Derived::Hopper { z_min: 1.05 },
                &post(&qpos, &qvel, &[0.0; 3], [0.0; 3])
            )
            .terminated
        );
    }

    #[test]
    fn double_pendulum_penalties_scale_with_height() {
        // Default: tip at (0.1, 0, 1.1): dist = 0.01·0.01 + 0.81; v = 1e-3·4 + 5e-3·1.
        let (qpos, qvel) = ([0.0; 3], [0.0, 2.0, 1.0]);
        let o = outcome(
            &Derived::InvertedDoublePendulum { height_scale: 1.0 },
            &post(&qpos, &qvel, &[0.0], [0.1, 0.0, 1.1]),
        );
        assert!(
            (o.reward - (10.0 - 0.8101 - 0.009)).abs() < 1e-12,
            "{}",
            o.reward
        );
        // Twice as tall, tip twice as high: the same distance penalty; termination at 2.0.
        let o = outcome(
            &Derived::InvertedDoublePendulum { height_scale: 2.0 },
            &post(&qpos, &qvel, &[0.0], [0.2, 0.0, 2.2]),
        );
        assert!(
            (o.reward - (10.0 - 0.8101 - 0.009)).abs() < 1e-12,
            "{}",
            o.reward
        );
        let o = outcome(
            &Derived::InvertedDoublePendulum { height_scale: 2.0 },
            &post(&qpos, &qvel, &[0.0], [0.0, 0.0, 2.0]),
        );
        assert!(o.terminated && o.terms[0].value == 0.0);
    }
}
