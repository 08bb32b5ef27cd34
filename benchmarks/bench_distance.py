"""Distance-to-data (Eq. 3) time per query: the exact k-d tree against brute force.

    python benchmarks/bench_distance.py [--sizes 50000:23 1000000:60 --batches 1 256 \
        --bases lift-gmm kitchen-mixed-diffusion --out results/benchmarks/distance.json]

Times single queries (as Algorithm 1 makes them, one per environment step) and batches, for
each search of :class:`uarrl.uncertainty.DistanceToData`, on three kinds of states:

* ``gaussian``: i.i.d. normal states, the worst case for a tree (no structure to prune on);
* ``trajectories``: random-walk trajectories of 500 steps, as demonstrations lie along paths;
* a base policy's own training states (``--bases``, paper profile), where they exist here.

The queries are dataset states plus Gaussian noise of ``--noise`` times each dimension's std:
0.1 for states near the data (the base acting), 1.0 for states far from it (where U is high and
a tree prunes least).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np
import torch

from uarrl.uncertainty import DistanceToData


def datasets(args, rng):
    for size in args.sizes:
        n, dim = map(int, size.split(":"))
        yield "gaussian", rng.normal(size=(n, dim)).astype(np.float32)
        steps = rng.normal(size=(n, dim)).astype(np.float32) * 0.05
        starts = rng.normal(size=(n // 500 + 1, dim)).astype(np.float32)
        yield "trajectories", (np.cumsum(steps.reshape(-1, 500, dim), axis=1)
                               + starts[: n // 500, None]).reshape(n, dim)
    for base in args.bases:
        from uarrl.experiments.base_policies import BasePolicySpec, load_training_data
        from uarrl.experiments.layout import Layout
        from uarrl.policies import load_policy

        layout = Layout("paper")
        path = layout.base_policies / f"{base}.pt"
        if not path.is_file():
            print(f"skipping {base}: no {path}")
            continue
        spec = BasePolicySpec(**load_policy(path).metadata["spec"])
        yield base, load_training_data(spec, layout.data)["obs"].astype(np.float32)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", nargs="+", default=["50000:23", "1000000:60"])
    p.add_argument("--bases", nargs="*", default=["lift-gmm", "kitchen-mixed-diffusion"])
    p.add_argument("--batches", type=int, nargs="+", default=[1, 256])
    p.add_argument("--searches", nargs="+", default=["kdtree", "brute"])
    p.add_argument("--noise", type=float, nargs="+", default=[0.1, 1.0])
    p.add_argument("--repeats", type=int, default=50, help="calls per cell, at most")
    p.add_argument("--seconds", type=float, default=3.0, help="stop repeating a cell after this long")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--device", default="auto")
    p.add_argument("--out", type=Path, default=Path("results/benchmarks/distance.json"))
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(0)
    rows = []
    for kind, data in datasets(args, rng):
        scale = data.std(axis=0) + 1e-6
        for search in args.searches:
            start = time.perf_counter()
            metric = DistanceToData(data, device=args.device, search=search)
            build = time.perf_counter() - start
            for noise in args.noise:
                for batch in args.batches:
                    rows_ = data[rng.integers(0, len(data), batch)]
                    queries = rows_ + rng.normal(size=rows_.shape).astype(np.float32) * noise * scale
                    metric(queries)  # warm-up
                    start, calls = time.perf_counter(), 0
                    while calls < args.repeats and (calls == 0 or time.perf_counter() - start < args.seconds):
                        metric(queries)
                        calls += 1
                    per_call = (time.perf_counter() - start) / calls
                    rows.append({"data": kind, "states": len(data), "dim": data.shape[1], "search": search,
                                 "noise": noise, "batch": batch, "device": str(metric.device),
                                 "ms_per_call": round(per_call * 1e3, 3),
                                 "ms_per_query": round(per_call * 1e3 / batch, 4), "build_s": round(build, 2)})
                    print(rows[-1], flush=True)
            del metric
    args.out.parent.mkdir(parents=True, exist_ok=True)
    record = {"command": "python benchmarks/bench_distance.py " + " ".join(sys.argv[1:]), "threads": args.threads,
              "torch": torch.__version__, "processor": platform.processor() or platform.machine(), "rows": rows}
    tmp = args.out.with_suffix(".tmp")
    tmp.write_text(json.dumps(record, indent=2) + "\n")
    tmp.replace(args.out)


if __name__ == "__main__":
    main()
