"""robomimic's low-dim HDF5 datasets: write collected demonstrations, load real or written files.

The layout is robomimic's: group ``data`` (attrs ``total``, ``env_args``) holding ``demo_<i>``
groups with ``obs/<key>``, ``next_obs/<key>``, ``actions``, ``rewards``, ``dones``, ``states``
and attr ``num_samples``; ``mask/<filter key>`` lists demo names as bytes. Observations are
split into, and joined from, the keys of :func:`uarrl.envs.manipulation.obs_layout`, so a real
robomimic file and one written here load to the same flat arrays; a real file's other keys
(joint positions, velocities, ...) are ignored.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import h5py
import numpy as np

from uarrl.envs.manipulation import ACT_DIM, TASKS, env_args, obs_dim, obs_layout, split_obs
from uarrl.io import atomic_path, read_hdf5
from uarrl.utils import require_finite

DEMO_NAME = re.compile(r"demo_(\d+)")
STEP_FIELDS = ("actions", "rewards", "dones", "states")
# Loaded arrays take collect_demonstrations' dtypes; real robomimic files store float64
# observations and integer dones.
DTYPES = {"obs": np.float32, "next_obs": np.float32, "actions": np.float32,
          "rewards": np.float32, "dones": np.float32, "states": np.float64}


def write_robomimic(path: str | Path, task: str, demos: Mapping[str, np.ndarray],
                    masks: Mapping[str, Sequence[int]] | None = None,
                    extra_attrs: Mapping[str, object] | None = None,
                    demo_attrs: Mapping[str, Sequence] | None = None) -> None:
    """Write ``demos`` (the flat arrays of ``collect_demonstrations``) as a robomimic dataset.

    Rows of episode ``i`` become ``data/demo_i``. ``masks`` maps a filter key (``train``,
    ``valid``, ``better``, ...) to demo indices; ``extra_attrs`` go onto ``data``;
    ``demo_attrs`` maps an attribute name to one value per demo (e.g. ``{"operator": [...]}``).
    The file appears at ``path`` only once complete (written beside it, then renamed).
    """
    _check_task(task)
    arrays = _validated(task, demos)
    episode = arrays.pop("episode")
    n = int(episode[-1]) + 1
    masks = {name: np.asarray(list(idx)) for name, idx in (masks or {}).items()}
    extra_attrs, demo_attrs = dict(extra_attrs or {}), dict(demo_attrs or {})
    for name, idx in masks.items():
        if idx.size and (not np.issubdtype(idx.dtype, np.integer) or idx.min() < 0 or idx.max() >= n):
            raise ValueError(f"write_robomimic: masks[{name!r}] must hold demo indices in [0, {n}), got {idx.tolist()}")
    clash = sorted(set(extra_attrs) & {"total", "env_args"}) or sorted(set(demo_attrs) & {"num_samples"})
    if clash:
        raise ValueError(f"write_robomimic: attribute {clash[0]!r} is written by write_robomimic itself")
    for name, values in demo_attrs.items():
        if len(values) != n:
            raise ValueError(f"write_robomimic: demo_attrs[{name!r}] needs one value per demo ({n}), got {len(values)}")

    starts = [0, *(np.flatnonzero(np.diff(episode)) + 1), len(episode)]
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        data = f.create_group("data")
        data.attrs["total"] = len(episode)
        data.attrs["env_args"] = env_args(task)
        data.attrs.update(extra_attrs)
        for i, (lo, hi) in enumerate(zip(starts[:-1], starts[1:])):
            demo = data.create_group(f"demo_{i}")
            demo.attrs["num_samples"] = hi - lo
            demo.attrs.update({name: values[i] for name, values in demo_attrs.items()})
            for field in ("obs", "next_obs"):
                for key, part in split_obs(task, arrays[field][lo:hi]).items():
                    demo.create_dataset(f"{field}/{key}", data=part)
            for field in STEP_FIELDS:
                if field in arrays:
                    demo.create_dataset(field, data=arrays[field][lo:hi])
        for name, idx in masks.items():
            f.create_dataset(f"mask/{name}", data=np.array([f"demo_{i}" for i in idx], dtype="S"))


def load_robomimic(path: str | Path, task: str, filter_key: str | None = None) -> dict[str, np.ndarray]:
    """Load a robomimic low-dim dataset (real or written here) into flat arrays.

    Returns ``obs``, ``next_obs`` (``obs_layout(task)`` order), ``actions``, ``rewards``,
    ``dones``, ``episode`` (index into the loaded demos), ``states`` where the file has them,
    and ``demo_names``. Demos load in numeric order (``demo_2`` before ``demo_10``); with
    ``filter_key`` only those listed in ``mask/<filter_key>``.
    """
    _check_task(task)
    path = Path(path)
    with read_hdf5(path, "robomimic dataset") as f:
        data = f.get("data")
        if not isinstance(data, h5py.Group):
            raise ValueError(f"{path} has no 'data' group: not a robomimic dataset")
        _check_env(path, task, data.attrs.get("env_args"))
        names = sorted((k for k in data if DEMO_NAME.fullmatch(k)), key=lambda k: int(k[len("demo_"):]))
        if not names:
            raise ValueError(f"{path} holds no demos (no data/demo_<i> groups)")
        if filter_key is not None:
            names = _filtered(path, f, filter_key, names)
        demos = [_read_demo(path, task, data[name], name) for name in names]

    state_dims = [d["states"].shape[1:] if "states" in d else "no states" for d in demos]
    for name, dims in zip(names, state_dims):
        if dims != state_dims[0]:
            raise ValueError(f"{path}: demos disagree on states: {names[0]} has {state_dims[0]}, {name} has {dims}")
    out = {k: np.concatenate([d[k] for d in demos]).astype(DTYPES[k], copy=False) for k in demos[0]}
    out["episode"] = np.repeat(np.arange(len(demos)), [len(d["actions"]) for d in demos])
    out["demo_names"] = np.array(names)
    return out


def _check_task(task: str) -> None:
    if task not in TASKS:
        raise ValueError(f"unknown robomimic task {task!r}; available: {sorted(TASKS)}")


def _validated(task: str, demos: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The arrays to write, in the dtypes they load back with; one error for bad input."""
    missing = [k for k in ("obs", "next_obs", "actions", "rewards", "dones", "episode") if k not in demos]
    if missing:
        raise ValueError(f"write_robomimic: demos lacks {missing}")
    episode = np.asarray(demos["episode"])
    rows, dim = len(episode), obs_dim(task)
    if episode.ndim != 1 or rows == 0 or not np.issubdtype(episode.dtype, np.integer):
        raise ValueError(f"write_robomimic: episode must be a non-empty 1-D integer array, got {episode.dtype} {episode.shape}")
    # Each demo must be one block of rows, numbered 0, 1, ... in order, as collected.
    if episode[0] != 0 or not np.isin(np.diff(episode), (0, 1)).all():
        raise ValueError("write_robomimic: episode must number demos 0, 1, 2, ... in consecutive blocks of rows")
    shapes = {"obs": (rows, dim), "next_obs": (rows, dim), "actions": (rows, ACT_DIM),
              "rewards": (rows,), "dones": (rows,), "states": (rows, None)}
    arrays = {"episode": episode}
    for key, shape in shapes.items():
        if key not in demos:  # only states may be absent
            continue
        a = np.asarray(demos[key])
        if a.ndim != len(shape) or any(want not in (None, got) for want, got in zip(shape, a.shape)):
            want = str(shape).replace("None", "S")
            raise ValueError(f"write_robomimic: {key} has shape {a.shape}, expected {want} for {task}")
        arrays[key] = a.astype(DTYPES[key], copy=False)
    require_finite(arrays, "write_robomimic")
    if not np.isin(arrays["dones"], (0, 1)).all():
        raise ValueError("write_robomimic: dones must be 0 or 1")
    arrays["dones"] = arrays["dones"].astype(np.int64)  # robomimic stores integer dones
    return arrays


