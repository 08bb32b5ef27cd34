"""docs/bad_inputs.md is the tests' table of bad inputs, with the errors the code gives today."""

import importlib.util

import torch

from helpers import ROOT


def test_the_page_of_bad_inputs_is_current():
    spec = importlib.util.spec_from_file_location("bad_inputs_table", ROOT / "scripts" / "bad_inputs_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    page = module.OUT.read_text()
    if torch.cuda.is_available():  # the "no CUDA" case is not in the table there: compare the rest by name
        for name in module.AREAS:
            for case in importlib.import_module(name).CASES:
                assert f"| {case[0]} |" in page, case[0]
    else:
        assert page == module.table(), "docs/bad_inputs.md is stale: run python scripts/bad_inputs_table.py"
