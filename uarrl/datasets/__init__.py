"""Demonstration datasets on disk: robomimic's low-dim HDF5 format (:mod:`uarrl.datasets.robomimic`)
and, for Franka Kitchen, D4RL's and Minari's layouts (:mod:`uarrl.datasets.d4rl`, :mod:`uarrl.datasets.minari`;
their shared episodes and transitions: :mod:`uarrl.datasets.kitchen`), read by :func:`load_kitchen` either way."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from uarrl.datasets.d4rl import load_d4rl, write_d4rl
from uarrl.datasets.minari import MAIN_FILE, load_minari, write_minari
from uarrl.datasets.robomimic import load_robomimic, write_robomimic
from uarrl.io import read_hdf5


def load_kitchen(path: str | Path, task: str) -> dict[str, np.ndarray]:
    """Load a kitchen dataset in either layout: a Minari dataset (its directory, or its
    ``data/main_data.hdf5``) or a D4RL HDF5 file."""
    path = Path(path)
    if path.is_dir() or (path.is_file() and h5py.is_hdf5(path) and _has_episode_groups(path)):
        return load_minari(path, task)
    if not path.exists():
        raise FileNotFoundError(f"kitchen dataset not found: {path} (a D4RL .hdf5 file or a Minari "
                                f"directory with {MAIN_FILE})")
    return load_d4rl(path, task)


def _has_episode_groups(path: Path) -> bool:
    with read_hdf5(path, "kitchen dataset") as f:
        return any(k.startswith("episode_") for k in f)


__all__ = ["load_robomimic", "write_robomimic", "load_kitchen", "load_d4rl", "write_d4rl", "load_minari",
           "write_minari"]
