"""Replay buffer of Algorithm 1: ``(s, a_c, a_b, r, s', a'_b, terminated)``.

``a_c`` is the executed (combined) action, ``a_b`` the base action sampled at ``s``. The next
base action ``a'_b`` enters the bootstrap target ``Q(s', a'_r + a'_b)`` (Eq. 9). It is the
base policy's own sample at ``s'`` drawn on the step after ``s`` during collection, i.e. the
base action that is then executed (or gated) at ``s'``. That sample carries the right
recurrent context for an RNN base policy (its hidden state after seeing ``s'`` in this
episode), which a sample drawn later from a replayed ``s'`` alone could not have. At a
time-out it is one extra sample at the final ``s'`` before the episode resets. After a success
``terminated`` is 1 and the target ignores ``a'_b``. ``last`` marks the transition that ended its
episode, by success or time-out (``terminated`` is only whether the target bootstraps there).
``u`` and ``next_u`` are the base policy's uncertainty U (Eq. 3) at s and s', stored for updates of the
gated policy (SACConfig.gated_target / gated_actor compare them with tau now); 0 where not measured.

With ``n_step`` > 1 a sample starting at row t sums the rewards of rows t ... t+m-1, m <= n,
stopping early at the end of its episode or at the newest row, and takes s', a'_b, U(s') and
``terminated`` of row t+m-1 (the n-step target of IBRL, RLPD and Rainbow).
"""

from __future__ import annotations

import numpy as np
import torch

FIELDS = ("obs", "a_c", "a_b", "reward", "next_obs", "next_a_b", "terminated", "last", "u", "next_u")


class ReplayBuffer:
    def __init__(self, obs_dim: int, act_dim: int, capacity: int, seed: int = 0):
        if capacity <= 0:
            raise ValueError(f"ReplayBuffer: capacity must be > 0, got {capacity}")
        self.obs_dim, self.act_dim, self.capacity = obs_dim, act_dim, int(capacity)
        shapes = {"obs": obs_dim, "a_c": act_dim, "a_b": act_dim, "next_obs": obs_dim,
                  "next_a_b": act_dim, "reward": None, "terminated": None, "last": None, "u": None, "next_u": None}
        self.data = {k: np.zeros((self.capacity,) + ((n,) if n else ()), np.float32)
                     for k, n in shapes.items()}
        self.ptr = 0
        self.size = 0
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return self.size

    def add(self, obs, a_c, a_b, reward, next_obs, next_a_b, terminated, last=None, u=0.0, next_u=0.0) -> None:
        """One transition; ``last`` (default: ``terminated``) says it ended its episode."""
        row = dict(obs=obs, a_c=a_c, a_b=a_b, reward=reward, next_obs=next_obs,
                   next_a_b=next_a_b, terminated=float(terminated),
                   last=float(terminated if last is None else last), u=u, next_u=next_u)
        for key, value in row.items():
            value = np.asarray(value, dtype=np.float32)
            expected = self.data[key].shape[1:]
            if value.shape != expected:
                raise ValueError(f"ReplayBuffer.add: {key} has shape {value.shape}, expected {expected}")
            if not np.isfinite(value).all():
                raise ValueError(f"ReplayBuffer.add: {key} contains NaN or inf")
            self.data[key][self.ptr] = value
        self.ptr = (self.ptr + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, device: torch.device | str = "cpu", n_step: int = 1,
               gamma: float = 1.0) -> dict[str, torch.Tensor]:
        """A uniform batch; with ``n_step`` > 1 its ``reward`` is the discounted sum over up to
        ``n_step`` rows and ``n`` says how many (the target discounts its bootstrap by gamma^n)."""
        if self.size == 0:
            raise ValueError("ReplayBuffer.sample: the buffer is empty")
        idx = self.rng.integers(0, self.size, size=batch_size)
        if n_step == 1:
            return {k: torch.as_tensor(v[idx], device=device) for k, v in self.data.items()}
        rows = (idx[:, None] + np.arange(n_step)) % self.capacity  # (B, n): t, t+1, ...
        stop = (self.data["last"][rows] > 0) | (rows == (self.ptr - 1) % self.capacity)
        n = np.where(stop.any(axis=1), stop.argmax(axis=1) + 1, n_step)  # rows t ... t+n-1 are summed
        summed = np.arange(n_step) < n[:, None]
        reward = (self.data["reward"][rows] * gamma ** np.arange(n_step) * summed).sum(axis=1)
        end = rows[np.arange(batch_size), n - 1]
        batch = {k: self.data[k][idx] for k in ("obs", "a_c", "a_b", "u")}
        batch.update({k: self.data[k][end] for k in ("next_obs", "next_a_b", "terminated", "last", "next_u")})
        batch.update(reward=reward.astype(np.float32), n=n.astype(np.float32))
        return {k: torch.as_tensor(v, device=device) for k, v in batch.items()}

    def state_dict(self) -> dict:
        return {
            "data": {k: v[: self.size].copy() for k, v in self.data.items()},
            "ptr": self.ptr,
            "capacity": self.capacity,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict) -> None:
        if state["capacity"] != self.capacity:
            raise ValueError(f"ReplayBuffer: saved capacity {state['capacity']} != {self.capacity}")
        for k, v in state["data"].items():
            if v.shape[1:] != self.data[k].shape[1:]:
                raise ValueError(f"ReplayBuffer: saved {k} has shape {v.shape[1:]}, expected {self.data[k].shape[1:]}")
            self.data[k][: len(v)] = v
        self.size = len(state["data"]["obs"])
        self.ptr = state["ptr"]
        self.rng.bit_generator.state = state["rng"]


