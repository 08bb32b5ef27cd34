"""Success rate and episode length of the scripted demonstrators, per task and operator.

    python studies/demonstrator_success.py [--tasks lift can square --operators proficient better-1 ...
                                               --episodes 100 --seed 0 --workers 2]

Each (task, operator) rolls out ``--episodes`` seeded attempts with
``collect_demonstrations(..., successful_only=False)``; failed attempts count against the
success rate. Prints a table and writes ``results/demonstrators.json``.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from uarrl.demonstrations import collect_demonstrations
from uarrl.demonstrators import MH_OPERATORS, PROFICIENT, make_demonstrator
from uarrl.envs import make

OPERATORS = {op.name: op for op in (PROFICIENT, *MH_OPERATORS)}


def measure(task: str, operator: str, episodes: int, seed: int) -> dict:
    start = time.perf_counter()
    data = collect_demonstrations(make(task), make_demonstrator(task, OPERATORS[operator]), episodes,
                                  seed=seed, successful_only=False)
    lengths = np.bincount(data["episode"])
    succeeded = data["rewards"][np.cumsum(lengths) - 1] > 0  # success ends an episode with reward 1
    same_episode = data["episode"][1:] == data["episode"][:-1]
    steps = np.abs(np.diff(data["actions"][:, :6], axis=0))[same_episode]
    return {"task": task, "operator": operator, "skill": OPERATORS[operator].skill,
            "episodes": episodes, "seed": seed,
            "success_rate": float(data["success_rate"]),
            "mean_length": float(lengths.mean()),
            "mean_success_length": float(lengths[succeeded].mean()) if succeeded.any() else None,
            "max_length": int(lengths.max()),
            # typical step-to-step change of the motion actions: how shaky the demonstrations are
            "action_jitter": float(np.median(steps)),
            "seconds": round(time.perf_counter() - start, 1)}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="+", default=["lift", "can", "square"])
    p.add_argument("--operators", nargs="+", default=list(OPERATORS), choices=list(OPERATORS))
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=Path("results/demonstrators.json"))
    args = p.parse_args()
    jobs = [(task, op) for task in args.tasks for op in args.operators]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [pool.submit(measure, task, op, args.episodes, args.seed) for task, op in jobs]
        rows = []
        print(f"{'task':8} {'operator':11} {'success':>8} {'mean len':>9} {'max len':>8} {'jitter':>7} {'s':>6}")
        for future in futures:
            r = future.result()
            rows.append(r)
            print(f"{r['task']:8} {r['operator']:11} {r['success_rate']:8.2f} {r['mean_length']:9.1f} "
                  f"{r['max_length']:8d} {r['action_jitter']:7.3f} {r['seconds']:6.0f}", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"rows": rows, "total_seconds": round(time.perf_counter() - start, 1)}, indent=2))
    print(f"wrote {args.out} ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
