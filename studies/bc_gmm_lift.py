"""Exploratory: how fast a GMM-RNN base policy learns Lift from the generated MH data.

    python studies/bc_gmm_lift.py [--dataset data/lift_mh.hdf5 --steps 6000 --every 1500]

Trains GMMRNNPolicy (default sizes, stochastic sampling) with train_bc and prints the success
over 20 seeded episodes every ``--every`` steps. Needs `dvc repro demonstrations` first.
"""

import argparse
import time

import torch

from uarrl.episodes import evaluate
from uarrl.datasets import load_robomimic
from uarrl.envs import make
from uarrl.policies import GMMRNNPolicy, train_bc

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--dataset", default="data/lift_mh.hdf5")
p.add_argument("--steps", type=int, default=6000)
p.add_argument("--every", type=int, default=1500)
args = p.parse_args()
torch.set_num_threads(1)
data = load_robomimic(args.dataset, "lift")
torch.manual_seed(0)
policy, env, start = GMMRNNPolicy(19, 7), make("lift"), time.time()


def report(step):
    result = evaluate(env, policy, episodes=20, seed=0)
    print(f"step {step}: success {result['success_rate']:.2f} ({time.time() - start:.0f} s)", flush=True)


train_bc(policy, data["obs"], data["actions"], data["episode"], steps=args.steps, seed=0,
         progress=False, callback=report, callback_every=args.every)
