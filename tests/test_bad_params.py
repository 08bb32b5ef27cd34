"""Malformed settings: each gets one error that names the setting and what it must be.

Each case is (what a user did, the call, a pattern the error must match); `scripts/bad_inputs_table.py`
writes the same table, with the errors as given, into docs/bad_inputs.md.
"""

import math

import pytest
import torch

from uarrl.agent import SACConfig
from uarrl.algorithm import RunConfig
from uarrl.baselines.dppo import DPPOConfig
from uarrl.baselines.ibrl import IBRLConfig
from uarrl.experiments.runs import RunSpec, cell_specs

NAN = float("nan")
SETTINGS = {"seeds": [], "total_steps": 100, "eval_every": 50, "eval_episodes": 1, "decay_rate": 1e4,
            "checkpoint_every": 50, "sac": {}, "conditions": {"default": {}}}

CASES = [
    ("RunConfig(total_steps=100.5)", lambda tmp: RunConfig(total_steps=100.5),
     r"RunConfig.total_steps must be an integer in \[1, inf\), got 100.5"),
    ("RunConfig(seed=-1)", lambda tmp: RunConfig(seed=-1), r"RunConfig.seed must be an integer"),
    ("SACConfig(gamma=1.5)", lambda tmp: SACConfig(gamma=1.5), r"SACConfig.gamma must be a number in \(0, 1\]"),
    ("SACConfig(gamma=nan)", lambda tmp: SACConfig(gamma=NAN), r"SACConfig.gamma .* got nan"),
    ("SACConfig(learning_starts=-10)", lambda tmp: SACConfig(learning_starts=-10),
     r"SACConfig.learning_starts must be an integer in \[0, inf\)"),
    ("SACConfig(hidden_sizes=(256, 0))", lambda tmp: SACConfig(hidden_sizes=(256, 0)),
     r"SACConfig.hidden_sizes must be a non-empty list of layer widths >= 1"),
    ("SACConfig(hidden_sizes=())", lambda tmp: SACConfig(hidden_sizes=()), r"SACConfig.hidden_sizes must be"),
    ("SACConfig(actor_lr=-1e-4)", lambda tmp: SACConfig(actor_lr=-1e-4), r"SACConfig.actor_lr must be a number in \(0"),
    ("SACConfig(critic_lr='1e-4'), as YAML 1.1 reads 1e-4", lambda tmp: SACConfig(critic_lr="1e-4"),
     r"SACConfig.critic_lr .* YAML reads 1e-4 as text"),
    ("SACConfig(batch_size=2.5)", lambda tmp: SACConfig(batch_size=2.5), r"SACConfig.batch_size must be an integer"),
    ("SACConfig(critic_subset=3) with 2 critics", lambda tmp: SACConfig(critic_subset=3),
     r"SACConfig.critic_subset must be an integer in \[1, 2\]"),
    ("SACConfig(device='gpu')", lambda tmp: SACConfig(device="gpu"), r"unknown device 'gpu'; use 'auto', 'cpu'"),
    ("IBRLConfig(beta=0)", lambda tmp: IBRLConfig(beta=0), r"IBRLConfig.beta must be a number in \(0, inf\]"),
    ("IBRLConfig(polyak=2)", lambda tmp: IBRLConfig(polyak=2), r"IBRLConfig.polyak must be a number in \(0, 1\]"),
    ("DPPOConfig(gamma=2)", lambda tmp: DPPOConfig(gamma=2), r"DPPOConfig.gamma must be a number in \(0, 1\]"),
    ("RunSpec(U=nan)", lambda tmp: RunSpec(base="lift-gmm", U=NAN), r"RunSpec.U must be a number in \[0, inf\)"),
    ("RunSpec(decay_rate=-5)", lambda tmp: RunSpec(base="lift-gmm", decay_rate=-5), r"RunSpec.decay_rate"),
    ("RunSpec(total_steps=0)", lambda tmp: RunSpec(base="lift-gmm", total_steps=0), r"RunSpec.total_steps"),
    ("notebook 05 with seeds: []", lambda tmp: cell_specs("lift-gmm", "ours-distance", "default", SETTINGS),
     r"seeds of lift-gmm ours default must be a non-empty list of distinct integers, got \[\]"),
    ("notebook 05 with seeds: [0, 0]",
     lambda tmp: cell_specs("lift-gmm", "ours-distance", "default", {**SETTINGS, "seeds": [0, 0]}),
     r"distinct integers, got \[0, 0\]"),
]
if not torch.cuda.is_available():
    CASES.append(("SACConfig(device='cuda') on a machine without CUDA", lambda tmp: SACConfig(device="cuda"),
                  r"device 'cuda': CUDA is not available here"))


@pytest.mark.parametrize("what, call, message", CASES, ids=[c[0] for c in CASES])
def test_a_bad_setting_is_named(tmp_path, what, call, message):
    with pytest.raises(ValueError, match=message):
        call(tmp_path)


def test_good_settings_still_pass():
    # the checks admit what the defaults, the paper and the ablations use
    SACConfig(hidden_sizes=[512, 512, 512], gamma=1.0, learning_starts=0, init_log_std=-2.3, device="cpu")
    IBRLConfig(beta=math.inf, device="cpu")
    RunConfig(total_steps=1, threads=None)
    RunSpec(base="lift-gmm", U=0.0, horizon=None)
