# The paper's whole grid beyond the main job (dvc.yaml): Can, Square and Franka Kitchen with their base
# policies, every baseline on them, and the critic and threshold ablations on Lift: `dvc repro paper/dvc.yaml`
# (with the main job's stages it needs). Meant for the paper profile (days on a CPU: `dvc exp run
# paper/dvc.yaml -S params/profile.yaml:profile=paper`); the smoke profile runs it in the tests. Paths are
# the project root's (wdir ..). The run cells are params/paper_cells.yaml's.
vars:
  - ../params/profile.yaml
  - ../params/paper_cells.yaml

stages:
  demonstrations:
    foreach: [can, square]  # Lift's: dvc.yaml
    do:
      wdir: ..
      cmd: python scripts/run_notebook.py notebooks/01_demonstrations.py params/01_demonstrations.yaml runs/${profile}/notebooks/01_demonstrations_${item}.ipynb -p task ${item}
      deps:
        - notebooks/01_demonstrations.py
        - scripts/run_notebook.py
        - uarrl/demonstrations.py
        - uarrl/demonstrators
        - uarrl/datasets
        - uarrl/envs/manipulation.py
      params:
        - params/profile.yaml:
            - profile
        - params/01_demonstrations.yaml:
      outs:
        - data/${profile}/${item}_ph.hdf5
        - data/${profile}/${item}_mh.hdf5
        - runs/${profile}/notebooks/01_demonstrations_${item}.ipynb
        - figures/${profile}/demonstrations_${item}.png:
            cache: false
      metrics:
        - results/${profile}/demonstrations_${item}.json:
            cache: false

  kitchen_demonstrations:
    wdir: ..
    cmd: python scripts/run_notebook.py notebooks/02_kitchen_demonstrations.py params/02_kitchen_demonstrations.yaml runs/${profile}/notebooks/02_kitchen_demonstrations.ipynb
    deps:
      - notebooks/02_kitchen_demonstrations.py
      - scripts/run_notebook.py
      - uarrl/demonstrators
      - uarrl/datasets
      - uarrl/envs/kitchen.py
    params:
      - params/profile.yaml:
          - profile
      - params/02_kitchen_demonstrations.yaml:
    outs:
      - data/${profile}/kitchen_complete.hdf5
      - data/${profile}/kitchen_partial.hdf5
      - data/${profile}/kitchen_mixed.hdf5
      - runs/${profile}/notebooks/02_kitchen_demonstrations.ipynb
      - figures/${profile}/demonstrations_kitchen.png:
          cache: false
    metrics:
      - results/${profile}/demonstrations_kitchen.json:
          cache: false

  base_policies:
    foreach:  # (Lift's GMM: dvc.yaml) policy -> its dataset and env module (the spec in params/03_base_policies.yaml must name the same)
      can-gmm: {data: can_mh, env: manipulation}
      square-gmm: {data: square_ph, env: manipulation}
      lift-mlp: {data: lift_ph, env: manipulation}
      can-diffusion: {data: can_mh, env: manipulation}
      square-diffusion: {data: square_mh, env: manipulation}
      kitchen-complete-diffusion: {data: kitchen_complete, env: kitchen}
      kitchen-partial-diffusion: {data: kitchen_partial, env: kitchen}
      kitchen-mixed-diffusion: {data: kitchen_mixed, env: kitchen}
    do:
      wdir: ..
      cmd: python scripts/run_notebook.py notebooks/03_base_policies.py params/03_base_policies.yaml runs/${profile}/notebooks/03_base_policies_${key}.ipynb -p name ${key}
      deps:
        - notebooks/03_base_policies.py
        - scripts/run_notebook.py
        - uarrl/policies
        - uarrl/experiments/base_policies.py
        - uarrl/evaluation.py
        - uarrl/algorithm.py
        - uarrl/envs/${item.env}.py
        - data/${profile}/${item.data}.hdf5
      params:
        - params/profile.yaml:
            - profile
        - params/03_base_policies.yaml:
            - policies.${key}
            - eval_episodes
            - eval_seed
            - curve_points
            - curve_episodes
            - profiles
      outs:
        - runs/${profile}/base_policies/${key}.pt
        - runs/${profile}/base_policies/${key}_rollouts.npz
        - runs/${profile}/notebooks/03_base_policies_${key}.ipynb
        - figures/${profile}/base_policy_${key}.png:
            cache: false
      metrics:
        - results/${profile}/base_policies/${key}.json:
            cache: false

  # notebook 04 once per family of base policies (params/04_uncertainty_calibration.yaml lists them), so Franka
  # Kitchen's runs do not wait for robosuite's base policies (Lift's GMM: dvc.yaml's calibration_lift)
  calibration_robosuite:
    wdir: ..
    cmd: python scripts/run_notebook.py notebooks/04_uncertainty_calibration.py params/04_uncertainty_calibration.yaml runs/${profile}/notebooks/04_uncertainty_calibration_robosuite.ipynb -p family robosuite
    deps:
      - notebooks/04_uncertainty_calibration.py
      - scripts/run_notebook.py
      - uarrl/experiments/calibration.py
      - uarrl/uncertainty.py
      - runs/${profile}/base_policies/can-gmm.pt
      - runs/${profile}/base_policies/can-gmm_rollouts.npz
      - results/${profile}/base_policies/can-gmm.json
      - runs/${profile}/base_policies/square-gmm.pt
      - runs/${profile}/base_policies/square-gmm_rollouts.npz
      - results/${profile}/base_policies/square-gmm.json
      - runs/${profile}/base_policies/lift-mlp.pt
      - runs/${profile}/base_policies/lift-mlp_rollouts.npz
      - results/${profile}/base_policies/lift-mlp.json
      - runs/${profile}/base_policies/can-diffusion.pt
      - runs/${profile}/base_policies/can-diffusion_rollouts.npz
      - results/${profile}/base_policies/can-diffusion.json
      - runs/${profile}/base_policies/square-diffusion.pt
      - runs/${profile}/base_policies/square-diffusion_rollouts.npz
      - results/${profile}/base_policies/square-diffusion.json
      - data/${profile}/lift_ph.hdf5
      - data/${profile}/can_mh.hdf5
      - data/${profile}/square_ph.hdf5
      - data/${profile}/square_mh.hdf5
    params:
      - params/profile.yaml:
          - profile
      - params/04_uncertainty_calibration.yaml:
    outs:
      - runs/${profile}/notebooks/04_uncertainty_calibration_robosuite.ipynb
      - figures/${profile}/base_policies_robosuite.png:
          cache: false
      - figures/${profile}/uncertainty_calibration_robosuite.png:
          cache: false
      - results/${profile}/base_policies_robosuite.csv:
          cache: false
      - results/${profile}/calibration_robosuite.csv:
          cache: false
      - results/${profile}/calibration/can-gmm.json:
          cache: false
      - results/${profile}/calibration/square-gmm.json:
          cache: false
      - results/${profile}/calibration/lift-mlp.json:
          cache: false
      - results/${profile}/calibration/can-diffusion.json:
          cache: false
      - results/${profile}/calibration/square-diffusion.json:
          cache: false

  calibration_kitchen:
    wdir: ..
    cmd: python scripts/run_notebook.py notebooks/04_uncertainty_calibration.py params/04_uncertainty_calibration.yaml runs/${profile}/notebooks/04_uncertainty_calibration_kitchen.ipynb -p family kitchen
    deps:
      - notebooks/04_uncertainty_calibration.py
      - scripts/run_notebook.py
      - uarrl/experiments/calibration.py
      - uarrl/uncertainty.py
      - runs/${profile}/base_policies/kitchen-complete-diffusion.pt
      - runs/${profile}/base_policies/kitchen-complete-diffusion_rollouts.npz
      - results/${profile}/base_policies/kitchen-complete-diffusion.json
      - runs/${profile}/base_policies/kitchen-partial-diffusion.pt
      - runs/${profile}/base_policies/kitchen-partial-diffusion_rollouts.npz
      - results/${profile}/base_policies/kitchen-partial-diffusion.json
      - runs/${profile}/base_policies/kitchen-mixed-diffusion.pt
      - runs/${profile}/base_policies/kitchen-mixed-diffusion_rollouts.npz
      - results/${profile}/base_policies/kitchen-mixed-diffusion.json
      - data/${profile}/kitchen_complete.hdf5
      - data/${profile}/kitchen_partial.hdf5
      - data/${profile}/kitchen_mixed.hdf5
    params:
      - params/profile.yaml:
          - profile
      - params/04_uncertainty_calibration.yaml:
    outs:
      - runs/${profile}/notebooks/04_uncertainty_calibration_kitchen.ipynb
      - figures/${profile}/base_policies_kitchen.png:
          cache: false
      - figures/${profile}/uncertainty_calibration_kitchen.png:
          cache: false
      - results/${profile}/base_policies_kitchen.csv:
          cache: false
      - results/${profile}/calibration_kitchen.csv:
          cache: false
      - results/${profile}/calibration/kitchen-complete-diffusion.json:
          cache: false
      - results/${profile}/calibration/kitchen-partial-diffusion.json:
          cache: false
      - results/${profile}/calibration/kitchen-mixed-diffusion.json:
          cache: false

  runs:
    foreach: ${cells}  # params/paper_cells.yaml: cell (base policy, method, condition) -> one run per seed of the profile
    do:
      wdir: ..
      cmd: python scripts/run_notebook.py notebooks/05_residual_rl.py params/05_residual_rl.yaml runs/${profile}/notebooks/05_${key}.ipynb -p base ${item.base} -p method ${item.method} -p condition ${item.condition}
      deps:
        - notebooks/05_residual_rl.py
        - scripts/run_notebook.py
        # the whole package: a run imports most of it (uarrl.experiments.runs.package_imports); after an edit
        # of a module it does not import, finished runs resume from their checkpoints (code_version) at once
        - uarrl
        - runs/${profile}/base_policies/${item.base}.pt
        - results/${profile}/calibration/${item.base}.json
      # the cell's own values only: an edit of another base's or condition's reruns just those cells,
      # and dvc.lock stays small (DVC rewrites all of it after every stage; a whole params file per
      # cell made it 0.4 MB, 4 s a stage)
      params:
        - params/profile.yaml:
            - profile
        - params/05_residual_rl.yaml:
            - run.seeds
            - run.total_steps.${item.base}
            - run.eval_every
            - run.eval_episodes
            - run.decay_rate.${item.base}
            - run.checkpoint_every
            - run.horizon
            - run.sac
            - run.sac_by_base
            - run.policy_decorator
            - run.ibrl
            - run.dppo
            - run.conditions.${item.condition}
            - target_success
            - workers
            - device
            - study
            - profiles.${profile}
      outs:
        - runs/${profile}/notebooks/05_${key}.ipynb
        - results/${profile}/runs/${key}:
            cache: false
        - figures/${profile}/runs/${key}.png:
            cache: false
        - figures/${profile}/runs/${key}.pdf:
            cache: false

  critic_ablation:
    wdir: ..
    cmd: python scripts/run_notebook.py notebooks/06_critic_ablation.py params/06_critic_ablation.yaml runs/${profile}/notebooks/06_critic_ablation.ipynb
    deps:
      - notebooks/06_critic_ablation.py
      - scripts/run_notebook.py
      - uarrl/plotting.py
      - uarrl/experiments/results.py
      - results/${profile}/runs/lift-gmm_rpl
      - results/${profile}/runs/lift-gmm_rpl_residual-critic
      - results/${profile}/runs/lift-mlp_rpl
      - results/${profile}/runs/lift-mlp_rpl_residual-critic
    params:
      - params/profile.yaml:
          - profile
      - params/06_critic_ablation.yaml:
    outs:
      - runs/${profile}/notebooks/06_critic_ablation.ipynb
      - figures/${profile}/critic_ablation.png:
          cache: false
      - figures/${profile}/critic_ablation.pdf:
          cache: false
      - results/${profile}/critic_ablation.csv:
          cache: false

  threshold_ablations:
    wdir: ..
    cmd: python scripts/run_notebook.py notebooks/07_threshold_ablations.py params/07_threshold_ablations.yaml runs/${profile}/notebooks/07_threshold_ablations.ipynb
    deps:
      - notebooks/07_threshold_ablations.py
      - scripts/run_notebook.py
      - uarrl/plotting.py
      - uarrl/experiments/results.py
      - results/${profile}/runs/lift-gmm_ours-distance
      - results/${profile}/runs/lift-gmm_ours-distance_tau-minimum
      - results/${profile}/runs/lift-gmm_ours-distance_tau-constant
      - results/${profile}/runs/lift-gmm_ours-distance_decay-fast
      - results/${profile}/runs/lift-gmm_ours-distance_decay-slow
    params:
      - params/profile.yaml:
          - profile
      - params/07_threshold_ablations.yaml:
    outs:
      - runs/${profile}/notebooks/07_threshold_ablations.ipynb
      - figures/${profile}/threshold_strategies.png:
          cache: false
      - figures/${profile}/threshold_strategies.pdf:
          cache: false
      - figures/${profile}/decay_rates.png:
          cache: false
      - figures/${profile}/decay_rates.pdf:
          cache: false
      - results/${profile}/threshold_ablations.csv:
          cache: false

  figures:
    wdir: ..
    cmd: python scripts/run_notebook.py notebooks/09_figures.py params/09_figures.yaml runs/${profile}/notebooks/09_figures.ipynb
    deps:
      - notebooks/09_figures.py
      - scripts/run_notebook.py
      - uarrl/plotting.py
      - uarrl/experiments/results.py
      - results/${profile}/runs/lift-gmm_ours-distance
      - results/${profile}/runs/lift-gmm_rpl
      - results/${profile}/runs/can-gmm_ours-distance
      - results/${profile}/runs/can-gmm_rpl
      - results/${profile}/runs/square-gmm_ours-distance
      - results/${profile}/runs/square-gmm_rpl
      - results/${profile}/runs/lift-gmm_policy-decorator
      - results/${profile}/runs/can-gmm_policy-decorator
      - results/${profile}/runs/square-gmm_policy-decorator
      - results/${profile}/runs/lift-gmm_ibrl
      - results/${profile}/runs/can-gmm_ibrl
      - results/${profile}/runs/square-gmm_ibrl
      - results/${profile}/runs/lift-gmm_ibrl-rpl
      - results/${profile}/runs/can-gmm_ibrl-rpl
      - results/${profile}/runs/square-gmm_ibrl-rpl
      - results/${profile}/runs/can-diffusion_ours-distance
      - results/${profile}/runs/can-diffusion_ours-ensemble
      - results/${profile}/runs/can-diffusion_rpl
      - results/${profile}/runs/can-diffusion_policy-decorator
      - results/${profile}/runs/can-diffusion_ibrl
      - results/${profile}/runs/can-diffusion_dppo
      - results/${profile}/runs/square-diffusion_ours-distance
      - results/${profile}/runs/square-diffusion_ours-ensemble
      - results/${profile}/runs/square-diffusion_rpl
      - results/${profile}/runs/square-diffusion_policy-decorator
      - results/${profile}/runs/square-diffusion_ibrl
      - results/${profile}/runs/square-diffusion_dppo
    params:
      - params/profile.yaml:
          - profile
      - params/09_figures.yaml:
    outs:
      - runs/${profile}/notebooks/09_figures.ipynb
      - figures/${profile}/gmm_success.png:
          cache: false
      - figures/${profile}/gmm_success.pdf:
          cache: false
      - figures/${profile}/diffusion_success.png:
          cache: false
      - figures/${profile}/diffusion_success.pdf:
          cache: false
      - results/${profile}/summary.csv:
          cache: false

  kitchen_figures:
    wdir: ..
    cmd: python scripts/run_notebook.py notebooks/08_kitchen.py params/08_kitchen.yaml runs/${profile}/notebooks/08_kitchen.ipynb
    deps:
      - notebooks/08_kitchen.py
      - scripts/run_notebook.py
      - uarrl/plotting.py
      - uarrl/experiments/results.py
      - results/${profile}/base_policies/kitchen-complete-diffusion.json
      - results/${profile}/base_policies/kitchen-partial-diffusion.json
      - results/${profile}/base_policies/kitchen-mixed-diffusion.json
      - results/${profile}/runs/kitchen-complete-diffusion_ours-distance
      - results/${profile}/runs/kitchen-complete-diffusion_ours-ensemble
      - results/${profile}/runs/kitchen-complete-diffusion_rpl
      - results/${profile}/runs/kitchen-complete-diffusion_policy-decorator
      - results/${profile}/runs/kitchen-complete-diffusion_ibrl
      - results/${profile}/runs/kitchen-complete-diffusion_dppo
      - results/${profile}/runs/kitchen-partial-diffusion_ours-distance
      - results/${profile}/runs/kitchen-partial-diffusion_ours-ensemble
      - results/${profile}/runs/kitchen-mixed-diffusion_ours-distance
      - results/${profile}/runs/kitchen-mixed-diffusion_ours-ensemble
    params:
      - params/profile.yaml:
          - profile
      - params/08_kitchen.yaml:
    outs:
      - runs/${profile}/notebooks/08_kitchen.ipynb
      - figures/${profile}/kitchen_complete.png:
          cache: false
      - figures/${profile}/kitchen_complete.pdf:
          cache: false
      - figures/${profile}/kitchen_ablation.png:
          cache: false
      - figures/${profile}/kitchen_ablation.pdf:
          cache: false
      - results/${profile}/kitchen_summary.csv:
          cache: false
