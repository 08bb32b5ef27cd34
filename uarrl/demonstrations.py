"""Collect demonstrations from a scripted demonstrator into flat arrays.

The arrays follow robomimic's per-step fields (obs, actions, rewards, dones, next_obs) plus
``episode`` (the demo index of each row), so any later format writer can consume them.
"""

from __future__ import annotations

import numpy as np

from uarrl.utils import progress_bar


def collect_demonstrations(env, demonstrator, num_episodes: int, seed: int = 0,
                           successful_only: bool = True, max_attempts: int | None = None,
                           progress: bool = False) -> dict[str, np.ndarray]:
    """Roll out ``demonstrator(obs, rng) -> action`` until ``num_episodes`` are kept.

    Episodes are seeded ``seed, seed + 1, ...``; a demonstrator with a ``reset(env, rng)``
    method is told about each new episode (scripted robosuite demonstrators read the
    simulator there). With ``successful_only`` failed attempts are dropped, as a human
    operator's failed demonstrations are. Returns the kept steps stacked (plus ``states``
    where the environment reports ``info["state"]``, as robosuite's does) and
    ``success_rate`` and ``attempts``: the fraction and number of all attempts made.
    """
    if num_episodes < 1:
        raise ValueError(f"collect_demonstrations: num_episodes must be >= 1, got {num_episodes}")
    max_attempts = max_attempts or 10 * num_episodes
    rng = np.random.default_rng(seed)
    rows = {k: [] for k in ("obs", "actions", "rewards", "dones", "next_obs", "states", "episode")}
    kept = attempts = successes = 0
    with progress_bar(total=num_episodes, desc="demonstrations", disable=not progress, mininterval=5.0) as bar:
        while kept < num_episodes:
            if attempts == max_attempts:
                raise RuntimeError(
                    f"collect_demonstrations: only {kept} of {num_episodes} demonstrations "
                    f"succeeded in {attempts} attempts"
                )
            obs, info = env.reset(seed=seed + attempts)
            if hasattr(demonstrator, "reset"):
                demonstrator.reset(env.unwrapped, rng)
            episode = {k: [] for k in rows if k != "episode"}
            success, done = False, False
            while not done:
                state = info.get("state")
                action = demonstrator(obs, rng)
                next_obs, reward, terminated, truncated, info = env.step(action)
                success = success or bool(info.get("success", False))
                done = terminated or truncated
                for k, v in zip(episode, (obs, action, reward, done, next_obs, state)):
                    episode[k].append(v)
                obs = next_obs
            attempts += 1
            successes += success
            if success or not successful_only:
                for k, v in episode.items():
                    rows[k] += v
                rows["episode"] += [kept] * len(episode["obs"])
                kept += 1
                bar.update()
    if rows["states"][0] is None:  # this environment reports no simulator state
        del rows["states"]
    dtypes = {"episode": np.int64, "states": np.float64}
    out = {k: np.asarray(v, dtypes.get(k, np.float32)) for k, v in rows.items()}
    out["success_rate"] = np.float64(successes / attempts)
    out["attempts"] = np.int64(attempts)
    return out
