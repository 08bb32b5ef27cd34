"""Files that are either complete or absent: atomic writes, and loads that fail clearly."""

from __future__ import annotations

import glob
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import torch


@contextmanager
def atomic_path(path: str | Path, suffix: str = ".tmp"):
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success, remove it on error.

    Whatever was at ``path`` before stays intact until the new file is complete. Temporaries of
    ``path`` that a killed writer left (``.<name>.*<suffix>``) are removed first: a file has one
    writer at a time (a run holds a lock on its checkpoint, :func:`uarrl.algorithm.learn`).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    for stale in path.parent.glob(f".{glob.escape(path.name)}.*{suffix}"):
        stale.unlink(missing_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600 files; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: str | Path, obj) -> None:
    """``obj`` as indented JSON at ``path``, complete or not at all."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(obj, indent=2) + "\n")


def atomic_torch_save(obj, path: str | Path) -> None:
    """``torch.save`` that never leaves a half-written file, and writes the same bytes for the same
    object: given a path, torch names the zip's root folder after it (here a random temporary
    name), so equal weights saved twice got two SHA-256s; given a file object it writes "archive"."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        torch.save(obj, f)


def load_checkpoint(path: str | Path, expected_kind: str) -> dict:
    """Load a file written by :func:`atomic_torch_save` holding ``{"kind": expected_kind, ...}``."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint not found: {path}")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:  # truncated, garbage or from another program
        raise ValueError(f"checkpoint {path} is corrupt or not a torch file: {err}") from err
    if not isinstance(state, dict) or state.get("kind") != expected_kind:
        kind = state.get("kind") if isinstance(state, dict) else type(state).__name__
        raise ValueError(f"checkpoint {path} holds {kind!r}, expected a {expected_kind!r} checkpoint")
    return state


@contextmanager
def read_hdf5(path: str | Path, what: str):
    """Open ``path`` for reading as an HDF5 file holding ``what``; one clear error naming the file
    for a missing, non-HDF5, truncated or corrupt one (h5py's own OSError names neither)."""
    import h5py

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} not found: {path}")
    if not h5py.is_hdf5(path):
        raise ValueError(f"{path} is not an HDF5 file (expected a {what})")
    try:
        f = h5py.File(path, "r")
    except OSError as err:
        raise ValueError(f"{path}: cannot open the {what}: the HDF5 file is truncated or corrupt ({err})") from None
    with f:
        try:
            yield f
        except OSError as err:
            raise ValueError(f"{path}: cannot read the {what}: the HDF5 file is truncated or corrupt ({err})") from None
