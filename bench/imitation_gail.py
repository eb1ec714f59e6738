"""The `imitation` library's GAIL throughput on a Gymnasium v5 env, for a side-by-side comparison
with `irgail imitate --method gail` (see bench/gail_throughput.sh).

Matched settings (irgail's defaults): the generator is SB3 PPO with CleanRL's settings
(separate 64-64 tanh actor and critic, 2048 transitions per round, minibatch 64, 10 epochs,
lr 3e-4, gamma 0.99, GAE lambda 0.95, clip 0.2, ent 0, vf 0.5, max-grad 0.5, observation
normalisation); the discriminator is `BasicRewardNet` on (s, a) with hidden 100-100 and a
RunningNorm input layer, trained 10 times per round on 64 demonstration + 64 generator samples
(`n_disc_updates_per_round=10`, `demo_batch_size=64`), Adam 3e-4. The demonstrations are read from
irgail's demos.safetensors with `safetensors.numpy` (no irgail code).

Only `gail.train(total_timesteps=steps)` is timed. Prints one JSON line.
"""
import argparse
import json
import time


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--env", default="Hopper-v5")
    p.add_argument("--demos", required=True, help="irgail demos.safetensors")
    p.add_argument("--n-envs", type=int, default=1)
    p.add_argument("--steps", type=int, default=10240)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--vec", choices=["dummy", "subproc"], default="dummy")
    args = p.parse_args()
    if 2048 % args.n_envs:
        p.error("--n-envs must divide 2048")

    import numpy as np
    import torch
    import imitation
    import stable_baselines3
    import gymnasium as gym
    from safetensors.numpy import load_file
    from imitation.algorithms.adversarial.gail import GAIL
    from imitation.data import types
    from imitation.rewards.reward_nets import BasicRewardNet
    from imitation.util.networks import RunningNorm
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    torch.set_num_threads(args.threads)
    d = load_file(args.demos)
    done = (d["terminated"] | d["truncated"]).astype(bool)
    demos = types.Transitions(
        obs=d["s"].astype(np.float32),
        acts=d["a"].astype(np.float32),
        infos=np.array([{}] * len(done)),
        next_obs=d["s_next"].astype(np.float32),
        dones=done,
    )
    vec_cls = DummyVecEnv if args.vec == "dummy" else SubprocVecEnv
    venv = make_vec_env(args.env, n_envs=args.n_envs, seed=args.seed, vec_env_cls=vec_cls)
    learner_env = VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=10.0)
    learner = PPO(
        "MlpPolicy",
        learner_env,
        learning_rate=3e-4,
        n_steps=2048 // args.n_envs,
        batch_size=64,
        n_epochs=10,
        gamma=0.99,
        gae_lambda=0.95,
        clip_range=0.2,
        ent_coef=0.0,
        vf_coef=0.5,
        max_grad_norm=0.5,
        seed=args.seed,
        device="cpu",
        verbose=0,
    )
    reward_net = BasicRewardNet(
        venv.observation_space,
        venv.action_space,
        hid_sizes=(100, 100),
        normalize_input_layer=RunningNorm,
    )
    gail = GAIL(
        demonstrations=demos,
        demo_batch_size=64,
        gen_replay_buffer_capacity=2048,
        n_disc_updates_per_round=10,
        venv=learner_env,
        gen_algo=learner,
        reward_net=reward_net,
        disc_opt_kwargs={"lr": 3e-4},
        allow_variable_horizon=True,
    )
    t = time.perf_counter()
    gail.train(total_timesteps=args.steps)
    seconds = time.perf_counter() - t
    steps = int(learner.num_timesteps)
    print(json.dumps({
        "impl": "imitation",
        "env": args.env,
        "n_envs": args.n_envs,
        "vec": args.vec,
        "threads": args.threads,
        "steps": steps,
        "seconds": round(seconds, 3),
        "steps_per_second": steps / seconds,
        "versions": {
            "imitation": imitation.__version__,
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "gymnasium": gym.__version__,
        },
    }))


if __name__ == "__main__":
    main()
