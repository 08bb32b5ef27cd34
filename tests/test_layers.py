"""The package's import graph, read from the sources: no cycles, and no module imports from a layer above
its own (data flows one way: envs and policies -> agent -> loop -> methods -> experiments)."""

from pathlib import Path

import uarrl
from uarrl.utils import uarrl_imports

PACKAGE = Path(uarrl.__file__).parent
LAYERS = [  # lowest first; a module may import its own layer and those below
    ["uarrl", "uarrl.utils", "uarrl.io", "uarrl.networks"],
    ["uarrl.envs", "uarrl.demonstrations", "uarrl.demonstrators", "uarrl.datasets", "uarrl.schedules",
     "uarrl.uncertainty", "uarrl.buffer", "uarrl.evaluation", "uarrl.plotting"],
    ["uarrl.policies", "uarrl.gating"],
    ["uarrl.agent", "uarrl.episodes", "uarrl.checkpoints"],
    ["uarrl.algorithm", "uarrl.baselines"],
    ["uarrl.methods"],
    ["uarrl.experiments"],
]


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}
GRAPH = {name: sorted({m for m in uarrl_imports(path) if m in MODULES and m != name}) for name, path in MODULES.items()}


def layer(name: str) -> int:
    matches = [(len(prefix), i) for i, group in enumerate(LAYERS) for prefix in group
               if name == prefix or name.startswith(prefix + ".")]
    assert matches, f"{name} is in no layer of tests/test_layers.py: place it"
    return max(matches)[1]  # the longest prefix decides


def test_no_module_imports_from_a_layer_above_its_own():
    upward = [f"{a} (layer {layer(a)}) imports {b} (layer {layer(b)})"
              for a, targets in GRAPH.items() for b in targets if layer(b) > layer(a)]
    assert not upward, "\n".join(upward)


def test_the_import_graph_has_no_cycles():
    state, cycles = {}, []

    def visit(name, path):
        state[name] = "open"
        for target in GRAPH[name]:
            if state.get(target) == "open":
                cycles.append(" -> ".join(path[path.index(target):] + [target]))
            elif target not in state:
                visit(target, path + [target])
        state[name] = "done"

    for name in sorted(GRAPH):
        if name not in state:
            visit(name, [name])
    assert not cycles, "\n".join(cycles)
    assert len(GRAPH) > 40 and sum(map(len, GRAPH.values())) > 80  # the graph was read
