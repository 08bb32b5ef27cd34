"""How a base policy's success grows with behaviour-cloning steps: the data behind the specs.

    python studies/base_policy_sweep.py --task can --kind gmm --dataset mh --steps 6000 --every 1000 \
        [--filter-key worse --num-demos 100 --lr 1e-3 --lr-min 1e-4 --episodes 30 --ensemble 1 --data-dir data/paper --out sweep.json]

Trains one spec (uarrl.experiments.base_policies) and every ``--every`` steps evaluates the policy
over ``--episodes`` seeded episodes in 2 worker processes, printing success and its 95% interval
(Franka Kitchen tasks also the normalized reward, completed sub-tasks / 4, with its bootstrap interval).
Used to choose the steps and data in params/03_base_policies.yaml. Reads the datasets of a profile's
data folder (default the paper profile's: `dvc repro demonstrations` with profile paper).
"""

import argparse
import json
import time
from pathlib import Path

import torch

from uarrl.envs.kitchen import normalized_score
from uarrl.episodes import rollouts
from uarrl.evaluation import mean_interval, success_interval
from uarrl.experiments.base_policies import BasePolicySpec, train_base_policy

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--task", required=True)
p.add_argument("--kind", required=True)
p.add_argument("--dataset", required=True)
p.add_argument("--steps", type=int, required=True)
p.add_argument("--every", type=int, required=True)
p.add_argument("--filter-key")
p.add_argument("--num-demos", type=int)
p.add_argument("--ensemble", type=int, default=1)
p.add_argument("--hidden", type=int, nargs="*")
p.add_argument("--lr", type=float)
p.add_argument("--lr-min", type=float, help="cosine decay of the learning rate down to this over --steps")
p.add_argument("--ema-decay", type=float)
p.add_argument("--episodes", type=int, default=30)
p.add_argument("--threads", type=int, default=2)
p.add_argument("--data-dir", default="data/paper")
p.add_argument("--out")


def report(step, policy):
    train_s = time.time() - start - sum(c["eval_s"] for c in curve)
    t0 = time.time()
    records = rollouts(spec.task, policy, episodes=args.episodes, seed=0, workers=2, progress=False)
    wins = sum(r["success"] for r in records)
    low, high = success_interval(wins, len(records))
    point = {"step": step, "success": wins / len(records), "ci_low": low, "ci_high": high}
    if spec.is_kitchen:
        scores = normalized_score(spec.task, [r["return"] for r in records])
        point.update(score=float(scores.mean()), score_interval=[round(v, 4) for v in mean_interval(scores)])
    curve.append({**point, "train_s": round(train_s, 1), "eval_s": round(time.time() - t0, 1)})
    print(json.dumps(curve[-1]), flush=True)


if __name__ == "__main__":  # the evaluation workers are spawned processes
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    spec = BasePolicySpec(task=args.task, kind=args.kind, dataset=args.dataset, steps=args.steps,
                          filter_key=args.filter_key, num_demos=args.num_demos, ensemble=args.ensemble, lr=args.lr,
                          lr_min=args.lr_min,
                          ema_decay=args.ema_decay,
                          policy_kwargs={"hidden_sizes": args.hidden} if args.hidden else {})
    start, curve = time.time(), []
    train_base_policy(spec, data_dir=args.data_dir, progress=False, callback=report, callback_every=args.every)
    if args.out:
        Path(args.out).write_text(json.dumps({"spec": vars(args), "curve": curve}, indent=1) + "\n")
