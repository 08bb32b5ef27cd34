"""PointGap: a 2-D sparse-reward task for tests and teaching, in plain numpy.

A point starts on the left of the unit square, must pass a narrow gap in a wall at x = 0 and
reach a goal disc on the right. Touching the wall ends the episode (a crash, reward 0);
reaching the goal ends it with reward 1; the horizon truncates it. Near the top and bottom
edges (|y| > ``wind_zone``) a crosswind pushes the point outward, away from the gap.

Demonstrators start near the middle (``start_y_range=0.4`` in :func:`make_demonstrations`),
so the windy edges are rarely covered: a policy cloned from them aims for the gap but never
learned to fight the wind, drifts into the wall and fails from the edge starts that the
residual learner sees (``start_y_range=0.9`` by default). That is where distance to the data is
large, so the uncertainty gate opens exactly where a correction is needed.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

GOAL = np.array([0.7, 0.0], np.float32)
GOAL_RADIUS = 0.1
GAP_HALF_WIDTH = 0.15
WALL_HALF_THICKNESS = 0.02
STEP_SIZE = 0.1  # displacement per step at full action


class PointGapEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, start_y_range: float = 0.9, wind: float = 0.05, wind_zone: float = 0.4):
        self.start_y_range, self.wind, self.wind_zone = start_y_range, wind, wind_zone
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.pos = np.zeros(2, np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        r = self.start_y_range
        self.pos = np.array([-0.8 + self.np_random.uniform(-0.1, 0.1), self.np_random.uniform(-r, r)],
                            np.float32)
        return self.pos.copy(), {}

    def wind_at(self, pos: np.ndarray) -> np.ndarray:
        y = pos[1]
        return np.array([0.0, self.wind * np.sign(y) if abs(y) > self.wind_zone else 0.0], np.float32)

    def step(self, action):
        action = np.clip(np.asarray(action, np.float32), -1.0, 1.0)
        if action.shape != (2,) or not np.isfinite(action).all():
            raise ValueError(f"PointGapEnv.step: expected a finite action of shape (2,), got {action}")
        new = np.clip(self.pos + STEP_SIZE * action + self.wind_at(self.pos), -1.0, 1.0)
        crash = crosses_wall(self.pos, new)
        self.pos = new.astype(np.float32)
        success = (not crash) and bool(np.linalg.norm(self.pos - GOAL) < GOAL_RADIUS)
        info = {"success": success, "crash": crash}
        return self.pos.copy(), float(success), bool(success or crash), False, info


def crosses_wall(p0: np.ndarray, p1: np.ndarray) -> bool:
    """Does the segment p0 -> p1 touch the wall band |x| <= w outside the gap |y| < g?"""
    (x0, y0), (x1, y1) = p0, p1
    w = WALL_HALF_THICKNESS
    if max(x0, x1) < -w or min(x0, x1) > w:
        return False
    if x0 == x1:  # moving vertically inside the band
        t0, t1 = 0.0, 1.0
    else:  # the parameter interval where x(t) lies in [-w, w]; y is linear, so check its ends
        ta, tb = (-w - x0) / (x1 - x0), (w - x0) / (x1 - x0)
        t0, t1 = max(0.0, min(ta, tb)), min(1.0, max(ta, tb))
    return max(abs(y0 + t0 * (y1 - y0)), abs(y0 + t1 * (y1 - y0))) >= GAP_HALF_WIDTH


class PointGapDemonstrator:
    """A scripted, noisy operator: escape the wind first, then aim through the gap, then home in."""

    def __init__(self, wind_zone: float = 0.4, noise: float = 0.3):
        self.wind_zone, self.noise = wind_zone, noise

    def __call__(self, obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        x, y = obs
        if abs(y) > self.wind_zone:
            action = np.array([0.2, -np.sign(y)])
        else:
            target = np.array([0.1, 0.0]) if x < 0.0 else GOAL
            direction = target - obs
            action = direction / max(np.linalg.norm(direction), 1e-6)
        return np.clip(action + self.noise * rng.standard_normal(2), -1.0, 1.0).astype(np.float32)
