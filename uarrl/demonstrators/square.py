"""Square (NutAssemblySquare): grasp the square nut by its handle, turn it square to the peg,
carry it above the peg and lower it over the peg."""

from __future__ import annotations

import numpy as np

from uarrl.demonstrators.base import (CLOSE, GRIPPER_STEPS, OPEN, ScriptedDemonstrator, Waypoint,
                                      nearest_angle, yaw_of)

NUT_HALF = 0.01  # half the nut's thickness
HANDLE_GRASP = 0.062  # metres from the nut's centre along its handle: clear of the ring
CARRY_Z = 1.0  # nut centre while carrying: 4 cm over the peg's top (0.95)
SEATED_Z = 0.83  # nut centre resting on the table; robosuite counts it on the peg below 0.87
INSERT_TOL = 0.005  # the hole leaves 6.7 mm around the peg when square to it
SEAT_STEP = 0.02  # the nut goes down the peg this far ahead of itself: slowly, kept centred
# Nut headings (handle direction) the nut is turned to: all but +x, which puts the hand at
# x = 0.29, beyond the arm's reach from its base at (-0.56, 0)
HANDLE_HEADINGS = (np.pi / 2, np.pi, -np.pi / 2)
MAX_WRIST_TURN = 2.0  # radians from the start yaw; the last joint starts 2.1 from its limit


class SquareDemonstrator(ScriptedDemonstrator):
    def plan(self, rng: np.random.Generator) -> list[Waypoint]:
        env, op = self.sim_env, self.operator
        nut = env.obj_body_id[env.nuts[env.nut_id].name]
        peg_xy = self.body_pos(env.peg1_body_id)[:2]
        carry_z = CARRY_Z + rng.uniform(*op.carry_height)

        def handle():  # the handle runs along the nut's x axis
            along = self.sim.data.body_xmat[nut].reshape(3, 3)[:, 0]
            return self.body_pos(nut) + HANDLE_GRASP * along

        def across_handle():  # fingers close across the bar; either way round grips it
            return nearest_angle(self.body_yaw(nut) + np.pi / 2, np.pi, self.home_yaw)

        def squared():
            """Gripper yaw that turns the held nut square to the peg with the least turning,
            the wrist kept within reach of its joint limit."""
            grip_yaw = nearest_angle(yaw_of(self.eef_rot()), 2 * np.pi, self.yaw)  # unwrapped
            turns = [nearest_angle(grip_yaw + heading - self.body_yaw(nut), 2 * np.pi, grip_yaw)
                     for heading in HANDLE_HEADINGS]
            safe = [yaw for yaw in turns if abs(yaw - self.home_yaw) < MAX_WRIST_TURN] or turns
            return min(safe, key=lambda yaw: abs(yaw - grip_yaw))

        def lifted():
            return np.r_[self.leg_start[:2], carry_z]

        def over_peg():
            return np.r_[peg_xy, carry_z]

        def seated():  # a small step down at a time, so centring the nut outweighs descending
            return np.r_[peg_xy, max(SEATED_Z, self.body_pos(nut)[2] - SEAT_STEP)]

        def clear():
            return self.leg_start + [0, 0, 0.08]

        return self.pick(handle, across_handle, rng, top=NUT_HALF, descent_timeout=40) + [
            Waypoint(lifted, CLOSE, squared, tol=0.03, holding=True),
            Waypoint(self.carrying(nut, over_peg), CLOSE, tol=INSERT_TOL, holding=True),
            Waypoint(self.carrying(nut, seated), CLOSE, tol=0.01, timeout=60, holding=True),
            Waypoint(None, OPEN, hold=GRIPPER_STEPS // 2),
            Waypoint(clear, OPEN),
        ]
