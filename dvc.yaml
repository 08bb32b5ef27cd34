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

  base_policies:
    foreach:  # policy -> its dataset (the spec in params/02_base_policies.yaml must name the same)
      lift-gmm: {data: lift_mh}
      can-gmm: {data: can_mh}
      square-gmm: {data: square_ph}
      lift-mlp: {data: lift_ph}
      can-diffusion: {data: can_mh}
      square-diffusion: {data: square_mh}
    do:
      cmd: python scripts/run_notebook.py notebooks/02_base_policies.py params/02_base_policies.yaml runs/notebooks/02_base_policies_${key}.ipynb -p name ${key}
      deps:
        - notebooks/02_base_policies.py
        - scripts/run_notebook.py
        - uarrl/policies
        - uarrl/experiments/base_policies.py
        - uarrl/evaluation.py
        - uarrl/algorithm.py
        - uarrl/envs/manipulation.py
        - data/${item.data}.hdf5
      params:
        - params/02_base_policies.yaml:
            - policies.${key}
            - eval_episodes
            - eval_seed
            - curve_points
            - curve_episodes
      outs:
        - runs/base_policies/${key}.pt
        - runs/base_policies/${key}_rollouts.npz
        - runs/notebooks/02_base_policies_${key}.ipynb
        - figures/base_policy_${key}.png:
            cache: false
      metrics:
        - results/base_policies/${key}.json:
            cache: false

  calibration:
    cmd: python scripts/run_notebook.py notebooks/03_uncertainty_calibration.py params/03_uncertainty_calibration.yaml runs/notebooks/03_uncertainty_calibration.ipynb
    deps:
      - notebooks/03_uncertainty_calibration.py
      - scripts/run_notebook.py
      - uarrl/experiments/calibration.py
      - uarrl/uncertainty.py
      - runs/base_policies
      - results/base_policies
      - data/lift_mh.hdf5
      - data/can_mh.hdf5
      - data/square_ph.hdf5
      - data/square_mh.hdf5
    params:
      - params/03_uncertainty_calibration.yaml:
    outs:
      - runs/notebooks/03_uncertainty_calibration.ipynb
      - figures/base_policies.png:
          cache: false
      - figures/uncertainty_calibration.png:
          cache: false
      - results/base_policies.csv:
          cache: false
      - results/calibration.csv:
          cache: false
    metrics:
      - results/calibration.json:
          cache: false
