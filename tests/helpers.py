"""Helpers shared by the tests (importable because pytest puts tests/ on sys.path)."""

import numpy as np

from uarrl.envs.manipulation import obs_dim


def synthetic(task, lengths, seed=0, states=True):
    """Flat demos as collect_demonstrations returns them; actions[:, 0] is the demo index."""
    rng = np.random.default_rng(seed)
    rows, dim = sum(lengths), obs_dim(task)
    episode = np.repeat(np.arange(len(lengths)), lengths)
    dones = np.zeros(rows, np.float32)
    dones[np.cumsum(lengths) - 1] = 1
    actions = rng.uniform(-1, 1, (rows, 7)).astype(np.float32)
    actions[:, 0] = episode
    demos = dict(obs=rng.normal(size=(rows, dim)).astype(np.float32), actions=actions,
                 rewards=dones.copy(), dones=dones,
                 next_obs=rng.normal(size=(rows, dim)).astype(np.float32), episode=episode,
                 success_rate=np.float64(1.0))
    if states:
        demos["states"] = rng.normal(size=(rows, 32))
    return demos
