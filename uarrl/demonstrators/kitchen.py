"""A scripted Franka Kitchen demonstrator: one small routine per sub-task, on joint velocities.

``KitchenDemonstrator(elements)`` performs the listed sub-tasks in order (microwave, kettle,
light switch, slide cabinet, bottom burner); like the robosuite scripts it reads privileged
simulator state (handle sites, joint angles) and takes all its randomness from ``rng``.

:class:`ArmController` turns a hand target into the environment's joint-velocity action:
MuJoCo's Jacobian of the grasp point (``mujoco.mj_jac`` on the hand body) maps a Cartesian
velocity, a rotation that lines a hand axis up with the handle and a turn about that axis
toward the approach direction to joint velocities (damped least squares); the one joint
direction left over holds an arm posture. The action is then the joint velocity the
environment's servo needs: FrankaKitchen-v1 sets each position target to the current angle
plus ``2 * action * dt``, so holding a velocity against the arm's joint damping and gravity
takes ``(damping * qdot + bias force) / (2 * kp * dt) + qdot / 4`` (the last term: the joint
closes in on the target during the step).

Each routine starts from a ready posture (joint space) with the hand in front of its handle:
the arm's start posture, elbow behind the shoulder, cannot reach the microwave handle or the
far burner. The postures came from inverse kinematics on the pre-grasp poses, picked
collision-free and with joint-limit margin; the routine's Cartesian legs keep the arm on that
inverse-kinematics branch through the null-space posture.

Demonstrations differ through seeded waypoint variation (stand-off distances, grasp heights,
how far doors open and the kettle goes, speed) and correlated joint-velocity noise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterator

import mujoco
import numpy as np

OPEN, CLOSE = 1.0, -1.0  # finger velocity actions
GRIP_OFFSET = 0.02  # metres from the end_effector site to the fingers' grasp centre, along the approach
X, Y, Z = np.eye(3)
FINGER_STEPS = 6  # at most this many control steps (0.48 s) for the fingers to open or close
FINGERS_STILL = 0.01  # m/s: slower than this, the fingers have closed (or opened)
EMPTY_FINGERS = 0.01  # both finger joints below this: the hand closed on nothing
# Ready postures (arm joints 1-7): hand 8 cm in front of each handle, from inverse kinematics
READY = {
    "microwave": np.array([-1.103, -1.713, 2.011, -1.533, -1.11, 1.111, 2.847]),
    "kettle": np.array([2.027, 0.653, -0.501, -2.67, -1.56, 0.3, 1.683]),
    "light switch": np.array([1.558, -0.314, -0.805, -2.322, -2.197, 0.567, 2.195]),
    "slide cabinet": np.array([1.439, -0.838, -0.67, -1.972, -1.811, 0.734, 1.193]),
    "bottom burner": np.array([1.364, -0.308, -0.817, -2.23, -1.727, 0.955, 1.764]),
}
KETTLE_GOAL = np.array([-0.23, 0.75, 1.62])  # D4RL's kettle goal position (top left burner)
KNOB_PITCH = 0.4  # radians the hand points down at the burner knob: level, the wrist runs out of range


@dataclass(frozen=True)
class Style:
    """How the scripted operator moves: the defaults give clean, quick demonstrations."""

    speed: float = 0.6  # m/s hand speed in free space
    noise: float = 0.05  # rad/s std of the joint-velocity noise
    noise_corr: float = 0.8  # AR(1) correlation of that noise from step to step
    variation: float = 1.0  # scale of the per-episode waypoint variation (0: always the same)

    def __post_init__(self):
        if self.speed <= 0 or self.noise < 0 or not 0 <= self.noise_corr < 1 or self.variation < 0:
            raise ValueError(f"Style: need speed > 0, noise >= 0, 0 <= noise_corr < 1, variation >= 0; got {self}")


class ArmController:
    """Joint-velocity actions that bring the Franka's hand to a target (see the module doc)."""

    def __init__(self, env, rng: np.random.Generator, noise: float = 0.0, noise_corr: float = 0.0):
        self.m, self.d = env.model, env.data
        self.site = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
        self.hand = self.m.site_bodyid[self.site]
        # FrankaKitchen-v1 clips position targets to its own bounds too (joint 6: not below 0)
        bounds = env.sim.robot_env.robot_pos_bound[:7]
        self.lo = np.maximum(self.m.jnt_range[:7, 0], bounds[:, 0])
        self.hi = np.minimum(self.m.jnt_range[:7, 1], bounds[:, 1])
        self.kp = self.m.actuator_gainprm[:7, 0]
        self.damping = self.m.dof_damping[:7]
        self.dt = env.sim.robot_env.dt
        self.rng, self.noise_std, self.noise_corr = rng, noise, noise_corr
        self.noise = np.zeros(7)
        self.posture = self.d.qpos[:7].copy()
        self._jacp, self._jacr = np.zeros((3, self.m.nv)), np.zeros((3, self.m.nv))

    def axes(self) -> np.ndarray:
        """The hand frame's columns: x along a grasped bar, y the fingers' closing, z the approach."""
        return self.d.site_xmat[self.site].reshape(3, 3)

    def grip_point(self) -> np.ndarray:
        return self.d.site_xpos[self.site] + GRIP_OFFSET * self.axes()[:, 2]

    def action(self, qdot: np.ndarray, fingers: float) -> np.ndarray:
        """The action that moves the arm at joint velocity ``qdot`` (plus the operator's noise)."""
        innovation = self.rng.normal(0.0, self.noise_std * np.sqrt(1 - self.noise_corr**2), 7)
        self.noise = self.noise_corr * self.noise + innovation
        qdot = qdot + self.noise
        qdot *= min(1.0, 2.0 / max(np.abs(qdot).max(), 1e-9))  # 2 rad/s is a full action
        # the joint gains on the servo's target within the step: half a step's travel lost on average
        arm = (self.damping * qdot + self.d.qfrc_bias[:7]) / (2 * self.kp * self.dt) + qdot / 4
        return np.r_[np.clip(arm, -1.0, 1.0), fingers, fingers].astype(np.float32)

    def to_posture(self, q: np.ndarray, fingers: float, speed: float = 2.0) -> np.ndarray:
        qdot = 3.0 * (q - self.d.qpos[:7])
        qdot *= min(1.0, speed / max(np.abs(qdot).max(), 1e-9))
        return self.action(qdot, fingers)

    def to_pose(self, target: np.ndarray, align: tuple[int, np.ndarray], approach: np.ndarray,
                fingers: float, speed: float) -> np.ndarray:
        """Grasp point to ``target`` and hand axis ``align[0]`` along ``align[1]`` (either sign);
        about that axis the hand turns its approach axis toward ``approach``."""
        R = self.axes()
        axis, direction = R[:, align[0]], np.asarray(align[1], float)
        direction = direction if direction @ axis >= 0 else -direction
        point = self.grip_point()
        mujoco.mj_jac(self.m, self.d, self._jacp, self._jacr, point, self.hand)
        jacp, jacr = self._jacp[:, :7], self._jacr[:, :7]
        others = [R[:, i] for i in range(3) if i != align[0]]  # turning about these moves the axis
        v = 8.0 * (target - point)
        v *= min(1.0, speed / max(np.linalg.norm(v), 1e-9))
        w_align = 4.0 * np.cross(axis, direction)
        w_approach = 4.0 * np.cross(R[:, 2], approach)
        J = np.vstack([jacp, others[0] @ jacr, others[1] @ jacr, axis @ jacr])
        task = np.r_[v, others[0] @ w_align, others[1] @ w_align, axis @ w_approach]
        pinv = J.T @ np.linalg.inv(J @ J.T + 0.05**2 * np.eye(len(J)))
        q = self.d.qpos[:7]
        margin = np.minimum(q - self.lo, self.hi - q)  # keep 0.3 rad off the joint limits
        away = np.where(margin < 0.3, 3.0 * (0.3 - margin) * np.sign((self.lo + self.hi) / 2 - q), 0.0)
        # an exact projector: the damped inverse's would leak the posture pull into the task
        null = np.eye(7) - np.linalg.pinv(J, rcond=1e-3) @ J
        qdot = pinv @ task + null @ (0.5 * (self.posture - q) + away)
        return self.action(qdot, fingers)


