"""A stage's parameters: its params file, the active budget profile's overrides, then the command line's.

A params file may hold a ``profiles:`` mapping, profile name -> overrides of its top-level values (merged
into nested mappings, as the command line's are). The active profile is ``profile`` in ``params/profile.yaml`` unless the overrides
name one. ``scripts/run_notebook.py`` (every DVC stage), the studies and the progress script read their
settings here, so a notebook and a script see the same values.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml

from uarrl.experiments.layout import PROFILES


def read_yaml(path: Path) -> dict:
    if not path.is_file():
        raise FileNotFoundError(f"params file not found: {path}")
    try:
        params = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as err:
        raise ValueError(f"params file {path} is not valid YAML: {err}") from None
    if not isinstance(params, dict):
        raise ValueError(f"params file {path} must hold a mapping of parameter names to values")
    return params


def merge(base: dict, overrides: dict) -> dict:
    """``base`` with ``overrides`` applied; nested mappings are merged, everything else replaced."""
    out = dict(base)
    for key, value in overrides.items():
        out[key] = merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def load_params(path: str | Path, overrides: list[list[str]], profile_file: str | Path) -> dict:
    """A stage's parameters: the file's values, its active profile's overrides, then ``overrides``
    (``[[name, YAML text], ...]``, as ``-p name value``; a mapping is merged like a profile's:
    ``-p run "{total_steps: 100}"`` changes that one setting of ``run``)."""
    path, profile_file = Path(path), Path(profile_file)
    params = read_yaml(path)
    cli = {name: yaml.safe_load(value) for name, value in overrides}
    profile = cli["profile"] if "profile" in cli else read_yaml(profile_file).get("profile")
    if profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r} (from {profile_file} or -p profile); choose one of "
                         f"{', '.join(PROFILES)}")
    profiles = params.pop("profiles", {}) or {}
    unknown = sorted(set(profiles) - set(PROFILES))
    if not isinstance(profiles, dict) or unknown:
        raise ValueError(f"params file {path}: `profiles` must map profile names ({', '.join(PROFILES)}) to "
                         f"overrides; unknown: {', '.join(map(str, unknown))}")
    params = merge(params, profiles.get(profile) or {})
    return {**merge(params, cli), "profile": profile}


def parse_run_params(parser: argparse.ArgumentParser, code: Path, root_help: str) -> tuple[argparse.Namespace, dict]:
    """A run script's arguments and notebook 05's parameters: adds ``--profile``, ``--root`` and ``-p`` to
    ``parser``, parses the command line and loads ``code``'s params/05_residual_rl.yaml with those overrides."""
    parser.add_argument("--profile", default=None, help="default: params/profile.yaml's")
    parser.add_argument("--root", type=Path, default=code, help=root_help)
    parser.add_argument("-p", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                        help="a parameter override, as run_notebook.py's -p (e.g. -p run \"{seeds: [0, 1]}\")")
    args = parser.parse_args()
    overrides = ([["profile", args.profile]] if args.profile else []) + args.p
    return args, load_params(code / "params/05_residual_rl.yaml", overrides, code / "params/profile.yaml")
