"""Write docs/performance.md from the benchmark records in results/benchmarks/.

    python benchmarks/performance_report.py

Every table is generated from a JSON record that holds its own command and settings
(``bench_loop.py``, ``bench_updates.py``, ``bench_distance.py``, ``same_curves.py``); the prose
around them is this file's. A record that is missing is named in the page, not skipped silently.
"""

from __future__ import annotations

import json
from pathlib import Path

from bench_loop import table

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results" / "benchmarks"


def load(name: str) -> dict | None:
    path = RESULTS / name
    return json.loads(path.read_text()) if path.is_file() else None


def missing(name: str) -> str:
    return f"*No record `results/benchmarks/{name}` yet: run the command above.*\n"


def loop_section() -> str:
    record = load("loop.json")
    out = ["## Where a run's time goes\n",
           "One real run of ours on Lift (GMM-RNN base 2x400, distance to data, SAC 256x256, batch 256, UTD 1, "
           "evaluation and checkpoint every 1e4 steps, 20 episodes), timed per part over the steps after the "
           "first update; this checkout beside the commit before the speed work, in one invocation.\n"]
    if record is None:
        return "\n".join(out + [missing("loop.json")])
    out += [f"`{record['command']}` ({record['machine']['cpus']} cores, torch {record['machine']['torch']})\n",
            table(record["results"]), ""]
    for mode in ("alone", "pair"):
        rows = [r for r in record["results"] if r["mode"] == mode]
        for r in rows[1:]:
            out.append(f"- {mode}: {rows[0]['commit']} / {r['commit']} = "
                       f"**{rows[0]['steps_per_s'] / r['steps_per_s']:.2f}x** env steps/s, "
                       f"**{rows[0]['steps_per_cpu_s'] / r['steps_per_cpu_s']:.2f}x** env steps per CPU-second")
    out += ["", "How to read it: `alone` is one run started with both cores as torch threads (the old code used "
            "them, burning about 1.7 cores; the new one takes `RunConfig.threads` = 1), `pair` two seeds side by "
            "side with one thread each, as notebook 05 runs a cell. Per CPU-second the lone run doubled: the "
            "second thread bought nothing inside the loop (the old code's update took longer on two threads "
            "alone than on one thread in the pair), and the base action, now on ATen's LSTM kernel, halved. In "
            "the pair the gain is only the base action and the malloc setting: what is left is the SAC update, "
            "bound by its 256x256 matrix multiplies at about the core's peak (`bench_updates.py`), and the "
            "robosuite step (its controller runs in Python 25 times per step), so twice the steps per "
            "core-second there needs a cheaper update (fewer or smaller matrix multiplies) or environment. "
            "Checkpoints cost under 0.01 ms per step: the buffer is saved only as far as it is filled."]
    return "\n".join(out) + "\n"


def recipe_section() -> str:
    out = ["## The authors' full update recipe\n",
           "8 critic updates and 2 actor updates per env step, 10 critics with the target's minimum over a random "
           "2, timed after the burn-in (the window starts at the first update), two runs side by side on the 2 "
           "cores:\n", "| batch | env steps/s (both runs) | SAC update ms per env step (per run) | command |",
           "|---|---|---|---|"]
    for batch in (256, 64):
        record = load(f"loop_recipe_b{batch}.json")
        if record is None:
            out.append(f"| {batch} | | | {missing(f'loop_recipe_b{batch}.json').strip()} |")
            continue
        r = record["results"][0]
        out.append(f"| {batch} | {r['steps_per_s']:.2f} | {r['ms_per_step']['SAC update']:.0f} | "
                   f"`{record['command']}` |")
    return "\n".join(out) + "\n"


def updates_section() -> str:
    record = load("updates.json")
    out = ["## One update: 10 critics against 2\n"]
    if record is None:
        return "\n".join(out + [missing("updates.json")])
    out += ["| threads | batch | 2 critics, updates/s | 10 critics (target min over 2), updates/s | cost ratio |",
            "|---|---|---|---|---|"]
    for name in ("updates.json", "updates_b64.json"):
        rec = load(name)
        for row in (rec or {}).get("rows", []):
            if "ensemble_10_updates_per_s" in row:
                out.append(f"| {row['threads']} | {rec['sizes']['batch']} | {row['residual_sac_updates_per_s']} | "
                           f"{row['ensemble_10_updates_per_s']} | {row['ensemble_10_cost_vs_2_critics']}x |")
    return "\n".join(out) + "\n"


