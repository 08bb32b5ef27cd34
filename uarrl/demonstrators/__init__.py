"""Scripted demonstrators for robosuite Lift, Can and Square, driven by synthetic operators.

``make_demonstrator(task, operator)`` returns a callable for
:func:`uarrl.demonstrations.collect_demonstrations`: ``reset(env, rng)`` reads the new
episode's scene from the RobosuiteEnv, then ``demo(obs, rng)`` gives each 7-D action. The
scripts read privileged simulator state (object poses, the peg, the target bin); all their
randomness comes from ``rng``, so a seed reproduces an episode.

:data:`PROFICIENT` gives smooth, consistent demonstrations like robomimic's "PH" data;
:data:`MH_OPERATORS` (two "better", two "okay", two "worse") differ in speed, action noise,
hesitation, approach paths and regrasps, like its multi-human "MH" data.

Franka Kitchen has its own joint-velocity script, :class:`KitchenDemonstrator`
(:mod:`uarrl.demonstrators.kitchen`), built from the sub-tasks to perform.
"""

from __future__ import annotations

from uarrl.demonstrators.base import MH_OPERATORS, PROFICIENT, Operator, ScriptedDemonstrator
from uarrl.demonstrators.can import CanDemonstrator
from uarrl.demonstrators.kitchen import KitchenDemonstrator
from uarrl.demonstrators.lift import LiftDemonstrator
from uarrl.demonstrators.square import SquareDemonstrator

DEMONSTRATORS = {"lift": LiftDemonstrator, "can": CanDemonstrator, "square": SquareDemonstrator}


def make_demonstrator(task: str, operator: Operator = PROFICIENT) -> ScriptedDemonstrator:
    if task not in DEMONSTRATORS:
        raise ValueError(f"no scripted demonstrator for {task!r}; "
                         f"available: {sorted(DEMONSTRATORS)}")
    return DEMONSTRATORS[task](operator)


__all__ = ["Operator", "PROFICIENT", "MH_OPERATORS", "make_demonstrator", "DEMONSTRATORS", "KitchenDemonstrator"]