def sample_mixed(online: ReplayBuffer, demos: ReplayBuffer | None, batch_size: int, demo_ratio: float,
                 device: torch.device | str = "cpu", n_step: int = 1, gamma: float = 1.0) -> dict[str, torch.Tensor]:
    """A batch of ``round(demo_ratio * batch_size)`` demonstration transitions after the online
    ones (RLPD's symmetric sampling at 0.5); only online ones when ``demos`` is None."""
    if demos is None:
        return online.sample(batch_size, device, n_step, gamma)
    k = round(demo_ratio * batch_size)
    parts = [online.sample(batch_size - k, device, n_step, gamma), demos.sample(k, device, n_step, gamma)]
    return {key: torch.cat([part[key] for part in parts]) for key in parts[0]}


def terminal_flag(terminated, truncated, cfg):
    """The ``terminated`` flag a transition is stored with (bools or boolean arrays). Success
    terminates (no bootstrap); a time-out only truncates, so it is not terminal, unless ``cfg``
    (SACConfig's fields) asks for the authors' episode ends: time-outs terminal, successes not."""
    return (terminated & cfg.success_terminal) | (truncated & cfg.timeout_terminal)


def demonstration_buffer(demos: dict[str, np.ndarray], base, success_terminal: bool = True,
                         seed: int = 0) -> ReplayBuffer:
    """The demonstrations as replay transitions ``(s, a_c, a_b, r, s', a'_b, terminated)``: a_c is the
    demonstrator's action, a_b and a'_b the base policy's samples along the demonstration (its
    recurrent state carried through each one, as in a rollout). A demonstration that ends with a
    reward ended in success: terminal, unless ``success_terminal`` is False (the authors' episode ends).

    ``demos`` holds robomimic's flat fields (``obs``, ``next_obs``, ``actions``, ``rewards``,
    ``episode``), e.g. the base policy's training data. For RLPD/IBRL-style sampling of half of
    each batch from demonstrations (:func:`uarrl.algorithm.learn` with ``demo_ratio``).
    """
    missing = [k for k in ("obs", "next_obs", "actions", "rewards", "episode") if k not in demos]
    if missing:
        raise ValueError(f"demonstration_buffer: the demonstrations lack {missing}")
    obs_dim, act_dim = demos["obs"].shape[1], demos["actions"].shape[1]
    if (obs_dim, act_dim) != (base.obs_dim, base.act_dim):
        raise ValueError(f"demonstration_buffer: demonstrations have (obs {obs_dim}, act {act_dim}), the base "
                         f"policy (obs {base.obs_dim}, act {base.act_dim})")
    buffer = ReplayBuffer(obs_dim, act_dim, len(demos["obs"]), seed=seed)
    for episode in np.unique(demos["episode"]):
        rows = np.flatnonzero(demos["episode"] == episode)
        base.reset()
        a_b = base.act(demos["obs"][rows[0]][None])[0]  # a_b ~ pi_b(s_0)
        for i, row in enumerate(rows):
            a_b_next = base.act(demos["next_obs"][row][None])[0]  # a'_b ~ pi_b(s_t+1) in context
            last = i == len(rows) - 1
            success = last and demos["rewards"][row] > 0
            buffer.add(demos["obs"][row], np.clip(demos["actions"][row], -1, 1), a_b, demos["rewards"][row],
                       demos["next_obs"][row], a_b_next, success and success_terminal, last)
            a_b = a_b_next  # within a demonstration s'_t is s_t+1
    return buffer


def returns_to_go(data: dict[str, np.ndarray], gamma: float,
                  success_terminal: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The discounted return G_t = r_t + gamma G_t+1 reached after each stored transition, and
    whether its episode ended in termination (success), for rows in collection order (a
    buffer's ``data`` before it wraps).

    An episode ends at a terminated row or where the next row does not start at this row's s'
    (a time-out). On a timed-out episode G_t is a lower bound: its rewards after the time limit
    were never collected. Used to check a critic's values against what actually happened.
    ``success_terminal=False`` reads a buffer stored with the authors' episode ends (SACConfig's
    flags: time-outs terminal, successes not): there a success is an unterminated end with a reward.
    """
    obs, next_obs, reward, terminated = (np.asarray(data[k]) for k in ("obs", "next_obs", "reward", "terminated"))
    n = len(obs)
    ends = np.ones(n, bool)
    ends[:-1] = (terminated[:-1] > 0) | np.any(next_obs[:-1] != obs[1:], axis=1)
    G, ended = np.zeros(n), np.zeros(n, bool)
    g, success = 0.0, False
    for t in range(n - 1, -1, -1):
        if ends[t]:
            g = 0.0
            success = bool(terminated[t] > 0) if success_terminal else bool(terminated[t] == 0 and reward[t] > 0)
        g = reward[t] + gamma * g
        G[t], ended[t] = g, success
    return G, ended
