# `dvc repro` regenerates every result and figure. Each stage runs a notebook's jupytext
# source with papermill (scripts/run_notebook.py), parameterised from its params file; the
# executed notebook is a DVC output, the small result tables and the figures are committed.
stages:
  quickstart:
    cmd: python scripts/run_notebook.py notebooks/00_quickstart.py params/00_quickstart.yaml runs/notebooks/00_quickstart.ipynb
    deps:
      - notebooks/00_quickstart.py
      - scripts/run_notebook.py
      - uarrl
    params:
      - params/00_quickstart.yaml:
    outs:
      - runs/notebooks/00_quickstart.ipynb
      - figures/quickstart_base_policy.png:
          cache: false
      - figures/quickstart_uncertainty.png:
          cache: false
      - figures/quickstart_learning_curve.png:
          cache: false
      - figures/quickstart_rollouts.png:
          cache: false
    metrics:
      - results/quickstart.json:
          cache: false

  demonstrations:
    foreach: [lift, can, square]
    do:
      cmd: python scripts/run_notebook.py notebooks/01_demonstrations.py params/01_demonstrations.yaml runs/notebooks/01_demonstrations_${item}.ipynb -p task ${item}
      deps:
        - notebooks/01_demonstrations.py
        - scripts/run_notebook.py
        - uarrl/demonstrations.py
        - uarrl/demonstrators
        - uarrl/datasets
        - uarrl/envs/manipulation.py
      params:
        - params/01_demonstrations.yaml:
      outs:
        - data/${item}_ph.hdf5
        - data/${item}_mh.hdf5
        - runs/notebooks/01_demonstrations_${item}.ipynb
        - figures/demonstrations_${item}.png:
            cache: false
      metrics:
        - results/demonstrations_${item}.json:
            cache: false
