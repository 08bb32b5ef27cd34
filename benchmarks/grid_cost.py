"""What the paper profile's whole grid costs, from its params and the loop benchmark's records.

    python benchmarks/grid_cost.py [--cores-per-gpu 16] [--out results/benchmarks/grid_cost.json]

Every run of the main job's and the paper grid's cells (params/cells.yaml, params/paper_cells.yaml) at
the paper profile's budget, priced per env step from results/benchmarks/loop.json (Lift-GMM ours, two
runs side by side on one core each): the run's env-side part (env step, base action, U, a_r, replay,
evaluation) plus its update, scaled for IBRL by the update rates of results/benchmarks/updates_ibrl.json.
Unmeasured and left at Lift-GMM's SAC loop's cost: Can, Square and Kitchen steps, diffusion base actions
(Lift's robosuite step is measured within 15% of Can's and Square's, results/benchmarks/env.json) and
DPPO's PPO update. The GPU figure is an estimate, not a measurement (no GPU was lent to this project's
machine when it was written): with the updates on a GPU, a run is bound by its env-side part on one
core, and a node of ``--cores-per-gpu`` cores and one GPU runs that many at once if the GPU keeps up.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import yaml

from uarrl.experiments.params import load_params
from uarrl.experiments.runs import cell_specs
from uarrl.io import atomic_path

ROOT = Path(__file__).resolve().parent.parent
IBRL_WIDTH_DEFAULT = 1024  # IBRLConfig's hidden width


def step_costs() -> tuple[float, float, float, dict]:
    """Per env step of one run in the pair: the env side's ms without evaluation, the evaluation's ms at the
    benchmark's evaluation interval (returned too), the SAC update's ms, and IBRL's update cost factor by width."""
    loop = json.loads((ROOT / "results/benchmarks/loop.json").read_text())
    pair = next(r for r in loop["results"] if r["tree"] == "this checkout" and r["mode"] == "pair")
    parts = pair["ms_per_step"]
    update = parts["SAC update"]
    updates = json.loads((ROOT / "results/benchmarks/updates_ibrl.json").read_text())
    row = next(r for r in updates["rows"] if r["threads"] == 1)
    ibrl = {w: row["residual_sac_updates_per_s"] / row[f"ibrl_{w}_updates_per_s"] for w in (256, 1024)}
    evaluation = parts["evaluation"] * loop["settings"]["eval_every"]  # ms per env step x steps between evaluations
    return sum(parts.values()) - update - parts["evaluation"], evaluation, update, ibrl


def grid_cost(cores_per_gpu: int) -> dict:
    params = load_params(ROOT / "params/05_residual_rl.yaml", [["profile", "paper"]], ROOT / "params/profile.yaml")
    cells = {**yaml.safe_load((ROOT / "params/cells.yaml").read_text())["cells"],
             **yaml.safe_load((ROOT / "params/paper_cells.yaml").read_text())["cells"]}
    env_ms, evaluation, update_ms, ibrl = step_costs()
    rows = []
    for name, cell in cells.items():
        for spec in cell_specs(cell["base"], cell["method"], cell["condition"], params["run"]):
            if spec.method in ("ibrl", "ibrl-rpl"):
                width = (spec.ibrl.get("hidden_sizes") or [IBRL_WIDTH_DEFAULT])[0]
                update = update_ms * ibrl[width] * spec.ibrl.get("utd_ratio", 1)
            elif spec.method == "dppo":
                update = update_ms  # unmeasured: priced as one SAC update per step
            else:
                update = update_ms * spec.sac.get("utd_ratio", 1)
            env_side = env_ms + evaluation / spec.eval_every  # the paper evaluates every 5e4 steps, the benchmark 1e4
            rows.append({"cell": name, "seed": spec.seed, "steps": spec.total_steps,
                         "cpu_core_h": spec.total_steps * (env_side + update) / 3.6e6,
                         "env_side_core_h": spec.total_steps * env_side / 3.6e6})
    steps = sum(r["steps"] for r in rows)
    cpu = sum(r["cpu_core_h"] for r in rows)
    env_side = sum(r["env_side_core_h"] for r in rows)
    return {"command": "python benchmarks/grid_cost.py" + (f" --cores-per-gpu {cores_per_gpu}"
                                                            if cores_per_gpu != 16 else ""),
            "runs": len(rows), "cells": len(cells), "env_steps": steps,
            "ms_per_step": {"env_side_without_evaluation": round(env_ms, 2), "sac_update": round(update_ms, 2),
                            "evaluation_times_interval": round(evaluation),
                            "ibrl_update_factor": {str(w): round(f, 2) for w, f in ibrl.items()}},
            "cpu_only_core_hours": round(cpu), "env_side_core_hours": round(env_side),
            "cores_per_gpu": cores_per_gpu, "gpu_hours_estimate": round(env_side / cores_per_gpu),
            "longest_run_hours_cpu": round(max(r["cpu_core_h"] for r in rows), 1),
            "longest_run_hours_env_side": round(max(r["env_side_core_h"] for r in rows), 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cores-per-gpu", type=int, default=16)
    parser.add_argument("--out", type=Path, default=ROOT / "results/benchmarks/grid_cost.json")
    args = parser.parse_args()
    cost = grid_cost(args.cores_per_gpu)
    with atomic_path(args.out) as tmp:
        Path(tmp).write_text(json.dumps(cost, indent=2) + "\n")
    print(json.dumps(cost, indent=2))


if __name__ == "__main__":
    main()
