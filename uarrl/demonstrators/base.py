"""Synthetic operators and the waypoint controller shared by the scripted demonstrators.

A task script turns the privileged simulator state into a list of :class:`Waypoint` s
(approach, grasp, carry, release); :class:`ScriptedDemonstrator` follows them with a
speed-limited proportional controller on the end effector's position and yaw, the gripper
pointing down. The :class:`Operator` decides *how* the waypoints are followed: how fast, how
shakily, with which pauses, along which approach path and whether a grasp is tried twice; an
operator who misses or drops the object starts the task over. With :data:`PROFICIENT` the
demonstrations are smooth and alike (robomimic's "proficient human"); the multi-human operators
make them slow, noisy and multi-modal (robomimic's "multi-human").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from robosuite.utils import transform_utils as T

from uarrl.envs.manipulation import split_obs

OPEN, CLOSE = -1.0, 1.0
ROT_GAIN = 2.0  # rotation action per radian of orientation error
YAW_TOL = 0.15  # radians: a waypoint's yaw counts as reached within this
WRIST_NOISE = 0.5  # rotation noise relative to translation noise: the wrist wobbles less
GRIPPER_STEPS = 10  # the fingers need ~8 control steps to close or open fully
EMPTY_GAP = 0.01  # metres between the fingertips below which the hand holds nothing


@dataclass(frozen=True)
class Operator:
    """A (synthetic) human at the controls: the defaults are a proficient one."""

    name: str
    skill: str  # "proficient", "better", "okay" or "worse"
    gain: float = 20.0  # translation action per metre of position error: how hard it homes in
    speed: float = 1.0  # largest translation action: cruise speed
    tremor: float = 0.0  # std of the motion actions' noise with the hand still
    noise_std: float = 0.0  # extra noise std at cruise speed, growing with the command
    noise_corr: float = 0.0  # AR(1) correlation of the noise: steadier hands drift, shaky ones jerk
    pause_prob: float = 0.0  # per-step probability of hesitating
    pause_steps: tuple[int, int] = (0, 0)  # range of a hesitation's length in steps
    approach_height: tuple[float, float] = (0.06, 0.06)  # hover height over the object's top
    approach_offset: float = 0.0  # largest sideways offset of the pre-grasp point: approach side
    carry_height: tuple[float, float] = (0.0, 0.0)  # extra clearance when carrying an object
    grasp_error: float = 0.0  # largest horizontal error in where the fingers close
    regrasp_prob: float = 0.0  # probability of opening after a grasp and grasping again

    def __post_init__(self):
        if self.skill not in ("proficient", "better", "okay", "worse"):
            raise ValueError(f"Operator {self.name}: unknown skill {self.skill!r}")


PROFICIENT = Operator("proficient", "proficient")

MH_OPERATORS = (
    Operator("better-1", "better", gain=18.0, speed=1.0, tremor=0.01, noise_std=0.08,
             noise_corr=0.8, pause_prob=0.005, pause_steps=(2, 5), approach_height=(0.04, 0.09),
             approach_offset=0.03, carry_height=(0.0, 0.03), grasp_error=0.003),
    Operator("better-2", "better", gain=17.0, speed=0.9, tremor=0.012, noise_std=0.1,
             noise_corr=0.8, pause_prob=0.005, pause_steps=(2, 6), approach_height=(0.06, 0.12),
             approach_offset=0.05, carry_height=(0.01, 0.04), grasp_error=0.003, regrasp_prob=0.05),
    Operator("okay-1", "okay", gain=16.0, speed=0.85, tremor=0.02, noise_std=0.15,
             noise_corr=0.7, pause_prob=0.01, pause_steps=(3, 8), approach_height=(0.03, 0.12),
             approach_offset=0.06, carry_height=(0.0, 0.05), grasp_error=0.005, regrasp_prob=0.15),
    Operator("okay-2", "okay", gain=15.0, speed=0.8, tremor=0.02, noise_std=0.17,
             noise_corr=0.7, pause_prob=0.01, pause_steps=(3, 10), approach_height=(0.08, 0.15),
             approach_offset=0.08, carry_height=(0.02, 0.06), grasp_error=0.006, regrasp_prob=0.2),
    Operator("worse-1", "worse", gain=14.0, speed=0.75, tremor=0.03, noise_std=0.24,
             noise_corr=0.6, pause_prob=0.015, pause_steps=(4, 12), approach_height=(0.03, 0.15),
             approach_offset=0.1, carry_height=(0.0, 0.06), grasp_error=0.008, regrasp_prob=0.3),
    Operator("worse-2", "worse", gain=13.0, speed=0.7, tremor=0.035, noise_std=0.26,
             noise_corr=0.5, pause_prob=0.015, pause_steps=(5, 15), approach_height=(0.05, 0.18),
             approach_offset=0.12, carry_height=(0.02, 0.08), grasp_error=0.01, regrasp_prob=0.35),
)


@dataclass(frozen=True)
class Waypoint:
    """One leg of a script: where the end effector goes and what the gripper does meanwhile."""

    target: Callable[[], np.ndarray] | None  # end-effector position, re-read every step as
    # objects move; None holds the position the leg started at
    gripper: float  # OPEN or CLOSE
    yaw: Callable[[], float] | None = None  # gripper yaw, read as the leg starts; None keeps it
    tol: float = 0.01  # metres: the position counts as reached within this
    hold: int = 0  # steps to stay once reached (fingers closing, an object settling)
    timeout: int | None = None  # moving steps after which the leg ends anyway (a floor in the way)
    holding: bool = False  # the object should be in the hand: if not, the operator starts over


def gripper_down(yaw: float) -> np.ndarray:
    """Rotation of the end effector pointing down with its fingers closing along ``yaw``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


