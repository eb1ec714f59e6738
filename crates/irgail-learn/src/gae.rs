//! Generalised advantage estimation (Schulman et al. 2016) with correct time-limit handling.
//!
//! Layout: every array is `[T, N]` row-major (time-major, `N` environments). Step t of env i
//! received reward `rewards[t][i]`; `values[t][i]` is V(s_t); `next_values[t][i]` is V of the
//! observation that followed step t *before any auto-reset* (for a truncated episode, the value
//! of the truncated state; it is ignored where the step terminated); `terminated[t][i]` means
//! s_{t+1} is terminal (no bootstrap); `ends[t][i]` means the episode ended at step t
//! (terminated or truncated), so advantages do not flow across it.
//!
//! δ_t = r_t + γ·(1 − terminated_t)·V(s'_t) − V(s_t);  A_t = δ_t + γλ·(1 − ends_t)·A_{t+1}.

/// The `[T, N]` arrays GAE reads (see the module docs).
#[derive(Debug, Clone, Copy)]
pub struct GaeInput<'a> {
    /// r_t.
    pub rewards: &'a [f32],
    /// V(s_t).
    pub values: &'a [f32],
    /// V of the observation after step t, before auto-reset.
    pub next_values: &'a [f32],
    /// Step t reached a terminal state.
    pub terminated: &'a [bool],
    /// The episode ended at step t.
    pub ends: &'a [bool],
    /// N, the number of environments (columns).
    pub num_envs: usize,
}

/// Advantages and returns (advantage + value) for a `[T, N]` rollout.
pub fn compute_gae(x: &GaeInput, gamma: f32, lambda: f32) -> (Vec<f32>, Vec<f32>) {
    let (len, n) = (x.rewards.len(), x.num_envs);
    assert!(n > 0 && len.is_multiple_of(n), "GAE arrays must be [T, N]");
    assert!([
        x.values.len(),
        x.next_values.len(),
        x.terminated.len(),
        x.ends.len()
    ]
    .iter()
    .all(|&l| l == len));
    let mut adv = vec![0.0f32; len];
    let mut next_adv = vec![0.0f32; n];
    for t in (0..len / n).rev() {
        for (i, carry_in) in next_adv.iter_mut().enumerate() {
            let k = t * n + i;
            let bootstrap = if x.terminated[k] {
                0.0
            } else {
                gamma * x.next_values[k]
            };
            let delta = x.rewards[k] + bootstrap - x.values[k];
            let carry = if x.ends[k] {
                0.0
            } else {
                gamma * lambda * *carry_in
            };
            adv[k] = delta + carry;
            *carry_in = adv[k];
        }
    }
    let returns = adv.iter().zip(x.values).map(|(a, v)| a + v).collect();
    (adv, returns)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One env, five steps, γ = 0.9, λ = 0.5. Steps 0–1 belong to an episode that is truncated at
    /// step 1 (bootstrap from V(truncated state) = 10); steps 2–3 to one that terminates at
    /// step 3; step 4 is cut by the end of the rollout (bootstrap from next value 4).
    ///
    /// values      = [1, 2, 3, 4, 5]; rewards = [1, 1, 1, 1, 1]
    /// next_values = [2, 10, 4, 99 (ignored), 4]
    /// δ4 = 1 + 0.9·4 − 5 = −0.4            A4 = −0.4
    /// δ3 = 1 + 0 − 4 = −3                  A3 = −3 (episode ends: no carry)
    /// δ2 = 1 + 0.9·4 − 3 = 1.6             A2 = 1.6 + 0.45·(−3) = 0.25
    /// δ1 = 1 + 0.9·10 − 2 = 8              A1 = 8 (truncated: no carry)
    /// δ0 = 1 + 0.9·2 − 1 = 1.8             A0 = 1.8 + 0.45·8 = 5.4
    #[test]
    fn hand_worked_truncation_and_termination() {
        let x = GaeInput {
            rewards: &[1.0; 5],
            values: &[1.0, 2.0, 3.0, 4.0, 5.0],
            next_values: &[2.0, 10.0, 4.0, 99.0, 4.0],
            terminated: &[false, false, false, true, false],
            ends: &[false, true, false, true, false],
            num_envs: 1,
        };
        let (adv, ret) = compute_gae(&x, 0.9, 0.5);
        let want = [5.4, 8.0, 0.25, -3.0, -0.4];
        for (a, w) in adv.iter().zip(want) {
            assert!((a - w).abs() < 1e-5, "{adv:?}");
        }
        assert!((ret[0] - 6.4).abs() < 1e-5 && (ret[3] - 1.0).abs() < 1e-5);
    }

    #[test]
    fn envs_are_independent_columns() {
        // Two envs, two steps: column 1 is column 0 with rewards doubled; no episode ends.
        let x = GaeInput {
            rewards: &[1.0, 2.0, 1.0, 2.0],
            values: &[0.0; 4],
            next_values: &[0.0; 4],
            terminated: &[false; 4],
            ends: &[false; 4],
            num_envs: 2,
        };
        let (adv, _) = compute_gae(&x, 1.0, 1.0);
        // A1 = r1 = 1 (resp. 2); A0 = r0 + A1 = 2 (resp. 4).
        assert_eq!(adv, vec![2.0, 4.0, 1.0, 2.0]);
    }
}
