"""ResidualSAC updates per second next to a bare SAC update of the same sizes, in one run.

    python benchmarks/bench_updates.py [--obs 23 --act 7 --hidden 256 --batch 256 --threads 1 2 --ibrl 256 1024 \
        --ensemble 10]

The bare update is the textbook SAC step (twin critics, tanh-Gaussian actor, automatic
temperature) written inline with the same layers and optimiser, so the difference is the cost
of ResidualSAC itself: the a_b + a_r critic input, clipping and the NaN checks. ``--ibrl``
also times IBRL's update (5 LayerNorm critics, TD3 actor) at those widths: IBRL's own 1024
and the 256 the CPU runs use. ``--ensemble N`` times ResidualSAC with the authors' critic ensemble
(N critics, the target's minimum over a random 2) against the 2-critic update, alternately.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import platform
import time
from pathlib import Path

import torch
import torch.nn.functional as F
from torch import nn

from uarrl.agent import ResidualSAC, SACConfig, mlp
from uarrl.baselines.ibrl import IBRL, IBRLConfig


def batch_of(obs_dim, act_dim, batch, device):
    g = torch.Generator().manual_seed(0)
    a_b = torch.rand(batch, act_dim, generator=g) * 2 - 1
    b = {"obs": torch.randn(batch, obs_dim, generator=g), "a_b": a_b,
         "a_c": (a_b + 0.1 * torch.randn(batch, act_dim, generator=g)).clamp(-1, 1),
         "reward": torch.rand(batch, generator=g), "next_obs": torch.randn(batch, obs_dim, generator=g),
         "next_a_b": torch.rand(batch, act_dim, generator=g) * 2 - 1, "terminated": torch.zeros(batch)}
    return {k: v.to(device) for k, v in b.items()}


class BareSAC:
    """Minimal SAC on (s, a): no residual, no base action, no checks."""

    def __init__(self, obs_dim, act_dim, hidden, device):
        self.actor = mlp(obs_dim, hidden, True, out_dim=2 * act_dim).to(device)
        self.q = nn.ModuleList(mlp(obs_dim + act_dim, hidden, True, out_dim=1) for _ in range(2)).to(device)
        self.q_targ = copy.deepcopy(self.q)
        self.log_alpha = torch.zeros((), device=device, requires_grad=True)
        self.opt_pi = torch.optim.Adam(self.actor.parameters(), lr=1e-4, fused=True)
        self.opt_q = torch.optim.Adam(self.q.parameters(), lr=1e-4, fused=True)
        self.opt_a = torch.optim.Adam([self.log_alpha], lr=1e-4, fused=True)
        self.target_entropy = -act_dim / 2

    def sample(self, obs):
        mean, log_std = self.actor(obs).chunk(2, -1)
        log_std = log_std.clamp(-5, 2)
        u = mean + log_std.exp() * torch.randn_like(mean)
        logp = (-0.5 * ((u - mean) / log_std.exp()) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
        return torch.tanh(u), logp - (2 * (math.log(2) - u - F.softplus(-2 * u))).sum(-1)

    def update(self, b):
        with torch.no_grad():
            a2, logp2 = self.sample(b["next_obs"])
            x2 = torch.cat([b["next_obs"], a2], -1)
            q2 = torch.min(self.q_targ[0](x2), self.q_targ[1](x2)).squeeze(-1) - self.log_alpha.exp() * logp2
            y = b["reward"] + 0.99 * (1 - b["terminated"]) * q2
        x = torch.cat([b["obs"], b["a_c"]], -1)
        loss_q = sum(((q(x).squeeze(-1) - y) ** 2).mean() for q in self.q)
        self.opt_q.zero_grad()
        loss_q.backward()
        self.opt_q.step()
        self.q.requires_grad_(False)
        a, logp = self.sample(b["obs"])
        xa = torch.cat([b["obs"], a], -1)
        loss_pi = (self.log_alpha.exp().detach() * logp - torch.min(self.q[0](xa), self.q[1](xa)).squeeze(-1)).mean()
        self.opt_pi.zero_grad()
        loss_pi.backward()
        self.opt_pi.step()
        self.q.requires_grad_(True)
        loss_a = -(self.log_alpha * (logp.detach() + self.target_entropy)).mean()
        self.opt_a.zero_grad()
        loss_a.backward()
        self.opt_a.step()
        with torch.no_grad():
            for pt, p in zip(self.q_targ.parameters(), self.q.parameters()):
                pt.lerp_(p, 0.005)


def rate(update, seconds):
    for _ in range(20):  # warm-up
        update()
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        update()
        n += 1
    if torch.cuda.is_available():
        torch.cuda.synchronize()
    return n / (time.perf_counter() - start)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--obs", type=int, default=23)
    p.add_argument("--act", type=int, default=7)
    p.add_argument("--hidden", type=int, default=256)
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--ibrl", type=int, nargs="*", default=[256, 1024], help="IBRL widths to time")
    p.add_argument("--ensemble", type=int, nargs="*", default=[10], help="critic-ensemble sizes to time")
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--device", default="auto")
    p.add_argument("--out", type=Path, default=Path("results/benchmarks/updates.json"))
    args = p.parse_args()

    rows = []
    for threads in args.threads:
        torch.set_num_threads(threads)
        torch.manual_seed(0)
        agent = ResidualSAC(args.obs, args.act, SACConfig(hidden_sizes=(args.hidden,) * 2,
                                                          batch_size=args.batch, device=args.device))
        b = batch_of(args.obs, args.act, args.batch, agent.device)
        bare = BareSAC(args.obs, args.act, (args.hidden,) * 2, agent.device)
        # interleave to share whatever else the machine is doing between the two
        residual = [rate(lambda: agent.update(b), args.seconds / 2) for _ in range(2)]
        baseline = [rate(lambda: bare.update(b), args.seconds / 2) for _ in range(2)]
        rows.append({"threads": threads, "device": str(agent.device),
                     "residual_sac_updates_per_s": round(max(residual), 1),
                     "bare_sac_updates_per_s": round(max(baseline), 1),
                     "ratio": round(max(residual) / max(baseline), 3)})
        for hidden in args.ibrl:
            ibrl = IBRL(args.obs, args.act, IBRLConfig(hidden_sizes=(hidden,) * 2, batch_size=args.batch,
                                                      device=args.device))
            rows[-1][f"ibrl_{hidden}_updates_per_s"] = round(rate(lambda: ibrl.update(b), args.seconds / 2), 1)
        for n in args.ensemble:
            config = SACConfig(hidden_sizes=(args.hidden,) * 2, batch_size=args.batch, num_critics=n,
                               critic_subset=2, device=args.device)
            ensemble = ResidualSAC(args.obs, args.act, config)
            pairs = [(rate(lambda: agent.update(b), args.seconds / 4),
                      rate(lambda: ensemble.update(b), args.seconds / 4)) for _ in range(2)]
            two, many = max(p[0] for p in pairs), max(p[1] for p in pairs)
            rows[-1][f"ensemble_{n}_updates_per_s"] = round(many, 1)
            rows[-1][f"ensemble_{n}_cost_vs_2_critics"] = round(two / many, 2)
        print(rows[-1], flush=True)
    result = {"sizes": vars(args) | {"out": str(args.out)}, "machine": platform.processor() or platform.machine(),
              "torch": torch.__version__, "rows": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
