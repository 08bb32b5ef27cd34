"""Success of the scripted Franka Kitchen demonstrator per sub-task, and kitchen env speed.

    python studies/kitchen_demonstrator.py [--episodes 50 --seed 0 --out results/kitchen_demonstrator.json]

Over ``--episodes`` seeded episodes each (seeds ``seed, seed + 1, ...``; all of the script's
randomness comes from them, the start state is fixed as in D4RL):

* ``alone``: each sub-task's routine on its own from the start, in kitchen-complete (the bottom
  burner in kitchen-mixed); success = the sub-task done within the 280-step horizon;
* ``complete``: the four targets in D4RL's order within one 280-step episode, how often each
  sub-task and all four get done, and the episode lengths;
* ``partial`` / ``mixed``: the undirected episode plans of the dataset generator
  (:func:`uarrl.datasets.generate_kitchen.plan_episode`): how often a sub-task's routine ran
  to its end before the horizon, and how often it then had got the sub-task done;
* ``steps_per_s``: env steps per second with random actions, one process.

Writes the JSON atomically.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from uarrl.datasets.generate_kitchen import SCRIPTED, collect_episode, plan_episode
from uarrl.demonstrators.kitchen import KitchenDemonstrator
from uarrl.envs import make
from uarrl.envs.kitchen import HORIZON, TASK_ELEMENTS, completed
from uarrl.io import atomic_path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from bench_env import single  # noqa: E402  (the environment-speed benchmark)


def done_steps(episode, elements) -> dict[str, int | None]:
    """For each element, the first step after which it was complete (None: never)."""
    now = completed(episode.states[1:, :30], elements)
    return {e: (int(np.argmax(now[:, i])) + 1 if now[:, i].any() else None) for i, e in enumerate(elements)}


def alone(episodes: int, seed: int) -> dict:
    out = {}
    for element in SCRIPTED:
        env = make("kitchen-mixed" if element == "bottom burner" else "kitchen-complete")
        steps = []
        for s in range(seed, seed + episodes):
            episode = collect_episode(env, (element,), s, np.random.default_rng(s))
            steps.append(done_steps(episode, [element])[element])
        env.close()
        solved = [t for t in steps if t is not None]
        out[element] = {"success_rate": len(solved) / episodes,
                        "mean_steps_to_done": float(np.mean(solved)) if solved else None}
        print(f"alone    {element:14s} {out[element]}", flush=True)
    return out


def complete(episodes: int, seed: int) -> dict:
    env = make("kitchen-complete")
    targets = TASK_ELEMENTS["complete"]
    rows = []
    for s in range(seed, seed + episodes):
        episode = collect_episode(env, targets, s, np.random.default_rng(s))
        rows.append((done_steps(episode, targets), episode.terminated, len(episode.actions)))
    env.close()
    lengths = [n for _, ok, n in rows if ok]
    out = {"success_rate": float(np.mean([ok for _, ok, _ in rows])),
           "sub_task_success_rate": {e: float(np.mean([d[e] is not None for d, _, _ in rows])) for e in targets},
           "mean_steps_to_done": {e: float(np.mean([d[e] for d, _, _ in rows if d[e] is not None])) for e in targets},
           "mean_success_length": float(np.mean(lengths)) if lengths else None,
           "max_success_length": int(max(lengths)) if lengths else None,
           "failed_seeds": [seed + i for i, (_, ok, _) in enumerate(rows) if not ok]}
    print(f"complete {out}", flush=True)
    return out


def plans(kind: str, episodes: int, seed: int) -> dict:
    env = make(f"kitchen-{kind}")
    planned, ran, done = ({e: 0 for e in SCRIPTED} for _ in range(3))
    for s in range(seed, seed + episodes):
        rng = np.random.default_rng(s)
        plan = plan_episode(kind, rng)
        demonstrator = KitchenDemonstrator(plan)
        episode = collect_episode(env, plan, s, rng, demonstrator=demonstrator)
        steps = done_steps(episode, plan)
        for e in plan:
            planned[e] += 1
            ran[e] += e in demonstrator.ran
            done[e] += e in demonstrator.ran and steps[e] is not None
    env.close()
    # a planned routine that did not run to its end ran out of time: the horizon came first
    out = {e: {"planned": planned[e], "ran": ran[e],
               "success_rate_when_run": done[e] / ran[e] if ran[e] else None} for e in SCRIPTED}
    print(f"{kind:8s} {out}", flush=True)
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("results/kitchen_demonstrator.json"))
    args = p.parse_args()
    start = time.perf_counter()
    result = {"episodes": args.episodes, "seed": args.seed, "horizon": HORIZON,
              "steps_per_s": round(single("kitchen-complete", 2000), 1)}
    print(f"env steps/s (random actions, one process): {result['steps_per_s']}", flush=True)
    result["alone"] = alone(args.episodes, args.seed)
    result["complete"] = complete(args.episodes, args.seed)
    for kind in ("partial", "mixed"):
        result[kind] = plans(kind, args.episodes, args.seed)
    result["seconds"] = round(time.perf_counter() - start, 1)
    with atomic_path(args.out) as tmp:
        Path(tmp).write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.out} ({result['seconds']:.0f} s)")


if __name__ == "__main__":
    main()
