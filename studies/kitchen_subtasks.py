"""Where does a Kitchen Complete diffusion base stop? The step at which each sub-task is done, for
the demonstrations and for the behaviour-cloned policy's rollouts (optionally past the 280-step limit).

    python studies/kitchen_subtasks.py --steps 20000 --episodes 20 --horizon 600 [--lr 1e-3 --lr-min 1e-4 --data-dir data/paper]

Trains one diffusion member on ``<data-dir>/kitchen_complete.hdf5`` (512 x 3, the given steps and lr; one
thread), plays ``--episodes`` seeded episodes of ``--horizon`` steps and prints, per sub-task, how
often and at which median step it was done, and the normalized reward within 280 steps and within
the horizon. A policy that is only slow shows a higher score with the longer horizon.
"""

import argparse
import json
from pathlib import Path

import h5py
import numpy as np
import torch

from uarrl.envs import make
from uarrl.envs.kitchen import TASK_ELEMENTS, TASKS, completed
from uarrl.experiments.base_policies import BasePolicySpec, train_base_policy

LIMIT = 280  # FrankaKitchen-v1's time limit

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--steps", type=int, default=20000)
p.add_argument("--episodes", type=int, default=20)
p.add_argument("--horizon", type=int, default=LIMIT)
p.add_argument("--lr", type=float, help="behaviour-cloning learning rate (default: the diffusion policy's 1e-4)")
p.add_argument("--lr-min", type=float, help="cosine decay of the learning rate down to this over --steps")
p.add_argument("--data-dir", default="data/paper")
p.add_argument("--out")
args = p.parse_args()
torch.set_num_threads(1)
elements = TASK_ELEMENTS[TASKS["kitchen-complete"]]


def demonstration_steps(path: Path) -> list[dict]:
    """First step at which each sub-task holds in each stored episode. ``infos/qpos`` is the state
    before each action, so the sub-task that ends a successful (terminal) episode is done at its last step."""
    with h5py.File(path) as f:
        qpos, terminals = f["infos/qpos"][:], f["terminals"][:].astype(bool)
        ends = np.flatnonzero(terminals | f["timeouts"][:].astype(bool)) + 1
    done = completed(qpos, elements)
    episodes = []
    for start, end in zip(np.r_[0, ends[:-1]], ends):
        d, length = done[start:end], int(end - start)
        when = {e: int(np.argmax(d[:, i])) + 1 for i, e in enumerate(elements) if d[:, i].any()}
        if terminals[end - 1]:
            when = {e: when.get(e, length) for e in elements}
        episodes.append({**when, "length": length})
    return episodes


def rollout_steps(policy, episodes: int, horizon: int) -> list[dict]:
    env = make("kitchen-complete", horizon=horizon)
    out = []
    for episode in range(episodes):
        obs, _ = env.reset(seed=1000 + episode)
        policy.reset()
        when = {}
        for t in range(1, horizon + 1):
            obs, _, terminated, truncated, info = env.step(policy.act(obs[None])[0])
            for e in info["tasks_completed"]:
                when.setdefault(e, t)
            if terminated or truncated:
                break
        out.append(when)
    env.close()
    return out


def summary(rows: list[dict]) -> dict:
    per_task = {}
    for e in elements:
        steps = [r[e] for r in rows if e in r]
        per_task[e] = {"done": len(steps), "median_step": float(np.median(steps)) if steps else None}
    return {"episodes": len(rows), "per_task": per_task,
            f"score_within_{LIMIT}": float(np.mean([sum(r.get(e, LIMIT + 1) <= LIMIT for e in elements) / 4
                                                    for r in rows]))}


demos = demonstration_steps(Path(args.data_dir) / "kitchen_complete.hdf5")
spec = BasePolicySpec(task="kitchen-complete", kind="diffusion", dataset="complete", steps=args.steps, lr=args.lr,
                      lr_min=args.lr_min, ensemble=1)
policy, _ = train_base_policy(spec, data_dir=args.data_dir, progress=False)
rolls = rollout_steps(policy, args.episodes, args.horizon)
result = {"args": vars(args), "demonstrations": summary(demos), "policy": summary(rolls),
          f"policy_score_within_{args.horizon}": float(np.mean([len(r) / 4 for r in rolls])),
          "demonstration_length_median": float(np.median([d["length"] for d in demos])), "rollouts": rolls}
print(json.dumps({k: v for k, v in result.items() if k != "rollouts"}, indent=1))
if args.out:
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
