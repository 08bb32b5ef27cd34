"""Runs per hour on this machine: seeds one after the other vs side by side in worker processes.

    python benchmarks/bench_parallel_runs.py [--profile paper --base lift-gmm --steps 3000 --runs 2 \
        --out results/benchmarks/parallel_runs.json]

Plays ``--runs`` short residual-RL runs of ``--base`` (ours, distance to data; updates start at
step 1000, so most steps include a SAC update) three ways and writes wall times and runs per
hour as JSON:

* ``sequential-1``: one after the other, 1 torch thread;
* ``sequential-all``: one after the other, every core as torch threads;
* ``parallel``: ``uarrl.experiments.runs.run_experiments`` with one worker process per core,
  1 torch thread each (what notebook 05 does).

Needs the base policy and calibration of ``--profile`` (``dvc repro calibration_robosuite``) and an
otherwise idle machine. Checkpoints and records go to a temporary folder.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import platform
import shutil
import tempfile
import time
from pathlib import Path

import torch

from uarrl.experiments.layout import Layout
from uarrl.experiments.runs import RunSpec, run_experiment, run_experiments
from uarrl.io import atomic_path


def specs_for(args, variant: str) -> list[RunSpec]:
    return [RunSpec(base=args.base, seed=seed, total_steps=args.steps, eval_every=args.steps,
                    eval_episodes=args.eval_episodes, decay_rate=args.steps, condition=variant)
            for seed in range(args.runs)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default="paper")
    parser.add_argument("--base", default="lift-gmm")
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--eval-episodes", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks/parallel_runs.json"))
    args = parser.parse_args()
    source = Layout(args.profile)
    cores = mp.cpu_count()
    with tempfile.TemporaryDirectory() as tmp:
        layout = Layout(args.profile, tmp)  # a scratch copy: the real runs/ and results/ stay untouched
        shutil.copytree(source.base_policies, layout.base_policies)
        shutil.copytree(source.data, layout.data)
        shutil.copytree(source.calibrations, layout.calibrations)
        times = {}
        for variant in ("sequential-1", "sequential-all", "parallel"):
            start = time.perf_counter()
            if variant == "parallel":
                run_experiments(specs_for(args, variant), layout, workers=cores, device="cpu", progress=False)
            else:
                torch.set_num_threads(1 if variant == "sequential-1" else cores)
                for spec in specs_for(args, variant):
                    run_experiment(spec, layout, device="cpu", progress=False)
            times[variant] = time.perf_counter() - start
            print(f"{variant}: {times[variant]:.0f} s", flush=True)
    report = json.dumps({
        "machine": f"{platform.processor() or platform.machine()}, {cores} cores", "base": args.base,
        "runs": args.runs, "steps_per_run": args.steps,
        "wall_s": {k: round(v, 1) for k, v in times.items()},
        "runs_per_hour": {k: round(3600 * args.runs / v, 1) for k, v in times.items()},
        "env_steps_per_s": {k: round(args.runs * args.steps / v, 1) for k, v in times.items()},
    }, indent=2)
    print(report)
    with atomic_path(args.out) as tmp:
        Path(tmp).write_text(report + "\n")


if __name__ == "__main__":
    main()
