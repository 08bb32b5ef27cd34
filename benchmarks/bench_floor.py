"""How fast a ResidualSAC update could be on this CPU: its matrix-multiply FLOPs at the core's measured peak.

    python benchmarks/bench_floor.py [--obs 19 --act 7 --hidden 256 --batch 256 --critics 2 10 --seconds 6] \
        [--out results/benchmarks/floor.json]

For each critic count (10: the authors' ensemble, the target's minimum over a random 2 and the actor on
the mean of all 10) it counts the FLOPs of one update's matrix multiplies, forward and backward, with
``torch.utils.flop_counter`` (the actual update, not a formula), times the update with and without its
actor step on one thread, and times ``torch.mm`` at the update's largest shape (batch x hidden x hidden):
the floor is the update's FLOPs at that rate, what a perfect kernel for every other op would still cost.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import torch
from torch.utils.flop_counter import FlopCounterMode

from bench_updates import batch_of, rate
from uarrl.agent import ResidualSAC, SACConfig
from uarrl.utils import keep_freed_memory


def mm_gflops(batch: int, hidden: int, seconds: float) -> float:
    a, b = torch.randn(batch, hidden), torch.randn(hidden, hidden)
    return 2 * batch * hidden * hidden * rate(lambda: torch.mm(a, b), seconds) / 1e9


def update_flops(agent: ResidualSAC, batch: dict, update_actor: bool) -> int:
    with FlopCounterMode(display=False) as counter:
        agent.update(batch, update_actor)
    return counter.get_total_flops()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--obs", type=int, default=19)  # Lift's observation (the loop benchmark's base)
    p.add_argument("--act", type=int, default=7)
    p.add_argument("--hidden", type=int, default=256)
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--critics", type=int, nargs="+", default=[2, 10])
    p.add_argument("--seconds", type=float, default=6.0)
    p.add_argument("--out", type=Path, default=Path("results/benchmarks/floor.json"))
    args = p.parse_args()
    keep_freed_memory()
    torch.set_num_threads(1)
    peak = max(mm_gflops(args.batch, args.hidden, args.seconds / 4) for _ in range(2))
    batch = batch_of(args.obs, args.act, args.batch, "cpu")
    rows = []
    for n in args.critics:
        torch.manual_seed(0)
        agent = ResidualSAC(args.obs, args.act, SACConfig(hidden_sizes=(args.hidden,) * 2, batch_size=args.batch,
                                                          num_critics=n, critic_subset=None if n == 2 else 2,
                                                          device="cpu"))
        for actor in (True, False):
            flops = update_flops(agent, batch, actor)
            ms = 1e3 / max(rate(lambda: agent.update(batch, actor), args.seconds / 4) for _ in range(2))
            rows.append({"critics": n, "actor_step": actor, "ms": round(ms, 2), "gflop": round(flops / 1e9, 3),
                         "floor_ms": round(flops / peak / 1e6, 2), "gflops_achieved": round(flops / ms / 1e6, 1)})
            print(rows[-1], flush=True)
    record = {"command": "python benchmarks/bench_floor.py", "settings": {k: v for k, v in vars(args).items()
                                                                          if k != "out"},
              "machine": {"processor": platform.processor() or platform.machine(), "torch": torch.__version__},
              "mm_gflops": round(peak, 1), "rows": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
