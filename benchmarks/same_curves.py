"""Do two commits learn the same? Ours on Lift-GMM, a few seeds each, compared statistically.

    python benchmarks/same_curves.py [--against main] [--seeds 3] [--steps 20000] \
        [--eval-every 5000] [--out results/benchmarks/same_curves]

For a change that alters floating-point order (a kernel, a thread count), the same seed no longer
gives the same records, so "numbers did not move" becomes "the learning curves are the same
distribution". Each tree (this checkout, and ``--against`` checked out into a temporary worktree,
as ``bench_loop.py`` does) runs the seeds through :func:`uarrl.experiments.runs.run_experiments`,
as notebook 05 does, two side by side, in a child process whose ``uarrl`` is that tree's (both
trees at once: timing is not the point here). The
runs read the demonstrations, base policy and calibration of ``--root`` and write only into a
temporary layout; their CSVs are copied to ``--out/<commit>/``.

The comparison, per evaluation step: each tree's successes over all its seeds' episodes and
Fisher's exact test between the two; over the whole run: each run's mean success over the
evaluations after step 0, and Welch's t-test between the trees' runs. With 3 seeds x 20 episodes
only large differences can show: the test says whether the curves differ detectably, not that
they are equal, so the table also gives each tree's lowest and last evaluations.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from bench_loop import ROOT, checkouts, command_line, describe


def child(args) -> None:
    from uarrl.experiments.layout import Layout
    from uarrl.experiments.runs import RunSpec, run_experiments

    layout = Layout("paper", args.layout_root)
    specs = [RunSpec(base=args.base, seed=seed, condition=args.condition, total_steps=args.steps,
                     eval_every=args.eval_every, eval_episodes=args.eval_episodes,
                     checkpoint_every=args.eval_every, decay_rate=args.decay_rate)
             for seed in range(args.seeds)]
    run_experiments(specs, layout, workers=2, device=args.device, progress=False)


def layout_root(tmp: Path, root: Path) -> Path:
    """A layout whose inputs are ``root``'s (linked) and whose outputs stay in ``tmp``."""
    for part in ("data/paper", "runs/paper/base_policies", "results/paper/calibration"):
        (tmp / part).parent.mkdir(parents=True, exist_ok=True)
        (tmp / part).symlink_to((root / part).resolve(), target_is_directory=True)
    return tmp


def compare(frames: dict, episodes: int) -> tuple[list[dict], dict]:
    import numpy as np
    from scipy import stats

    (label_a, a), (label_b, b) = frames.items()
    rows = []
    for step in sorted(set(a["step"]) & set(b["step"])):
        at_a, at_b = a[a["step"] == step], b[b["step"] == step]
        wins_a, wins_b = (int(round((at["success_rate"] * episodes).sum())) for at in (at_a, at_b))
        n_a, n_b = episodes * len(at_a), episodes * len(at_b)
        p = stats.fisher_exact([[wins_a, n_a - wins_a], [wins_b, n_b - wins_b]]).pvalue
        rows.append({"step": int(step), f"success {label_a}": wins_a / n_a, f"success {label_b}": wins_b / n_b,
                     f"seeds {label_a}": at_a.sort_values("seed")["success_rate"].round(2).tolist(),
                     f"seeds {label_b}": at_b.sort_values("seed")["success_rate"].round(2).tolist(),
                     "fisher_p": round(float(p), 3)})

    def run_means(frame):
        later = frame[frame["step"] > 0]
        return later.groupby("seed")["success_rate"].mean()

    mean_a, mean_b = run_means(a), run_means(b)
    overall = {f"run means {label_a}": mean_a.round(3).tolist(), f"run means {label_b}": mean_b.round(3).tolist(),
               "difference": round(float(mean_a.mean() - mean_b.mean()), 3),
               "welch_p": round(float(stats.ttest_ind(mean_a, mean_b, equal_var=False).pvalue), 3),
               f"lowest {label_a}": float(a["success_rate"].min()), f"lowest {label_b}": float(b["success_rate"].min()),
               f"last {label_a}": float(np.mean(a[a["step"] == a["step"].max()]["success_rate"])),
               f"last {label_b}": float(np.mean(b[b["step"] == b["step"].max()]["success_rate"]))}
    return rows, overall


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--against", default="main", help="the commit to compare this checkout with")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--steps", type=int, default=20_000)
    p.add_argument("--eval-every", type=int, default=5_000)
    p.add_argument("--eval-episodes", type=int, default=20)
    p.add_argument("--decay-rate", type=float, default=200_000)
    p.add_argument("--base", default="lift-gmm")
    p.add_argument("--device", default="auto")
    p.add_argument("--root", type=Path, default=ROOT,
                   help="checkout whose data/, runs/ and results/ hold the demonstrations, base and calibration")
    p.add_argument("--out", type=Path, default=Path("results/benchmarks/same_curves"))
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--layout-root", type=Path, help=argparse.SUPPRESS)
    p.add_argument("--condition", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child:
        return child(args)

    import pandas as pd

    frames, commits = {}, {}
    with checkouts([args.against]) as trees, tempfile.TemporaryDirectory() as tmp:
        procs = {}
        for label, tree in trees:  # both trees at once: their 2 x seeds runs share the cores
            commits[label] = describe(tree)
            if list(commits.values()).count(commits[label]) > 1:
                raise SystemExit(f"same_curves: {args.against} is this checkout's commit; compare two commits")
            root = layout_root(Path(tmp) / f"tree{len(procs)}", args.root)
            cmd = [sys.executable, str(Path(__file__).resolve()), "--child", "--layout-root", str(root),
                   "--condition", "code-" + commits[label].split("+")[0], *sys.argv[1:]]
            print(f"{label} ({commits[label]}): {args.seeds} seeds x {args.steps} steps", flush=True)
            procs[label] = (root, subprocess.Popen(cmd, cwd=tree, env={**os.environ, "PYTHONPATH": str(tree)}))
        for label, (root, proc) in procs.items():
            if proc.wait():
                raise SystemExit(f"same_curves: the runs of {label} failed (rc {proc.returncode})")
            folder = args.out / commits[label]
            if folder.exists():
                shutil.rmtree(folder)
            shutil.copytree(next((root / "results" / "paper" / "runs").iterdir()), folder)
            frames[commits[label]] = pd.concat([pd.read_csv(f) for f in sorted(folder.glob("*.csv"))])
    rows, overall = compare(frames, args.eval_episodes)
    print(pd.DataFrame(rows).to_string(index=False))
    print(json.dumps(overall, indent=1))
    record = {"command": command_line(), "commits": commits, "settings": {k: getattr(args, k) for k in (
        "seeds", "steps", "eval_every", "eval_episodes", "decay_rate", "base", "device")},
        "per_step": rows, "overall": overall}
    tmp_out = args.out / "summary.json.tmp"
    tmp_out.write_text(json.dumps(record, indent=2) + "\n")
    tmp_out.replace(args.out / "summary.json")


if __name__ == "__main__":
    main()
