"""Lift: grasp the cube from above and raise it (robosuite counts it lifted 4 cm up)."""

from __future__ import annotations

import numpy as np

from uarrl.demonstrators.base import CLOSE, ScriptedDemonstrator, Waypoint, nearest_angle

CUBE_HALF = 0.022  # half the cube's side
LIFT_HEIGHT = 0.1  # aimed above the grasp; success ends the episode well before


class LiftDemonstrator(ScriptedDemonstrator):
    def plan(self, rng: np.random.Generator) -> list[Waypoint]:
        cube = self.sim_env.cube_body_id

        def grasp():
            return self.body_pos(cube)

        def yaw():  # fingers across two faces; the cube looks the same every quarter turn
            return nearest_angle(self.body_yaw(cube), np.pi / 2, self.home_yaw)

        def lifted():
            return self.leg_start + [0, 0, LIFT_HEIGHT]

        return self.pick(grasp, yaw, rng, top=CUBE_HALF, descent_timeout=40) + [
            Waypoint(lifted, CLOSE, holding=True)]
