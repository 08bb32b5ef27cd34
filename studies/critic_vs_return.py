"""Does the critic know what happened? Q(s, a_c) of a run checkpoint against the discounted
return reached from the same stored transitions, per window of env steps.

    python studies/critic_vs_return.py runs/paper/rl/lift-gmm_ours-distance_long_s0.pt [--window 10000]

For a ResidualSAC run (ours, RPL, Policy Decorator): :func:`uarrl.experiments.studies.critic_vs_return`
(studies/run_study.py writes it beside every study run). A critic nearly constant, alike on
successful and timed-out episodes and above the returns, is the sparse-reward failure issue 5
found on Lift: its action gradient is noise for the actor to follow.
"""

from __future__ import annotations

import argparse

from uarrl.experiments.studies import critic_vs_return


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", nargs="+")
    parser.add_argument("--window", type=int, default=10000)
    args = parser.parse_args()
    for path in args.checkpoints:
        print(path)
        print(critic_vs_return(path, args.window).round(3).to_string(index=False))


if __name__ == "__main__":
    main()
