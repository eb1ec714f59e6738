"""Summarises bench/results/ppo_returns.csv as a Markdown table (mean ± std over seeds), next to
CleanRL's published v4 figures at 1M steps (shared/reference/mujoco_envs.md §10.2). Variants:
default (CleanRL's preset), envs8 (the same with 8 envs x 256 steps), h200 (the same with
training episodes truncated at 200 steps), tuned (rl-zoo's)."""
import csv
import statistics
import sys

CLEANRL = {
    "inverted_pendulum": "963.09 ± 22.20",
    "inverted_double_pendulum": "— (8M: 5626 ± 289)",
    "swimmer": "— (8M: 124.88 ± 22.24)",
    "hopper": "2382.86 ± 271.74",
    "walker2d": "2287.95 ± 571.78",
    "half_cheetah": "1442.64 ± 46.03",
}
ORDER = list(CLEANRL)

path = sys.argv[1] if len(sys.argv) > 1 else "bench/results/ppo_returns.csv"
steps = sys.argv[2] if len(sys.argv) > 2 else "1000000"
rows = [r for r in csv.DictReader(open(path)) if r["steps"] == steps]
print("| robot | preset | seeds | training return (last 20 episodes) | deterministic eval | CleanRL v4, 1M |")
print("|---|---|---|---|---|---|")
for robot in ORDER:
    for kind in ("default", "envs8", "h200", "tuned"):
        # "tuned" rows carry the robot's own name as their preset.
        rs = [r for r in rows if r["robot"] == robot and (r["preset"] if r["preset"] in ("default", "envs8", "h200") else "tuned") == kind]
        if not rs:
            continue
        tr = [float(r["train_return"]) for r in rs]
        ev = [float(r["eval_return_mean"]) for r in rs]
        sd = lambda x: statistics.pstdev(x) if len(x) > 1 else 0.0
        seeds = ",".join(r["seed"] for r in rs)
        ref = CLEANRL[robot] if kind != "tuned" else ""
        print(f"| {robot} | {kind} | {seeds} | {statistics.mean(tr):.1f} ± {sd(tr):.1f} | {statistics.mean(ev):.1f} ± {sd(ev):.1f} | {ref} |")
