"""Episodes: one seeded episode of the base policy with or without the learner (:func:`play_episode`),
an evaluation over many (:func:`evaluate`), and the base policy's rollouts in worker processes
(:func:`rollouts`).

Episode i of stream k (0 training, 1 evaluation) resets with ``episode_seed(seed, k, i)``; :func:`rollouts`
also seeds torch with ``episode_seed(seed, 2, i)`` (the base policy's own sampling), so every episode's
outcome is the same whatever the number of worker processes. :func:`executed_action` is Eq. 5's decision,
used by the training loop and by every evaluation.
"""

from __future__ import annotations

import copy

import numpy as np
import torch

from uarrl.io import atomic_path
from uarrl.utils import map_jobs, progress_bar, torch_threads


def episode_seed(seed: int, stream: int, index: int) -> int:
    """A reset seed for episode ``index`` of ``stream`` (0 training, 1 evaluation)."""
    return int(np.random.SeedSequence([seed, stream, index]).generate_state(1)[0])


def start_episode(env, base, switch, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Reset env, base policy and switch (its metric may be stateful); return s_0 and a_b ~ pi_b(s_0)."""
    obs, _ = env.reset(seed=seed)
    base.reset()
    if switch is not None:
        switch.reset(seed)
    return obs, base.act(obs[None])[0]


def executed_action(agent, switch, obs: np.ndarray, a_b: np.ndarray, step: int,
                    deterministic: bool = False, burn_in: bool = False) -> tuple[np.ndarray, bool]:
    """``(a_c, learner_acted)`` for one state: the learner's action where the switch lets it act.

    ``agent=None`` plays the base policy alone; ``switch=None`` lets the learner act everywhere;
    ``burn_in`` executes a_b without asking the switch (the learner still proposes, so the random
    streams are those of a step after it). ``learner_acted`` is False when a_b was executed (also
    when the learner chose a_b itself).
    """
    if agent is None:
        return a_b, False
    a, from_base = agent.act(obs[None], a_b[None], deterministic)  # e.g. clip(a_b + a_r), Eq. 1
    if burn_in or (switch is not None and not switch(obs, step)):  # Eq. 5: base action where U(s) < tau
        return a_b, False
    return a[0], not from_base[0]


def play_episode(env, base, agent=None, switch=None, step: int = 0, seed: int = 0,
                 record_obs: bool = False) -> dict:
    """One episode reset with ``seed``: success, return, steps, base-action steps (and the states).

    The learner acts deterministically (the residual at its mean) where ``switch`` lets it at
    training step ``step`` (for ours: Eq. 5 with tau(step)); ``agent=None`` plays the base
    policy alone. With ``record_obs`` the visited states s_0 ... s_{T-1} come back as ``obs``.
    """
    obs, a_b = start_episode(env, base, switch, seed)
    done, success, ret, steps, base_steps, visited = False, False, 0.0, 0, 0, []
    while not done:
        if record_obs:
            visited.append(obs)
        a_c, learner_acted = executed_action(agent, switch, obs, a_b, step, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(a_c)
        success |= bool(info.get("success", False))
        ret += reward
        steps += 1
        base_steps += int(not learner_acted)
        done = terminated or truncated
        if not done:
            a_b = base.act(obs[None])[0]
    out = {"success": success, "return": ret, "steps": steps, "base_steps": base_steps}
    if record_obs:
        out["obs"] = np.asarray(visited, dtype=np.float32)
    return out


def evaluate(env, base, agent=None, switch=None, step: int = 0, episodes: int = 20,
             seed: int = 0) -> dict[str, float]:
    """Success rate, mean return and fraction of base actions over seeded episodes (see play_episode)."""
    results = [play_episode(env, base, agent, switch, step, episode_seed(seed, 1, ep)) for ep in range(episodes)]
    return {
        "success_rate": float(np.mean([r["success"] for r in results])),
        "return_mean": float(np.mean([r["return"] for r in results])),
        "base_action_fraction": sum(r["base_steps"] for r in results) / sum(r["steps"] for r in results),
    }


_worker: dict = {}  # inside a worker process: its env and policy


def _init_worker(task: str, policy, horizon: int | None) -> None:
    from uarrl.envs import make

    torch.set_num_threads(1)  # one core per worker process
    _worker.update(env=make(task, horizon), policy=policy)


def _play(job: tuple[int, int, bool]) -> dict:
    seed, index, record_obs = job
    torch.manual_seed(episode_seed(seed, 2, index))
    result = play_episode(_worker["env"], _worker["policy"], seed=episode_seed(seed, 1, index),
                          record_obs=record_obs)
    return dict(result, episode=index)


def rollouts(task: str, policy, episodes: int = 50, seed: int = 0, workers: int = 2,
             record_obs: bool = False, progress: bool = True, desc: str = "evaluation",
             horizon: int | None = None) -> list[dict]:
    """Play ``episodes`` seeded episodes of ``policy`` alone on ``task``, one record each.

    Each record has ``episode, success, return, steps, base_steps`` (and ``obs``, the visited
    states, with ``record_obs``). The policy is copied to the CPU for the workers; with
    ``workers=1`` the episodes run in this process. ``horizon`` (None: the task's own) cuts
    episodes short, for the smoke profile's plumbing checks.
    """
    if episodes < 1 or workers < 1:
        raise ValueError(f"rollouts needs episodes >= 1 and workers >= 1, got {episodes} and {workers}")
    policy = copy.deepcopy(policy).cpu().eval()
    jobs = [(seed, i, record_obs) for i in range(episodes)]
    bar = dict(desc=desc, disable=not progress, mininterval=5.0)
    if workers == 1:
        with torch_threads(torch.get_num_threads()):  # _init_worker sets one thread
            _init_worker(task, policy, horizon)
            try:  # _play reseeds torch per episode: fork, so the caller's generator goes on as with workers
                with torch.random.fork_rng(devices=[]):
                    return list(progress_bar(iterable=map(_play, jobs), total=episodes, **bar))
            finally:
                _worker.pop("env").close()
    return map_jobs(_play, jobs, workers, initializer=_init_worker, initargs=(task, policy, horizon), **bar)


def save_rollouts(path, records: list[dict]) -> None:
    """Write records with ``obs`` (from ``rollouts(record_obs=True)``) to one .npz file."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, obs=np.concatenate([r["obs"] for r in records]),
                            episode=np.concatenate([np.full(len(r["obs"]), r["episode"]) for r in records]),
                            success=np.array([r["success"] for r in records]),
                            steps=np.array([r["steps"] for r in records]))


def load_rollouts(path) -> list[dict]:
    """The records of :func:`save_rollouts`: ``episode, success, steps, obs`` each."""
    with np.load(path) as f:
        obs, episode, success, steps = f["obs"], f["episode"], f["success"], f["steps"]
    return [{"episode": i, "success": bool(s), "steps": int(n), "obs": obs[episode == i]}
            for i, (s, n) in enumerate(zip(success, steps))]
