"""Environment steps per second: one process, and N worker processes (uarrl.envs.make_vector).

    python benchmarks/bench_env.py [--tasks lift can square --workers 2 --steps 3000]

Random actions; episodes reset at their horizon as in training. Writes results/benchmarks/env.json.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from uarrl.envs import make, make_vector


def single(task: str, steps: int) -> float:
    env = make(task)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        if terminated or truncated:
            env.reset()
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def vector(task: str, workers: int, steps: int) -> float:
    venv = make_vector(task, workers)
    venv.reset(seed=0)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps // workers):
        venv.step(rng.uniform(-1, 1, (workers, *venv.single_action_space.shape)))
    rate = (steps // workers) * workers / (time.perf_counter() - start)
    venv.close()
    return rate


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="+", default=["lift", "can", "square"])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--out", type=Path, default=Path("results/benchmarks/env.json"))
    args = p.parse_args()
    rows = []
    for task in args.tasks:
        rows.append({"task": task, "steps_per_s_1_process": round(single(task, args.steps), 1),
                     f"steps_per_s_{args.workers}_workers": round(vector(task, args.workers, args.steps), 1)})
        print(rows[-1], flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"steps": args.steps, "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
