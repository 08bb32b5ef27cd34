"""Where a residual-RL run's time goes: one real run of ours on Lift, per part, side by side with
another commit.

    python benchmarks/bench_loop.py [--against main] [--modes alone pair] [--steps 11000] \
        [--sac utd_ratio=8 ...] [--out results/benchmarks/loop.json]

Each measured run is Algorithm 1 as notebook 05 runs it (:func:`uarrl.algorithm.learn` with the
parts of :func:`uarrl.experiments.runs.method_parts`): the paper profile's ``lift-gmm`` base
(GMM-RNN 2x400), distance to data on its training states, the calibrated U, SAC 256x256 at batch
256 and one update per env step, evaluation every 1e4 steps over 20 episodes, checkpoints every
1e4 steps. It runs in a child process whose ``uarrl`` is imported from the tree under test (this
checkout, or ``--against REF`` checked out into a temporary ``git worktree``), so two commits
are timed in one invocation, alternately, on the same machine state.

The child wraps the library's functions with timers (outermost call only: the env steps and
policy calls inside an evaluation count as evaluation) and times a window of ``--steps`` minus
``learning_starts`` steps that starts when the SAC updates start and ends at the last step. With
the defaults (11000 steps) that window holds exactly one evaluation and one checkpoint per 1e4
steps, as a long run does. Modes: ``alone`` (one run, started with every core as torch threads,
as a run outside a worker pool is; a tree whose ``learn`` picks its own thread count, as
``RunConfig.threads`` does, keeps it) and ``pair`` (two seeds side by side, one thread each, as
notebook 05 runs a cell). Per-core figures divide steps by the CPU time the process used (user
+ system, all threads) in the window.

Needs the paper profile's Lift demonstrations, ``lift-gmm`` and its calibration (README: the
three commands of "regenerate one base policy"). Results: JSON with each tree's commit, the
settings and the table; the table is printed as Markdown.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# (part, module, owner, attribute): what the child times. The owner is a class (its method is
# wrapped for every instance, also deep copies) or None (a module-level function).
PARTS = [
    ("env step", "uarrl.envs.manipulation", "RobosuiteEnv", "step"),
    ("env reset", "uarrl.envs.manipulation", "RobosuiteEnv", "reset"),
    ("base action a_b, a'_b", "uarrl.policies.base", "BasePolicy", "act"),
    ("uncertainty U(s)", "uarrl.uncertainty", "DistanceToData", "__call__"),
    ("residual action a_r", "uarrl.agent", "ResidualSAC", "act"),
    ("SAC update", "uarrl.agent", "ResidualSAC", "update"),
    ("replay sampling", "uarrl.buffer", "ReplayBuffer", "sample"),
    ("replay add", "uarrl.buffer", "ReplayBuffer", "add"),
    ("evaluation", "uarrl.algorithm", None, "evaluate"),
    ("checkpoint", "uarrl.algorithm", None, "save_run"),
]
OTHER = "everything else"


# ---------------------------------------------------------------- child: one timed run

class Timers:
    """Seconds per part, counting only the outermost timed call in progress."""

    def __init__(self):
        self.seconds = {name: 0.0 for name, *_ in PARTS}
        self.busy = False

    def wrap(self, name, fn):
        def timed(*args, **kwargs):
            if self.busy:
                return fn(*args, **kwargs)
            self.busy = True
            start = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[name] += time.perf_counter() - start
                self.busy = False
        return timed

    def install(self):
        import importlib

        for name, module, owner, attr in PARTS:
            target = importlib.import_module(module)
            target = getattr(target, owner) if owner else target
            setattr(target, attr, self.wrap(name, getattr(target, attr)))


class StepClock:
    """Stands in for the loop's progress bar: it sees every env step, so it opens the timed
    window at step ``start`` (the first update) and closes it at step ``stop`` (the last)."""

    def __init__(self, timers: Timers, start: int, stop: int):
        self.timers, self.start, self.stop, self.step = timers, start, stop, 0
        self.window = {}

    def update(self, n: int = 1):
        self.step += n
        if self.step in (self.start, self.stop):
            usage = resource.getrusage(resource.RUSAGE_SELF)
            mark = {"wall": time.perf_counter(), "cpu": usage.ru_utime + usage.ru_stime,
                    "parts": dict(self.timers.seconds)}
            self.window["start" if self.step == self.start else "stop"] = mark

    def set_postfix(self, *args, **kwargs):
        pass

    def close(self):
        pass


def child(args) -> None:
    import torch

    import uarrl
    import uarrl.algorithm as algorithm
    from uarrl.algorithm import RunConfig, learn
    from uarrl.envs import make
    from uarrl.experiments.base_policies import BasePolicySpec
    from uarrl.experiments.layout import Layout
    from uarrl.experiments.runs import RunSpec, method_parts
    from uarrl.policies import load_policy

    torch.set_num_threads(args.threads)
    layout = Layout("paper", args.root)
    base = load_policy(layout.base_policies / f"{args.base}.pt")
    base_spec = BasePolicySpec(**base.metadata["spec"])
    sac = dict(kv.split("=", 1) for kv in args.sac)
    sac = {k: json.loads(v) for k, v in sac.items()}
    spec = RunSpec(base=args.base, seed=args.seed, total_steps=args.steps, eval_every=args.eval_every,
                   eval_episodes=args.eval_episodes, decay_rate=200_000, sac=sac)
    make_agent, switch = method_parts(spec, base, base_spec, layout, args.device)
    timers = Timers()
    timers.install()
    with tempfile.TemporaryDirectory() as tmp:
        cfg = RunConfig(total_steps=args.steps, eval_every=args.eval_every, eval_episodes=args.eval_episodes,
                        seed=args.seed, checkpoint_path=str(Path(tmp) / "run.pt"),
                        checkpoint_every=args.checkpoint_every, progress=False)
        learning_starts = make_agent(base.obs_dim, base.act_dim).cfg.learning_starts
        clock = StepClock(timers, learning_starts, args.steps)
        algorithm.progress_bar = lambda **kwargs: clock
        learn(make(base_spec.task), make(base_spec.task), base, make_agent, switch, cfg, resume=False)
    start, stop = clock.window["start"], clock.window["stop"]
    steps = args.steps - learning_starts
    wall = stop["wall"] - start["wall"]
    ms = {name: 1e3 * (stop["parts"][name] - start["parts"][name]) / steps for name in timers.seconds}
    ms[OTHER] = 1e3 * wall / steps - sum(ms.values())
    json.dump({"uarrl": str(Path(uarrl.__file__).parent), "steps": steps, "wall_s": wall,
               "cpu_s": stop["cpu"] - start["cpu"], "ms_per_step": ms}, sys.stdout)


# ---------------------------------------------------------------- parent: trees x modes

def git(*args, cwd=ROOT) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout.strip()


def describe(tree: Path) -> str:
    commit = git("rev-parse", "--short", "HEAD", cwd=tree)
    dirty = git("status", "--porcelain", "--untracked-files=no", cwd=tree)
    return commit + ("+uncommitted" if dirty else "")


@contextlib.contextmanager
def checkouts(refs: list[str]):
    """``[(label, path)]``: this checkout, then each ref checked out into a temporary worktree
    (removed afterwards), for child processes that import ``uarrl`` from ``path``."""
    with tempfile.TemporaryDirectory() as tmp:
        trees = [("this checkout", ROOT)]
        try:
            for ref in refs:
                path = Path(tmp) / f"tree{len(trees)}"
                git("worktree", "add", "--detach", str(path), ref)
                trees.append((ref, path))
            yield trees
        finally:
            for _, path in trees[1:]:
                git("worktree", "remove", "--force", str(path))


def command_line() -> str:
    """This invocation as a reader would type it: no path of this machine (``--root``'s value)."""
    argv, shown = sys.argv[1:], []
    for i, arg in enumerate(argv):
        if arg != "--root" and (i == 0 or argv[i - 1] != "--root"):
            shown.append(arg)
    return " ".join(["python", f"benchmarks/{Path(sys.argv[0]).name}", *shown])


def measure(tree: Path, runs: int, args) -> list[dict]:
    """``runs`` children side by side on ``tree``; their JSON reports."""
    threads = max(1, (os.cpu_count() or 1) // runs)
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", "--root", str(args.root.resolve()),
           "--threads", str(threads), "--steps", str(args.steps), "--eval-every", str(args.eval_every),
           "--eval-episodes", str(args.eval_episodes), "--checkpoint-every", str(args.checkpoint_every),
           "--base", args.base, "--device", args.device, "--sac", *args.sac]
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": str(threads)}
    procs = [subprocess.Popen(cmd + ["--seed", str(seed)], cwd=tree, env=env, stdout=subprocess.PIPE, text=True)
             for seed in range(runs)]
    reports = []
    for proc in procs:
        out, _ = proc.communicate()
        if proc.returncode:
            raise SystemExit(f"bench_loop: a child run on {tree} failed (rc {proc.returncode})")
        reports.append(json.loads(out))
    if any(Path(r["uarrl"]).resolve() != (tree / "uarrl").resolve() for r in reports):
        raise SystemExit(f"bench_loop: the child imported uarrl from {reports[0]['uarrl']}, not {tree}")
    return reports


def summarise(reports: list[dict]) -> dict:
    steps = sum(r["steps"] for r in reports)
    parts = {name: sum(r["ms_per_step"][name] for r in reports) / len(reports) for name in reports[0]["ms_per_step"]}
    return {"runs": len(reports), "steps_per_s": sum(r["steps"] / r["wall_s"] for r in reports),
            "steps_per_cpu_s": steps / sum(r["cpu_s"] for r in reports),
            "ms_per_step": parts, "per_run": [{k: r[k] for k in ("steps", "wall_s", "cpu_s")} for r in reports]}


def table(results: list[dict]) -> str:
    labels = [f"{r['tree']} {r['mode']}" for r in results]
    lines = ["| part (ms per env step) | " + " | ".join(labels) + " |", "|---" * (len(labels) + 1) + "|"]
    for name in results[0]["ms_per_step"]:
        lines.append(f"| {name} | " + " | ".join(f"{r['ms_per_step'][name]:.2f}" for r in results) + " |")
    lines.append("| **total (wall)** | " + " | ".join(f"{sum(r['ms_per_step'].values()):.2f}" for r in results) + " |")
    lines.append("| env steps/s (all runs) | " + " | ".join(f"{r['steps_per_s']:.1f}" for r in results) + " |")
    lines.append("| env steps per CPU-second | " + " | ".join(f"{r['steps_per_cpu_s']:.1f}" for r in results) + " |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--against", nargs="*", default=[], help="commits to time beside this checkout, e.g. main")
    p.add_argument("--modes", nargs="+", default=["alone", "pair"], choices=["alone", "pair"])
    p.add_argument("--steps", type=int, default=11_000)
    p.add_argument("--eval-every", type=int, default=10_000)
    p.add_argument("--eval-episodes", type=int, default=20)
    p.add_argument("--checkpoint-every", type=int, default=10_000)
    p.add_argument("--base", default="lift-gmm")
    p.add_argument("--device", default="auto")
    p.add_argument("--sac", nargs="*", default=[], help="SACConfig overrides as key=json, e.g. utd_ratio=8")
    p.add_argument("--out", type=Path, default=None, help="JSON to write (default: print only)")
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--root", type=Path, default=ROOT,
                   help="checkout whose data/, runs/ and results/ hold the demonstrations, base and calibration")
    # child-only arguments
    p.add_argument("--threads", type=int, default=1, help=argparse.SUPPRESS)
    p.add_argument("--seed", type=int, default=0, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child:
        return child(args)

    results = []
    with checkouts(args.against) as trees:
        labels = {label: describe(path) for label, path in trees}
        for mode in args.modes:
            for label, path in trees:
                started = time.perf_counter()
                reports = measure(path, 1 if mode == "alone" else 2, args)
                results.append({"tree": label, "commit": labels[label], "mode": mode, **summarise(reports)})
                print(f"{label} ({labels[label]}) {mode}: {results[-1]['steps_per_s']:.1f} env steps/s, "
                      f"{results[-1]['steps_per_cpu_s']:.1f} per CPU-second "
                      f"({time.perf_counter() - started:.0f} s)", flush=True)
    print(table(results))
    for mode in args.modes:
        rows = [r for r in results if r["mode"] == mode]
        for r in rows[1:]:
            print(f"{mode}: this checkout / {r['tree']}: {rows[0]['steps_per_s'] / r['steps_per_s']:.2f}x env steps/s, "
                  f"{rows[0]['steps_per_cpu_s'] / r['steps_per_cpu_s']:.2f}x per CPU-second")
    if args.out:
        settings = {k: getattr(args, k) for k in ("steps", "eval_every", "eval_episodes", "checkpoint_every",
                                                   "base", "device", "sac")}
        import torch

        record = {"command": command_line(), "settings": settings,
                  "machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                              "torch": torch.__version__},
                  "results": results}
        args.out.parent.mkdir(parents=True, exist_ok=True)
        tmp_out = args.out.with_suffix(".tmp")
        tmp_out.write_text(json.dumps(record, indent=2) + "\n")
        tmp_out.replace(args.out)


if __name__ == "__main__":
    main()