def distance_section() -> str:
    record = load("distance.json")
    out = ["## Distance to data (Eq. 3), one query\n"]
    if record is None or "noise" not in record["rows"][0]:
        return "\n".join(out + [missing("distance.json")])
    out += [f"`{record['command']}` ({record['threads']} thread). Queries are dataset states plus noise of "
            "0.1 std (near the data) or 1 std (far from it).\n",
            "| states | data | noise | brute force ms | k-d tree ms |", "|---|---|---|---|---|"]
    cells = {}
    for r in record["rows"]:
        if r["batch"] == 1:
            cells.setdefault((r["data"], r["states"], r["dim"], r["noise"]), {})[r["search"]] = r["ms_per_query"]
    for (data, n, dim, noise), ms in cells.items():
        out.append(f"| {n:,} x {dim} | {data} | {noise} | {ms.get('brute', float('nan')):.3g} | "
                   f"{ms.get('kdtree', float('nan')):.3g} |")
    out += ["", "The target was one query at 1M x 60 under 5% of an environment step (about 0.35 ms at this "
            "machine's 7 ms Lift step). The k-d tree meets it for states near the data and brute force never "
            "does; for states far from the data, where the gate opens and the residual acts, the tree is ten "
            "times slower than brute force, which is bound by reading the whole dataset once per query. So "
            "brute force stays the default (`DistanceToData(search='brute')`) and the tree is an option "
            "(`search='kdtree'`); on the paper's dataset sizes (Lift's 15,585 x 19 above) either costs a few "
            "percent of a step at most. A GPU (brute force is one matrix multiply) is the way to large datasets."]
    return "\n".join(out) + "\n"


def curves_section() -> str:
    record = load("same_curves/summary.json")
    out = ["## Same learning curves\n"]
    if record is None:
        return "\n".join(out + [missing("same_curves/summary.json")])
    overall = record["overall"]
    commits = list(record["commits"].values())
    out += [f"`{record['command']}`: {record['settings']['seeds']} seeds x {record['settings']['steps']} steps of "
            f"Lift-GMM ours per commit, evaluation every {record['settings']['eval_every']} steps over "
            f"{record['settings']['eval_episodes']} episodes. Success per evaluation (all seeds' episodes pooled; "
            "per seed in brackets) and Fisher's exact test between the commits:\n",
            *([f"({record['note']}.)\n"] if record.get("note") else []),
            "| step | " + " | ".join(commits) + " | Fisher p |", "|---|---|---|---|"]
    for row in record["per_step"]:
        cells = [f"{row[f'success {c}']:.2f} {row[f'seeds {c}']}" for c in commits]
        out.append(f"| {row['step']} | " + " | ".join(cells) + f" | {row['fisher_p']} |")
    out += ["", f"Mean success of each run over the evaluations after step 0: {commits[0]} "
            f"{overall[f'run means {commits[0]}']}, {commits[1]} {overall[f'run means {commits[1]}']}; difference "
            f"{overall['difference']:+.3f}, Welch's t-test p = {overall['welch_p']}. Lowest evaluation "
            f"{overall[f'lowest {commits[0]}']:.2f} / {overall[f'lowest {commits[1]}']:.2f}, last "
            f"{overall[f'last {commits[0]}']:.2f} / {overall[f'last {commits[1]}']:.2f}."]
    return "\n".join(out) + "\n"


