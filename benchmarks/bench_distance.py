"""Distance-to-data (Eq. 3) time per query for datasets of 50k and 1M states.

    python benchmarks/bench_distance.py [--sizes 50000:23 1000000:60 --batches 1 256]

Times single queries (as Algorithm 1 makes them, one per environment step) and batches.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from uarrl.uncertainty import DistanceToData


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", nargs="+", default=["50000:23", "1000000:60"])
    p.add_argument("--batches", type=int, nargs="+", default=[1, 256])
    p.add_argument("--repeats", type=int, default=50)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--device", default="auto")
    p.add_argument("--out", type=Path, default=Path("results/benchmarks/distance.json"))
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(0)
    rows = []
    for size in args.sizes:
        n, dim = map(int, size.split(":"))
        data = rng.normal(size=(n, dim)).astype(np.float32)
        start = time.perf_counter()
        metric = DistanceToData(data, device=args.device)
        build = time.perf_counter() - start
        for batch in args.batches:
            queries = rng.normal(size=(batch, dim)).astype(np.float32)
            metric(queries)  # warm-up
            start = time.perf_counter()
            for _ in range(args.repeats):
                metric(queries)
            per_call = (time.perf_counter() - start) / args.repeats
            rows.append({"states": n, "dim": dim, "batch": batch, "device": str(metric.device),
                         "ms_per_call": round(per_call * 1e3, 3),
                         "ms_per_query": round(per_call * 1e3 / batch, 4), "build_s": round(build, 2)})
            print(rows[-1], flush=True)
        del metric, data
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"threads": args.threads, "torch": torch.__version__, "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
