#!/usr/bin/env bash
# Create .venv from the exact pins in environment.lock and install uarrl into it (editable).
# torch==2.13.0 resolves to a CPU wheel where pip is configured with one, else to PyPI's
# default build (CUDA on Linux), so the same lock serves CPU and GPU machines.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3.11}
command -v "$PYTHON" >/dev/null || PYTHON=python3
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/pip install --quiet --disable-pip-version-check -r environment.lock
.venv/bin/pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
.venv/bin/python -m ipykernel install --sys-prefix --name python3 >/dev/null
# JupyterLab of this environment opens a .py file as a notebook on a double click (jupytext's documented setting,
# written to the environment's settings overrides, not the user's): the notebooks are py:percent files
.venv/bin/jupytext-config --settings-file .venv/share/jupyter/lab/settings/overrides.json set-default-viewer python
echo "uarrl installed in .venv ($(.venv/bin/python -c 'import torch; print("torch", torch.__version__)'))"