def floor_section() -> str:
    record, loop = load("floor.json"), load("loop.json")
    out = ["## What is left: the update's floor on this CPU\n"]
    if record is None or loop is None:
        return "\n".join(out + [missing("floor.json" if record is None else "loop.json")])
    out += [f"`{record['command']}` (one thread): the FLOPs of one update's matrix multiplies, forward and backward, "
            "counted by `torch.utils.flop_counter` on the actual update, and the floor they set at the core's "
            f"measured `torch.mm` rate at the update's largest shape ({record['mm_gflops']} GFLOP/s at "
            f"{record['settings']['batch']} x {record['settings']['hidden']} x {record['settings']['hidden']}).\n",
            "| critics | actor step | ms per update | GFLOP | floor ms | GFLOP/s achieved |", "|---|---|---|---|---|---|"]
    rows = {(r["critics"], r["actor_step"]): r for r in record["rows"]}
    for r in record["rows"]:
        out.append(f"| {r['critics']} | {'yes' if r['actor_step'] else 'no'} | {r['ms']} | {r['gflop']} | "
                   f"{r['floor_ms']} | {r['gflops_achieved']} |")
    two, ten = rows[(2, True)], rows[(10, True)]
    pair = {r["commit"] if r["tree"] != "this checkout" else "new": r for r in loop["results"] if r["mode"] == "pair"}
    new, old = pair.pop("new"), next(iter(pair.values()))
    parts = new["ms_per_step"]
    rest = sum(parts.values()) - parts["SAC update"] - parts["evaluation"]
    needed = sum(old["ms_per_step"].values()) / 2
    best = rest + two["floor_ms"]
    base = parts["base action a_b, a'_b"]
    out += ["", f"- **The 10-critic update** does {ten['gflop'] / two['gflop']:.2f}x the 2-critic update's matrix "
            f"FLOPs (the actor scores a_r by the mean of all 10, as REDQ and the authors' code do; the target takes "
            f"the minimum over a random 2) and costs {ten['ms'] / two['ms']:.2f}x its time: already below the FLOP "
            f"ratio (it runs at {ten['gflops_achieved']} GFLOP/s, the 2-critic one at {two['gflops_achieved']}). "
            "The target of 2.5x cannot be met by a "
            "faster kernel, only by less arithmetic (the actor on fewer critics, a departure from the recipe). "
            f"Per env step of the recipe (8 critic updates, 2 of them with the actor step): "
            f"{6 * rows[(10, False)]['ms'] + 2 * ten['ms']:.0f} ms against "
            f"{6 * rows[(2, False)]['ms'] + 2 * two['ms']:.0f} ms with 2 critics.",
            f"- **Twice the pair's env steps per core-second** needs {needed:.1f} ms per step and run (half of "
            f"{old['commit']}'s {2 * needed:.1f}). Everything but the update and the evaluation costs {rest:.1f} ms "
            f"today (robosuite's step {parts['env step']:.1f}, the base action {base:.1f}); "
            f"with the update at its matrix-multiply floor ({two['floor_ms']} ms) and evaluation free, a step would "
            f"still cost {best:.1f} ms: {2 * needed / best:.2f}x at the very most. The update runs at "
            f"{two['gflops_achieved'] / record['mm_gflops']:.0%} of the core's `mm` rate (LayerNorm, ReLU, Adam "
            "and autograd's bookkeeping are the rest), so a hand-fused update might win a further 1.3x or so; "
            "the 2x target on this CPU needs a cheaper environment step or a GPU for the update.",
            "- **Left untried, with their bounds from the breakdown above**: stepping the 20 evaluation episodes "
            "together batches their policy calls, not their robosuite steps, so it saves at most the evaluation's "
            f"non-environment share of its {parts['evaluation']:.1f} ms per step (and it changes the base policy's "
            "random stream, so every record); the environment in a worker process beside the learner moves work "
            "to the other core, a wall-clock gain for a lone run (a prototype: 83 against 71 env steps/s on Lift) "
            "and none per core-second, nor for the pair, whose two cores are busy already."]
    return "\n".join(out) + "\n"


INTRO = """# Performance

Generated by `python benchmarks/performance_report.py` from the records in `results/benchmarks/`; each
table names the command that made its record. All numbers are from this project's 2-core CPU machine
(a shared VM: repeated timings vary by 10-30%, so only ratios measured side by side in one invocation
are claims).

What changed for issue 35, and why (each lever measured; kept only where it paid):

- **The GMM-RNN's rollout step runs on ATen's LSTM kernel**, not oneDNN's: at batch 1 oneDNN's costs
  about 5x more (1.7 against 0.33 ms on one thread). Its sums run in another order (actions ~1e-8
  apart), which is why the same seed no longer gives bit-identical records: see "Same learning curves".
- **A run uses one torch thread** (`RunConfig.threads`, default 1). A second thread made the
  256-wide update barely faster while burning 1.7 cores (OpenMP's spinning), and the thread count
  changes float sums, so a run alone now gives the numbers it gives beside others.
- **glibc's malloc keeps freed memory** during `learn` (`uarrl.utils.keep_freed_memory`): by default
  every SAC update mapped its 256 KB blocks afresh, about 400 page faults and ~1 ms of system time.
- **No argument validation** in the GMM's torch distributions (valid by construction).

Measured and not kept: the critics as one stacked module with batched matrix multiplies (on this CPU
a 2x256x256 `bmm` is slower than two `mm`: the 2-critic update took 1.17x as long at batch 256, the
10-critic one 1.22x); `torch.compile` of a critic (fwd+bwd 1.96-2.12 ms against 1.66-2.00 eager);
`torch.inference_mode` for acting (the residual's action costs 0.17 ms, nothing to win); an exact k-d
tree as the default distance search (below: fast only near the data). Not tried, with the bounds that
say why: stepping the evaluation episodes together, and the environment in a worker process (the
floor section below).
"""


def main() -> None:
    text = "\n".join([INTRO, loop_section(), recipe_section(), updates_section(), floor_section(),
                      distance_section(), curves_section()])
    out = ROOT / "docs" / "performance.md"
    out.parent.mkdir(exist_ok=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(text)
    tmp.replace(out)
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
