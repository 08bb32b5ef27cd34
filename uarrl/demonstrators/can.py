"""Can (PickPlaceCan): pick the can out of the left bin, drop it into its quarter of the right one."""

from __future__ import annotations

import numpy as np

from uarrl.demonstrators.base import CLOSE, GRIPPER_STEPS, OPEN, ScriptedDemonstrator, Waypoint

GRASP_HEIGHT = 0.015  # above the can's centre: lower, the fingertips hit the bin floor
CAN_TOP = 0.04 - GRASP_HEIGHT  # the can's top above the grasp point
CARRY_Z = 1.0  # can centre while carrying: its bottom (6 cm below) clears the bin walls (0.9)
RELEASE_Z = 0.9  # can centre when let go: 2 cm above resting on the bin floor
# Where the can goes down: near the quarter's inner corner (centre >= 4.3 cm from the dividers),
# as its far side is out of the arm's reach from the base at (-0.5, -0.1)
DROP_XY = np.array([0.165, 0.345])
DROP_SPREAD = 0.015  # how far from there operators other than the proficient one drop it


class CanDemonstrator(ScriptedDemonstrator):
    def plan(self, rng: np.random.Generator) -> list[Waypoint]:
        env, op = self.sim_env, self.operator
        can = env.obj_body_id[env.obj_to_use]
        spread = 0.0 if op.skill == "proficient" else DROP_SPREAD
        drop_xy = DROP_XY + rng.uniform(-spread, spread, 2)
        carry_z = CARRY_Z + rng.uniform(*op.carry_height)

        def grasp():
            return self.body_pos(can) + [0, 0, GRASP_HEIGHT]

        def start_yaw():  # the can is round: keep the fingers as they started
            return self.home_yaw

        def lifted():
            return np.r_[self.leg_start[:2], carry_z]

        def above_bin():
            return np.r_[drop_xy, carry_z]

        def release():
            return np.r_[drop_xy, RELEASE_Z]

        def clear():
            return self.leg_start + [0, 0, 0.1]

        return self.pick(grasp, start_yaw, rng, top=CAN_TOP, descent_timeout=40) + [
            Waypoint(lifted, CLOSE, tol=0.03, holding=True),
            Waypoint(self.carrying(can, above_bin), CLOSE, tol=0.02, holding=True),
            Waypoint(self.carrying(can, release), CLOSE, tol=0.015, timeout=40, holding=True),
            Waypoint(None, OPEN, hold=GRIPPER_STEPS // 2),
            Waypoint(clear, OPEN),
        ]
