"""PointGap: a 2-D sparse-reward task for tests and teaching, in plain numpy.

A point starts on the left of the unit square, must pass a narrow gap in a wall at x = 0 and
reach a goal disc on the right. Touching the wall ends the episode (a crash, reward 0);
reaching the goal ends it with reward 1; the horizon truncates it. Near the top and bottom
edges (|y| > ``wind_zone``) a crosswind pushes the point outward, away from the gap.

Demonstrators start near the middle (``start_y_range=0.4`` in :func:`make_demonstrations`),
so the windy edges are rarely covered: a policy cloned from them aims for the gap but never
learned to fight the wind, drifts into the wall and fails from the edge starts that the
residual learner sees (``start_y_range=0.9`` by default). That is where distance to the data is
large, so the uncertainty gate opens exactly where a correction is needed. ``drift`` pushes the
point down everywhere, a change of dynamics the demonstrations never saw, so the residual has
something to correct over the demonstrations too, where distance to data keeps a constant gate shut
(measured in notebook 10: at drift 0.03 the base still succeeds about half the time, since the drift
soon carries the point off the demonstrations, where every gate opens).

:func:`make_play` adds *play* (short wanderings in random directions from anywhere on the left, as
Franka Kitchen's partial and mixed datasets hold undirected play): it covers the windy edges with
states but not with competent actions, so there distance to the data is small. (Whether an
ensemble flags those states better is not shown yet: in issue 38's probe it did not.)
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit

from uarrl.demonstrations import collect_demonstrations

GOAL = np.array([0.7, 0.0], np.float32)
GOAL_RADIUS = 0.1
GAP_HALF_WIDTH = 0.15
WALL_HALF_THICKNESS = 0.02
STEP_SIZE = 0.1  # displacement per step at full action


class PointGapEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, start_y_range: float = 0.9, wind: float = 0.05, wind_zone: float = 0.4, drift: float = 0.0):
        self.start_y_range, self.wind, self.wind_zone, self.drift = start_y_range, wind, wind_zone, drift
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
        return np.array([0.0, (self.wind * np.sign(y) if abs(y) > self.wind_zone else 0.0) - self.drift], np.float32)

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


def draw(ax, wind_zone: float = 0.4) -> None:
    """Draw the task on a matplotlib axis: wall with its gap, goal disc, windy bands."""
    import matplotlib.patches as patches

    w, g = WALL_HALF_THICKNESS, GAP_HALF_WIDTH
    for y0, y1 in ((-1.0, -g), (g, 1.0)):
        ax.add_patch(patches.Rectangle((-w, y0), 2 * w, y1 - y0, color="0.2", zorder=3))
    for y0 in (wind_zone, -1.0):
        ax.add_patch(patches.Rectangle((-1, y0), 2, 1 - wind_zone, color="tab:blue", alpha=0.08, lw=0))
    ax.add_patch(patches.Circle(GOAL, GOAL_RADIUS, color="tab:green", alpha=0.6, zorder=3))
    ax.set(xlim=(-1, 1), ylim=(-1, 1), aspect="equal", xlabel="x", ylabel="y")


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


def make_demonstrations(num_episodes: int = 50, seed: int = 0, noise: float = 0.3,
                        start_y_range: float = 0.4, horizon: int = 50) -> dict[str, np.ndarray]:
    """Successful noisy demonstrations from starts near the middle (|y| <= start_y_range)."""
    env = TimeLimit(PointGapEnv(start_y_range=start_y_range), max_episode_steps=horizon)
    return collect_demonstrations(env, PointGapDemonstrator(noise=noise), num_episodes, seed=seed)


class PointGapPlayer:
    """Undirected play: each episode holds one random direction, with noise."""

    def __init__(self, noise: float = 0.3):
        self.noise = noise
        self.direction = np.zeros(2)

    def reset(self, env, rng: np.random.Generator) -> None:
        angle = rng.uniform(0.0, 2 * np.pi)
        self.direction = np.array([np.cos(angle), np.sin(angle)])

    def __call__(self, obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return np.clip(self.direction + self.noise * rng.standard_normal(2), -1.0, 1.0).astype(np.float32)


def make_play(num_episodes: int = 100, seed: int = 0, noise: float = 0.3, horizon: int = 10) -> dict[str, np.ndarray]:
    """Play episodes of ``horizon`` steps from starts over the whole left edge, kept whether or not they succeed."""
    env = TimeLimit(PointGapEnv(start_y_range=0.9), max_episode_steps=horizon)
    return collect_demonstrations(env, PointGapPlayer(noise=noise), num_episodes, seed=seed, successful_only=False)