def yaw_of(rotation: np.ndarray) -> float:
    """Heading of a rotation matrix's x axis in the horizontal plane."""
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))


def nearest_angle(angle: float, period: float, reference: float) -> float:
    """``angle + k * period`` closest to ``reference``: symmetric grasps need the least turning."""
    return angle + period * np.round((reference - angle) / period)


class ScriptedDemonstrator:
    """Follows a task's waypoints the way its operator would.

    Subclasses implement :meth:`plan`, building the episode's waypoints from the simulator
    when the episode starts; :meth:`pick` builds the approach-and-grasp legs they share.
    """

    def __init__(self, operator: Operator = PROFICIENT):
        self.operator = operator

    def plan(self, rng: np.random.Generator) -> list[Waypoint]:
        raise NotImplementedError

    # simulator read-outs the task scripts build their waypoints from
    def eef_pos(self) -> np.ndarray:
        return self.sim.data.site_xpos[self.eef_site].copy()

    def eef_rot(self) -> np.ndarray:
        return self.sim.data.site_xmat[self.eef_site].reshape(3, 3)

    def body_pos(self, body_id: int) -> np.ndarray:
        return self.sim.data.body_xpos[body_id].copy()

    def body_yaw(self, body_id: int) -> float:
        return yaw_of(self.sim.data.body_xmat[body_id].reshape(3, 3))

    def carrying(self, body_id: int, goal: Callable[[], np.ndarray]) -> Callable[[], np.ndarray]:
        """End-effector target that brings a grasped body to ``goal()``: steering by the body,
        not the hand, absorbs how it sits (and slips) between the fingers."""
        return lambda: self.eef_pos() + goal() - self.body_pos(body_id)

    def reset(self, env, rng: np.random.Generator) -> None:
        """Read the new episode's scene from ``env`` (a RobosuiteEnv) and plan it."""
        self.task, self.sim_env, self.sim = env.task, env.sim_env, env.sim_env.sim
        robot = env.sim_env.robots[0]
        self.eef_site = robot.eef_site_id["right"]
        base = self.sim.model.body_name2id(robot.robot_model.root_body)
        self.base_rot = self.sim.data.body_xmat[base].reshape(3, 3)  # the controller's frame
        self.home_yaw = yaw_of(self.eef_rot())
        self.yaw = self.home_yaw
        self.noise = np.zeros(6)
        self.pause_left = 0
        self.waypoints = self.plan(rng)
        self._start_leg(0)

    def _start_leg(self, index: int) -> None:
        self.leg, self.leg_steps, self.held = index, 0, 0
        self.leg_start = self.eef_pos()
        if index < len(self.waypoints) and self.waypoints[index].yaw is not None:
            self.yaw = self.waypoints[index].yaw()

    def pick(self, grasp: Callable[[], np.ndarray], yaw: Callable[[], float],
             rng: np.random.Generator, top: float,
             descent_timeout: int | None = None) -> list[Waypoint]:
        """Hover over ``grasp()``, come down onto the object (its top ``top`` above the grasp
        point) and close; some operators open and grasp once more.

        The operator picks the hover height and a sideways offset (the side the hand comes
        from) per episode, and misses the grasp point by up to ``grasp_error``. The last few
        centimetres are straight down, so no approach knocks the object over.
        """
        op = self.operator
        height = rng.uniform(*op.approach_height)
        side = rng.uniform(0, 2 * np.pi)
        offset = op.approach_offset * rng.uniform() * np.array([np.cos(side), np.sin(side), 0.0])
        miss = op.grasp_error * rng.uniform(-1, 1, 3) * [1, 1, 0]

        def aim():
            return grasp() + miss

        def hover():
            return aim() + offset + [0, 0, top + height]

        def over():
            return aim() + [0, 0, top + 0.015]

        legs = [Waypoint(hover, OPEN, yaw, tol=0.03),
                Waypoint(over, OPEN, tol=0.025),
                Waypoint(aim, OPEN, tol=0.008, timeout=descent_timeout),
                Waypoint(None, CLOSE, hold=GRIPPER_STEPS)]
        if rng.uniform() < op.regrasp_prob:  # unhappy with the grasp: let go, back off, again
            legs += [Waypoint(None, OPEN, hold=GRIPPER_STEPS),
                     Waypoint(over, OPEN, tol=0.025),
                     Waypoint(aim, OPEN, yaw, tol=0.008, timeout=descent_timeout),
                     Waypoint(None, CLOSE, hold=GRIPPER_STEPS)]
        return legs

    def _hand_empty(self, obs: np.ndarray) -> bool:
        left, right = split_obs(self.task, obs)["robot0_gripper_qpos"]
        return left - right < EMPTY_GAP

    def _leg_done(self, waypoint: Waypoint, error: np.ndarray, yaw_error: float) -> bool:
        if waypoint.timeout is not None and self.leg_steps >= waypoint.timeout:
            return True
        # a leg that holds still is about the gripper: it lasts its hold steps, wobble or not
        reached = np.linalg.norm(error) < waypoint.tol and abs(yaw_error) < YAW_TOL
        if waypoint.target is None or reached:
            self.held += 1
        return self.held > waypoint.hold

    def __call__(self, obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        op = self.operator
        eef, rot = self.eef_pos(), self.eef_rot()
        while True:  # a finished leg hands over in the same step
            if self.leg == len(self.waypoints):  # script over: stay put with the gripper as it is
                waypoint = Waypoint(None, self.waypoints[-1].gripper)
                target = self.leg_start
                break
            waypoint = self.waypoints[self.leg]
            if waypoint.holding and self._hand_empty(obs):  # missed or dropped it: start over
                self.waypoints = self.plan(rng)
                self._start_leg(0)
                continue
            target = self.leg_start if waypoint.target is None else waypoint.target()
            yaw_error = float(np.angle(np.exp(1j * (self.yaw - yaw_of(rot)))))
            if not self._leg_done(waypoint, target - eef, yaw_error):
                break
            self._start_leg(self.leg + 1)
        # errors in the controller's (base) frame, scaled to actions
        move = op.gain * self.base_rot.T @ (target - eef)
        move *= min(1.0, op.speed / max(np.linalg.norm(move), 1e-9))
        rot_error = T.quat2axisangle(T.mat2quat(gripper_down(self.yaw) @ rot.T))  # axis-angle
        turn = ROT_GAIN * self.base_rot.T @ rot_error
        turn *= min(1.0, op.speed / max(np.linalg.norm(turn), 1e-9))
        motion = np.concatenate([move, turn])
        if self.pause_left == 0 and rng.uniform() < op.pause_prob:
            self.pause_left = int(rng.integers(op.pause_steps[0], op.pause_steps[1] + 1))
        if self.pause_left > 0:  # hesitating: hands still, the leg's clock stopped
            self.pause_left -= 1
            motion[:] = 0.0
        else:
            self.leg_steps += 1
        if op.tremor > 0 or op.noise_std > 0:
            # motor noise grows with the command, as in human reaching: shaky in transit,
            # steady enough to land a grasp
            std = op.tremor + op.noise_std * np.linalg.norm(motion[:3]) / op.speed
            innovation = rng.normal(0.0, std * np.sqrt(1 - op.noise_corr**2), 6)
            innovation[3:] *= WRIST_NOISE
            self.noise = op.noise_corr * self.noise + innovation
            motion += self.noise
        return np.clip(np.append(motion, waypoint.gripper), -1.0, 1.0).astype(np.float32)