class KitchenDemonstrator:
    """Performs ``elements`` (sub-task names) in order; an element it has no routine for is an error."""

    def __init__(self, elements, style: Style = Style()):
        unknown = sorted(set(elements) - set(READY))
        if unknown:
            raise ValueError(f"KitchenDemonstrator: no routine for {unknown}; available: {sorted(READY)}")
        self.elements, self.style = tuple(elements), style

    def reset(self, env, rng: np.random.Generator) -> None:
        """Start a new episode in ``env`` (a :class:`uarrl.envs.kitchen.KitchenEnv`)."""
        self.m, self.d, self.rng = env.model, env.data, rng
        self.arm = ArmController(env, rng, self.style.noise, self.style.noise_corr)
        self.speed = self.style.speed * self._vary(0.85, 1.15)
        self.fingers = OPEN
        self.ran: list[str] = []  # the elements whose routine has run to its end
        self.finished = False  # all routines run: from here on the hand holds still
        self.script = self._script()

    def __call__(self, obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return next(self.script)

    # ---- helpers the routines are built from
    def _vary(self, low: float, high: float) -> float:
        """A per-episode value in [low, high], shrunk toward the middle by ``style.variation``."""
        mid = (low + high) / 2
        return mid + self.style.variation * (self.rng.uniform(low, high) - mid)

    def _site(self, name: str) -> np.ndarray:
        return self.d.site_xpos[mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, name)].copy()

    def _joint(self, name: str) -> float:
        return float(self.d.qpos[self.m.jnt_qposadr[mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_JOINT, name)]])

    def _ready(self, element: str, timeout: int = 45) -> Iterator[np.ndarray]:
        """Joint-space move toward the element's ready posture, which the later legs then keep;
        near it the Cartesian legs take over."""
        self.arm.posture = READY[element]
        for _ in range(timeout):
            if np.abs(READY[element] - self.d.qpos[:7]).max() < 0.5:
                return
            yield self.arm.to_posture(READY[element], self.fingers)

    def _move(self, target: Callable[[], np.ndarray], align, approach, tol: float, timeout: int,
              speed: float | None = None, until: Callable[[], bool] | None = None,
              ramp: int = 1, holding: bool = False, angle_tol: float = np.pi) -> Iterator[np.ndarray]:
        """Steer the grasp point to ``target()`` (re-read every step) until within ``tol`` (and
        the approach within ``angle_tol`` radians), ``until()`` holds or ``timeout`` steps pass;
        the speed builds up over ``ramp`` steps.
        With ``holding`` the leg stops early if the fingers have closed on nothing; returns
        whether the hand still holds (always True otherwise)."""
        for k in range(timeout):
            if holding and self._hand_empty():
                return False
            goal = target()
            reached = (np.linalg.norm(goal - self.arm.grip_point()) < tol
                       and self.arm.axes()[:, 2] @ approach > np.cos(angle_tol))
            if until() if until is not None else reached:
                break
            pace = (speed or self.speed) * min(1.0, (k + 1) / ramp)
            yield self.arm.to_pose(goal, align, approach, self.fingers, pace)
        return not (holding and self._hand_empty())

    def _hand_empty(self) -> bool:
        return bool(np.all(self.d.qpos[7:9] < EMPTY_FINGERS))

    def _fingers(self, fingers: float, align, approach, at: np.ndarray | None = None) -> Iterator[np.ndarray]:
        """Open or close the fingers, the grasp point held at ``at`` (default: where it is),
        until they stop moving."""
        self.fingers = fingers
        at = self.arm.grip_point() if at is None else at
        for k in range(FINGER_STEPS):
            if k >= 2 and np.abs(self.d.qvel[7:9]).max() < FINGERS_STILL:
                return
            yield self.arm.to_pose(at, align, approach, fingers, self.speed)

    def _script(self) -> Iterator[np.ndarray]:
        for element in self.elements:
            yield from ROUTINES[element](self)
            self.ran.append(element)
        self.finished = True
        here = self.arm.grip_point()
        while True:  # all done: hold the hand still
            yield self.arm.to_pose(here, (0, self.arm.axes()[:, 0]), self.arm.axes()[:, 2], self.fingers, self.speed)

    # ---- one routine per sub-task
    def _microwave(self) -> Iterator[np.ndarray]:
        """Grasp the door's vertical handle and pull it round the hinge past the goal angle."""
        hinge_id = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_JOINT, "microwave")
        hinge = self.d.xanchor[hinge_id].copy()
        handle = self._site("microhandle_site")
        radius = np.linalg.norm((handle - hinge)[:2])
        heading0 = np.arctan2(*(handle - hinge)[1::-1]) - self._joint("microwave")
        height = handle[2] + self._vary(-0.04, 0.04)
        opened = self._vary(-0.8, -0.6)  # the goal is -0.75, complete below -0.45

        def handle_at(angle):
            heading = heading0 + angle
            return np.r_[hinge[:2] + radius * np.array([np.cos(heading), np.sin(heading)]), height]

        def normal():  # into the door, which faces the robot turned 0.3 rad to the right
            angle = 0.3 + self._joint("microwave")
            return np.array([-np.sin(angle), np.cos(angle), 0.0])

        standoff = self._vary(0.06, 0.1)
        yield from self._ready("microwave")
        yield from self._move(lambda: handle_at(0.0) - standoff * normal(), (0, Z), normal(), 0.02, 15)
        yield from self._move(lambda: handle_at(0.0), (0, Z), normal(), 0.01, 15, speed=0.3)
        yield from self._fingers(CLOSE, (0, Z), normal())
        # lead the door by 0.25 rad along its arc, gently: the handle is pulled along the fingers,
        # held by friction alone
        yield from self._move(lambda: handle_at(self._joint("microwave") - 0.25), (0, Z), normal(), 0.0, 40,
                              speed=0.4, ramp=4, until=lambda: self._joint("microwave") < opened)
        yield from self._fingers(OPEN, (0, Z), normal())
        back = self.arm.grip_point() - 0.08 * normal()
        yield from self._move(lambda: back, (0, Z), normal(), 0.04, 6)

    def _kettle(self) -> Iterator[np.ndarray]:
        """Grasp the handle from the front, lift, carry to the top left burner, set down, let go.

        The kettle hangs from one bar in weak fingers (20 N): the speed builds up slowly, or it
        swings about the handle. A missed grasp ends the routine."""
        body = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, "kettle")
        handle = self._site("kettle_site")
        lift = self._vary(0.05, 0.08)  # the base must clear the burner, or it drags and tips the kettle
        # short of the goal: the burner's far side is at the edge of the arm's reach
        goal = KETTLE_GOAL + np.r_[self._vary(-0.02, 0.02), self._vary(-0.08, -0.03), 0.0]
        standoff = self._vary(0.06, 0.1)

        def carrying(to):  # steer by the kettle, not the hand: absorbs how it hangs in the grip
            return lambda: self.arm.grip_point() + to - self.d.xpos[body]

        yield from self._ready("kettle")
        # the handle is thick (6.4 cm; the open fingertips leave ~5 mm either side): the hand
        # must come in level and at the handle's height, and hold it by its front half, clear
        # of the palm
        yield from self._move(lambda: handle - standoff * Y, (0, X), Y, 0.004, 20, angle_tol=0.03)
        grasp = handle - 0.01 * Y
        yield from self._move(lambda: grasp, (0, X), Y, 0.004, 15, speed=0.2, angle_tol=0.03)
        yield from self._fingers(CLOSE, (0, X), Y, at=grasp)
        held = yield from self._move(lambda: grasp + lift * Z, (0, X), Y, 0.01, 12, speed=0.2, holding=True)
        if held:
            held = yield from self._move(carrying(goal + lift * Z), (0, X), Y, 0.02, 35, speed=0.35, ramp=6,
                                         holding=True)
        if held:
            yield from self._move(carrying(goal + 0.005 * Z), (0, X), Y, 0.01, 15, speed=0.15)
        yield from self._fingers(OPEN, (0, X), Y)
        # centre the open fingers on the handle before backing off, or it wedges between them
        def on_handle():
            return self._site("kettle_site") - 0.01 * Y

        yield from self._move(on_handle, (0, X), Y, 0.004, 6, speed=0.1)
        back = on_handle() - 0.1 * Y
        yield from self._move(lambda: back, (0, X), Y, 0.03, 10)

    def _light_switch(self) -> Iterator[np.ndarray]:
        """Open fingers either side of the switch lever's tip, then sweep it to the left (-x)."""
        height = self._site("light_site")[2]
        swept = self._vary(-0.65, -0.55)  # the switch's goal is -0.69, complete below about -0.4
        standoff = self._vary(0.05, 0.08)

        def tip():  # light_site sits 3 cm behind the lever's front end: the fingertips' inner pads
            # push the lever there; the fingers' base blocks, deeper in, wedge under it
            return np.r_[self._site("light_site")[:2] - [0.0, 0.01], height]

        yield from self._ready("light switch")
        yield from self._fingers(OPEN, (0, Z), Y)
        yield from self._move(lambda: tip() - standoff * Y, (0, Z), Y, 0.01, 15)
        yield from self._move(tip, (0, Z), Y, 0.008, 12, speed=0.3)
        yield from self._move(lambda: tip() - 0.1 * X, (0, Z), Y, 0.0, 20,
                              speed=0.3, until=lambda: self._joint("light_switch") < swept)
        back = self.arm.grip_point() - 0.08 * Y
        yield from self._move(lambda: back, (0, Z), Y, 0.03, 10)

    def _slide_cabinet(self) -> Iterator[np.ndarray]:
        """Open fingers round the door's vertical handle, then push it to the right (+x)."""
        handle = self._site("slide_site")
        height = handle[2] + self._vary(-0.05, 0.05)
        opened = self._vary(0.22, 0.32)  # the goal is 0.37, complete above 0.07
        yield from self._ready("slide cabinet")
        yield from self._fingers(OPEN, (0, Z), Y)
        yield from self._move(lambda: np.r_[handle[0], handle[1] - 0.08, height], (0, Z), Y, 0.02, 15)
        yield from self._move(lambda: np.r_[handle[0], handle[1], height], (0, Z), Y, 0.01, 15, speed=0.3)
        yield from self._move(lambda: np.r_[handle[0] + opened + 0.05, handle[1], height], (0, Z), Y, 0.0, 30,
                              speed=0.35, until=lambda: self._joint("slide_cabinet") > opened)
        back = self.arm.grip_point() - 0.08 * Y
        yield from self._move(lambda: back, (0, Z), Y, 0.03, 10)

    def _bottom_burner(self) -> Iterator[np.ndarray]:
        """Grasp the bottom left burner's knob bar near its top and turn it: the hand rolls about
        the knob's axis and carries the grasp round the arc. (Held at the axis, the weak fingers
        (about 7 N on the 2.8 cm bar) just slip round it.)"""
        center = self._site("knob2_site")
        turned = self._vary(-1.1, -0.95)  # the goal is -0.88, complete between about -1.18 and -0.58
        axis = np.array([0.0, -1.0, 0.0])  # knob_Joint_2's axis: a negative angle tips the bar's top to +x

        def about_knob(v, angle):  # v turned with the knob (Rodrigues' formula)
            return v * np.cos(angle) + np.cross(axis, v) * np.sin(angle) + axis * (axis @ v) * (1 - np.cos(angle))

        approach0 = np.array([0.0, np.cos(KNOB_PITCH), -np.sin(KNOB_PITCH)])

        def grasp(angle):  # on the bar 3 cm above the axis, in its front half (deeper, the
            # fingertips hit the knob's base plate)
            return center + about_knob(0.03 * Z, angle) - 0.02 * approach0

        yield from self._ready("bottom burner")
        yield from self._move(lambda: grasp(0.0) - 0.07 * approach0, (1, X), approach0, 0.01, 15)
        yield from self._move(lambda: grasp(0.0), (1, X), approach0, 0.006, 15, speed=0.25)
        yield from self._fingers(CLOSE, (1, X), approach0, at=grasp(0.0))
        # the hand turns on a clock, not with the knob: the grip slips, the knob lags it by ~0.3 rad
        for k in range(30):
            if self._joint("knob_Joint_2") < turned:
                break
            hand = max(turned - 0.3, -0.08 * (k + 1))
            yield self.arm.to_pose(grasp(hand), (1, about_knob(X, hand)), about_knob(approach0, hand),
                                   self.fingers, 0.3)
        now = self._joint("knob_Joint_2")
        yield from self._fingers(OPEN, (1, about_knob(X, now)), about_knob(approach0, now))
        back = self.arm.grip_point() - 0.08 * about_knob(approach0, now)
        yield from self._move(lambda: back, (1, about_knob(X, now)), about_knob(approach0, now), 0.03, 10)


ROUTINES = {"microwave": KitchenDemonstrator._microwave, "kettle": KitchenDemonstrator._kettle,
            "light switch": KitchenDemonstrator._light_switch, "slide cabinet": KitchenDemonstrator._slide_cabinet,
            "bottom burner": KitchenDemonstrator._bottom_burner}
