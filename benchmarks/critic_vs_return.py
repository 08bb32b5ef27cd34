"""Does the critic know what happened? Q(s, a_c) of a run checkpoint against the discounted
return reached from the same stored transitions, per window of env steps.

    python benchmarks/critic_vs_return.py runs/paper/rl/lift-gmm_ours-distance_long_s0.pt [--window 10000]

For a ResidualSAC run (ours, RPL, Policy Decorator). On episodes that ended in success the
return is exact (gamma^k for a success k steps later); on timed-out ones it is a lower bound. The
last columns are the transitions where the residual was executed (a_c != a_b, the switch open). A
critic that is nearly constant, with the same value on both kinds of episode and above the
returns, is the sparse-reward failure issue 5 found on Lift: its action gradient is noise for
the actor to follow.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from uarrl.agent import ResidualSAC, SACConfig, q_values
from uarrl.buffer import returns_to_go
from uarrl.io import load_checkpoint


def critic_vs_return(path: str, window: int) -> list[dict]:
    state = load_checkpoint(path, expected_kind="ResidualRun")
    if state["fingerprint"]["agent"] != "ResidualSAC":
        raise ValueError(f"{path}: a {state['fingerprint']['agent']} run; this looks at ResidualSAC runs only")
    agent = ResidualSAC(*state["agent"]["dims"], SACConfig(**{**state["agent"]["config"], "device": "cpu"}))
    agent.load_state_dict(state["agent"])
    data = state["buffer"]["data"]
    G, succeeded = returns_to_go(data, agent.cfg.gamma)
    learner = np.abs(data["a_c"] - data["a_b"]).max(axis=-1) > 0  # the residual was executed (U(s) >= tau)
    with torch.no_grad():
        q = q_values(agent.critics, torch.as_tensor(data["obs"]), torch.as_tensor(data["a_c"])).min(dim=0).values.numpy()
    rows = []
    for lo in range(0, len(G), window):
        s = slice(lo, lo + window)
        ok, out = succeeded[s], ~succeeded[s]
        rows.append({"steps": f"{lo}-{min(lo + window, len(G))}", "success_share": round(float(ok.mean()), 3),
                     "Q_success": round(float(q[s][ok].mean()), 3) if ok.any() else None,
                     "G_success": round(float(G[s][ok].mean()), 3) if ok.any() else None,
                     "Q_timeout": round(float(q[s][out].mean()), 3) if out.any() else None,
                     "learner_share": round(float(learner[s].mean()), 3),
                     "Q_learner": round(float(q[s][learner[s]].mean()), 3) if learner[s].any() else None,
                     "G_learner": round(float(G[s][learner[s]].mean()), 3) if learner[s].any() else None})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", nargs="+")
    parser.add_argument("--window", type=int, default=10000)
    args = parser.parse_args()
    for path in args.checkpoints:
        print(path)
        print("  steps          share in success episodes   Q on them   their return   Q on time-outs   "
              "share where a_r acted   Q there   return there")
        for r in critic_vs_return(path, args.window):
            print(f"  {r['steps']:<14} {r['success_share']:<27} {r['Q_success']!s:<11} {r['G_success']!s:<14} "
                  f"{r['Q_timeout']!s:<16} {r['learner_share']:<21} {r['Q_learner']!s:<9} {r['G_learner']}")


if __name__ == "__main__":
    main()
