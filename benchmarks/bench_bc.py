"""Behaviour-cloning cost per gradient step of each base policy kind, at the sizes of the specs.

    python benchmarks/bench_bc.py [--steps 60 --threads 1 2]

Times ``train_bc`` on random data of Can's dims (obs 23, act 7) after a few warm-up steps:
GMM-RNN (LSTM 2 x 400, 100 windows of 10), diffusion (3 x 512, batch 256, weight average),
the diffusion ensemble of 5, and the MLP (2 x 1024, batch 100). Multiply by a spec's steps
for its training time; run it alone on the machine. Writes results/benchmarks/bc.json.
"""

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
import torch

from uarrl.policies import DiffusionPolicy, Ensemble, GMMRNNPolicy, MLPPolicy, train_bc

KINDS = {
    "gmm": lambda: GMMRNNPolicy(23, 7),
    "diffusion": lambda: DiffusionPolicy(23, 7),
    "diffusion x5": lambda: Ensemble([DiffusionPolicy(23, 7) for _ in range(5)]),
    "mlp": lambda: MLPPolicy(23, 7),
}

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--steps", type=int, default=60)
p.add_argument("--threads", type=int, nargs="*", default=[1, 2])
args = p.parse_args()
rng = np.random.default_rng(0)
obs = rng.normal(size=(20_000, 23)).astype(np.float32)
actions = np.tanh(rng.normal(size=(20_000, 7))).astype(np.float32)
episode = np.repeat(np.arange(200), 100)
out = {"machine": platform.processor() or platform.machine(), "torch": torch.__version__, "ms_per_step": {}}
for threads in args.threads:
    torch.set_num_threads(threads)
    for name, build in KINDS.items():
        policy = build()
        train_bc(policy, obs, actions, episode, steps=5, progress=False)  # warm-up
        start = time.perf_counter()
        train_bc(policy, obs, actions, episode, steps=args.steps, progress=False)
        ms = (time.perf_counter() - start) / args.steps * 1000
        out["ms_per_step"][f"{name}, {threads} thread(s)"] = round(ms, 1)
        print(f"{name:13s} {threads} thread(s): {ms:6.1f} ms per step", flush=True)
Path("results/benchmarks").mkdir(parents=True, exist_ok=True)
Path("results/benchmarks/bc.json").write_text(json.dumps(out, indent=2) + "\n")
