"""Stable-Baselines3 PPO throughput on a Gymnasium v5 env, for a side-by-side comparison with
`irgail train-expert` (see bench/ppo_throughput.sh).

Settings are CleanRL's ppo_continuous_action defaults, which are irgail's `default` preset:
separate 64-64 tanh actor and critic (SB3's MlpPolicy default, orthogonal init), a rollout of
2048 transitions (n_steps = 2048 // n_envs), minibatches of 64, 10 epochs, Adam lr 3e-4 (eps 1e-5,
SB3's PPO default) annealed linearly to 0, gamma 0.99, GAE lambda 0.95, clip 0.2 for the policy and
(CleanRL's clip_vloss) the value function, no entropy bonus, vf_coef 0.5, gradient norm 0.5,
normalised advantages, observation and reward normalisation clipped to ±10.

Only `model.learn(total_timesteps=steps)` is timed (imports and construction are not). Prints one
JSON line.
"""
import argparse
import json
import platform
import time


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--env", default="Hopper-v5")
    p.add_argument("--n-envs", type=int, default=1)
    p.add_argument("--steps", type=int, default=50000)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--vec", choices=["dummy", "subproc"], default="dummy")
    args = p.parse_args()
    if 2048 % args.n_envs:
        p.error("--n-envs must divide 2048")

    import gymnasium as gym
    import mujoco
    import numpy as np
    import stable_baselines3
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    torch.set_num_threads(args.threads)
    vec_cls = DummyVecEnv if args.vec == "dummy" else SubprocVecEnv
    venv = make_vec_env(args.env, n_envs=args.n_envs, seed=args.seed, vec_env_cls=vec_cls)
    venv = VecNormalize(venv, norm_obs=True, norm_reward=True, clip_obs=10.0, clip_reward=10.0,
                        gamma=0.99)
    model = PPO(
        "MlpPolicy",
        venv,
        learning_rate=lambda f: 3e-4 * f,
        n_steps=2048 // args.n_envs,
        batch_size=64,
        n_epochs=10,
        gamma=0.99,
        gae_lambda=0.95,
        clip_range=0.2,
        clip_range_vf=0.2,
        normalize_advantage=True,
        ent_coef=0.0,
        vf_coef=0.5,
        max_grad_norm=0.5,
        seed=args.seed,
        device="cpu",
        verbose=0,
    )

    t = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    seconds = time.perf_counter() - t
    venv.close()

    # learn() always finishes the rollout it is in, so the steps done are a multiple of 2048.
    steps = int(model.num_timesteps)
    print(json.dumps({
        "impl": "sb3",
        "env": args.env,
        "n_envs": args.n_envs,
        "vec": args.vec,
        "threads": args.threads,
        "steps": steps,
        "seconds": round(seconds, 3),
        "steps_per_second": round(steps / seconds, 1),
        "versions": {
            "python": platform.python_version(),
            "stable_baselines3": stable_baselines3.__version__,
            "gymnasium": gym.__version__,
            "mujoco": mujoco.__version__,
            "numpy": np.__version__,
            "torch": torch.__version__,
        },
    }), flush=True)


if __name__ == "__main__":
    main()
