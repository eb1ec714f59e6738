"""A PyTorch implementation of irgail's representation training step, with the same network
sizes, batch and update schedule, for a side-by-side speed comparison (bench/repr_throughput.sh).

Per step (as crates/irgail-learn/src/repr/train.rs): a stratified batch of 24 transitions per
robot; Gaussian encoders Φ_s(s, c), Φ_a(a, c) (64-128-32 ReLU), decoders Γ_s (128-128-128),
Γ_a (64-128-32), linear latent dynamics, KL terms, DV-MINE surrogates of I(z_s; c) and I(z_a; c)
with gradient reaching the encoders, one Adam step (3e-4); then 4 MINE steps: a fresh batch,
encoders frozen, T_s and T_a (64-128-32 ELU) each one Adam step (1e-3) maximising the bound.
Latents 12 and 8 (irgail's defaults). Data: irgail's repr.safetensors read with safetensors.numpy.

Only the training loop is timed (after 5 warm-up steps). Prints one JSON line.
"""
import argparse
import json
import time


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--data", required=True, help="irgail repr.safetensors")
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()

    import numpy as np
    import torch
    from torch import nn
    from safetensors.numpy import load_file

    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    d = load_file(args.data)
    std = lambda x: (x - x.mean(0)) / np.maximum(x.std(0), 1e-3)
    s, a, s2, c = (torch.tensor(std(d[k]).astype(np.float32)) for k in ("s", "a", "s_next", "c"))
    robots = d["robot"]
    by_robot = [np.flatnonzero(robots == r) for r in np.unique(robots)]
    od, ad, cd = s.shape[1], a.shape[1], c.shape[1]
    zs, za, per = 12, 8, 24

    def mlp(i, hidden, o, act):
        layers, n = [], i
        for h in hidden:
            layers += [nn.Linear(n, h), act()]
            n = h
        layers.append(nn.Linear(n, o))
        return nn.Sequential(*layers)

    enc_s = mlp(od + cd, [64, 128, 32], 2 * zs, nn.ReLU)
    enc_a = mlp(ad + cd, [64, 128, 32], 2 * za, nn.ReLU)
    dec_s = mlp(zs + cd, [128, 128, 128], od, nn.ReLU)
    dec_a = mlp(za + cd, [64, 128, 32], ad, nn.ReLU)
    dyn = nn.Linear(zs + za, zs)
    t_s = mlp(zs + cd, [64, 128, 32], 1, nn.ELU)
    t_a = mlp(za + cd, [64, 128, 32], 1, nn.ELU)
    params = [q for m in (enc_s, enc_a, dec_s, dec_a, dyn) for q in m.parameters()]
    opt = torch.optim.Adam(params, lr=3e-4)
    opt_ts = torch.optim.Adam(t_s.parameters(), lr=1e-3)
    opt_ta = torch.optim.Adam(t_a.parameters(), lr=1e-3)
    ma = {"s": None, "a": None}

    def batch():
        rows = np.concatenate([rng.choice(ix, per) for ix in by_robot])
        return s[rows], a[rows], s2[rows], c[rows]

    def gauss(enc, x, cc, z):
        out = enc(torch.cat([x, cc], 1))
        mean, logvar = out[:, :z], out[:, z:].clamp(-10, 10)
        return mean, logvar, mean + torch.exp(0.5 * logvar) * torch.randn_like(mean)

    def mine(t, key, z, cc, update):
        # Joint rows (z_i, c_i) and marginal rows (z_i, c_perm(i)) through T as one batch, as
        # irgail does.
        b = z.shape[0]
        perm = torch.randperm(b)
        scores = t(torch.cat([torch.cat([z, cc], 1), torch.cat([z, cc[perm]], 1)], 0)).squeeze(1)
        joint, marg = scores[:b], scores[b:]
        e = marg.exp().mean()
        m = e.item() if ma[key] is None else 0.99 * ma[key] + 0.01 * e.item()
        if update or ma[key] is None:
            ma[key] = m
        return joint.mean() - e / m

    sq = lambda x, y: 0.5 * ((x - y) ** 2).sum(1).mean()
    kl = lambda m, lv: (0.5 * (m ** 2 + lv.exp() - 1 - lv).sum(1)).mean()

    def step():
        bs, ba, bs2, bc = batch()
        ms, lvs, z_s = gauss(enc_s, bs, bc, zs)
        ma_, lva, z_a = gauss(enc_a, ba, bc, za)
        ms2, lvs2, z_s2 = gauss(enc_s, bs2, bc, zs)
        loss = (sq(dec_s(torch.cat([z_s, bc], 1)), bs) + sq(dec_s(torch.cat([z_s2, bc], 1)), bs2)
                + sq(dec_a(torch.cat([z_a, bc], 1)), ba)
                + 10.0 * (mine(t_s, "s", z_s, bc, False) + mine(t_a, "a", z_a, bc, False))
                + 5.0 * sq(dyn(torch.cat([z_s, z_a], 1)), z_s2)
                + 0.1 * (kl(ms, lvs) + kl(ma_, lva))
                + 1e-3 * 0.5 * (dyn.weight ** 2).sum())
        opt.zero_grad()
        loss.backward()
        opt.step()
        for _ in range(4):
            bs, ba, _, bc = batch()
            with torch.no_grad():
                z_s = gauss(enc_s, bs, bc, zs)[2]
                z_a = gauss(enc_a, ba, bc, za)[2]
            opt_ts.zero_grad()
            (-mine(t_s, "s", z_s, bc, True)).backward()
            opt_ts.step()
            opt_ta.zero_grad()
            (-mine(t_a, "a", z_a, bc, True)).backward()
            opt_ta.step()

    for _ in range(5):
        step()
    t0 = time.perf_counter()
    for _ in range(args.steps):
        step()
    seconds = time.perf_counter() - t0
    print(json.dumps({
        "impl": "pytorch", "threads": args.threads, "steps": args.steps, "seconds": round(seconds, 3),
        "steps_per_second": args.steps / seconds, "robots": len(by_robot), "batch": per * len(by_robot),
        "torch": torch.__version__,
    }))


if __name__ == "__main__":
    main()
