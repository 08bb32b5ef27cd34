"""Demonstration datasets on disk: robomimic's low-dim HDF5 format (:mod:`uarrl.datasets.robomimic`)."""

from uarrl.datasets.robomimic import load_robomimic, write_robomimic

__all__ = ["load_robomimic", "write_robomimic"]