def _check_env(path: Path, task: str, raw) -> None:
    if raw is None:  # hand-made files may lack env_args; the per-key dims still guard the task
        return
    try:
        env_name = json.loads(raw)["env_name"]
    except (ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{path}: data.attrs['env_args'] is not robomimic's env_args JSON ({err})") from err
    if env_name != TASKS[task].env_name:
        owners = [t for t, spec in TASKS.items() if spec.env_name == env_name]
        of = f" (uarrl task {owners[0]!r})" if owners else ""
        raise ValueError(f"{path} holds a {env_name} dataset{of}, not {task} ({TASKS[task].env_name})")


def _filtered(path: Path, f: h5py.File, filter_key: str, names: list[str]) -> list[str]:
    masks = f.get("mask")
    available = sorted(masks) if isinstance(masks, h5py.Group) else []
    if filter_key not in available:
        raise ValueError(f"{path} has no filter key {filter_key!r}; available: {available}")
    listed = {n.decode() if isinstance(n, bytes) else str(n) for n in masks[filter_key][()]}
    unknown = sorted(listed - set(names))
    if unknown:
        raise ValueError(f"{path}: mask/{filter_key} lists demos not in data: {unknown}")
    if not listed:
        raise ValueError(f"{path}: mask/{filter_key} lists no demos")
    return [n for n in names if n in listed]


def _read_demo(path: Path, task: str, group: h5py.Group, name: str) -> dict[str, np.ndarray]:
    # Per dataset: the shape one step must have.
    steps = {f"{field}/{key}": (n,) for field in ("obs", "next_obs") for key, n in obs_layout(task)}
    steps |= {"actions": (ACT_DIM,), "rewards": (), "dones": ()}
    if "states" in group:
        steps["states"] = group["states"].shape[1:2]
    raw = {}
    for key, step in steps.items():
        ds = group.get(key)
        if not isinstance(ds, h5py.Dataset):
            raise ValueError(f"{path}: {name} has no {key} (needed for {task})")
        if ds.ndim == 0 or ds.shape[1:] != step:
            if key == "actions":
                hint = f"uarrl needs {ACT_DIM}-D actions (robosuite's OSC pose and gripper)"
            elif key.endswith("/object"):
                fits = [t for t, spec in TASKS.items() if spec.object_dim == ds.shape[-1]]
                hint = f"{task} expects {step[0]} object dims" + (f"; it fits {'/'.join(fits)}" if fits else "")
            else:
                hint = "expected (T" + "".join(f", {n}" for n in step) + ")"
            raise ValueError(f"{path}: {name}/{key} has shape {ds.shape}; {hint}")
        raw[key] = ds[()]
    require_finite(raw, f"{path}: {name}")
    lengths = {key: len(a) for key, a in raw.items()}
    if "num_samples" in group.attrs:
        lengths["num_samples"] = int(group.attrs["num_samples"])
    if len(set(lengths.values())) != 1:
        raise ValueError(f"{path}: {name} has inconsistent lengths {lengths}")
    out = {field: np.concatenate([raw[f"{field}/{key}"] for key, _ in obs_layout(task)], axis=1)
           for field in ("obs", "next_obs")}
    out |= {field: raw[field] for field in STEP_FIELDS if field in raw}
    return out
