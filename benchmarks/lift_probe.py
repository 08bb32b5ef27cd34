"""Issue 5's Lift probes: does a SAC setting keep ours-distance on Lift from falling?

    python benchmarks/lift_probe.py 'utd8={"utd_ratio": 8, "actor_every": 4, "backup_entropy": false, "critic_burn_in": 10000}'
    python benchmarks/lift_probe.py 'ens10={"num_critics": 10, "critic_subset": 2, "backup_entropy": false, "critic_burn_in": 10000}'
    python benchmarks/lift_probe.py --steps 200000 'scale0.1={"residual_scale": 0.1}'

Each argument is ``<name>=<SACConfig overrides as JSON>``: a run cell (lift-gmm, ours-distance, condition <name>)
with condition ``long``'s settings (paper profile: evaluation every 10k steps over 20 episodes, decay 200k) but
6e4 steps (or ``--steps``: a longer budget resumes the same runs), seeds 0 and 1 side by side (one probe) or
seed 0 of each (several). Needs the paper profile's lift-gmm base policy and calibration
(`dvc repro calibration_robosuite` with profile paper); writes results/paper/runs/lift-gmm_ours-distance_<name>/
and resumes from runs/paper/rl/ checkpoints. Read the critic afterwards with benchmarks/critic_vs_return.py.
"""

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
from run_notebook import load_params  # noqa: E402

from uarrl.experiments.layout import Layout  # noqa: E402
from uarrl.experiments.runs import cell_specs, run_experiments  # noqa: E402

KEYS = ("seeds", "total_steps", "eval_every", "eval_episodes", "decay_rate", "checkpoint_every", "sac",
        "conditions", "policy_decorator", "ibrl", "dppo", "horizon")

if __name__ == "__main__":  # the runs are spawned worker processes
    args = sys.argv[1:]
    steps = 60000
    if args[:1] == ["--steps"] and len(args) > 1:
        steps, args = int(args[1]), args[2:]
    probes = [arg.split("=", 1) for arg in args]
    if not probes or any(len(p) != 2 for p in probes):
        sys.exit(__doc__)
    params = load_params(ROOT / "params/04_residual_rl.yaml", [["profile", "paper"]], ROOT / "params/profile.yaml")
    settings = {k: params[k] for k in KEYS}
    specs = []
    for name, sac in probes:
        settings["conditions"][name] = {**settings["conditions"]["long"], "seeds": [0] if len(probes) > 1 else [0, 1],
                                        "total_steps": steps, "sac": json.loads(sac)}
        specs += cell_specs("lift-gmm", "ours-distance", name, settings)
    print(f"{len(specs)} runs:", [s.run_id for s in specs], flush=True)
    run_experiments(specs, Layout("paper", ROOT), workers=2, device="cpu")
