"""Demonstration datasets on disk: robomimic's low-dim HDF5 format (:mod:`uarrl.datasets.robomimic`)
and, for Franka Kitchen, D4RL's and Minari's layouts (:mod:`uarrl.datasets.kitchen`)."""

from uarrl.datasets.d4rl import load_d4rl, write_d4rl
from uarrl.datasets.kitchen import load_kitchen
from uarrl.datasets.minari import load_minari, write_minari
from uarrl.datasets.robomimic import load_robomimic, write_robomimic

__all__ = ["load_robomimic", "write_robomimic", "load_kitchen", "load_d4rl", "write_d4rl", "load_minari",
           "write_minari"]
