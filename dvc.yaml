# The main job: `dvc repro` runs this file's stages, about an hour on 2 CPU cores in the default (quick)
# profile, and draws each of the paper's claims with a real effect (notebook 11 writes the claims table,
# results/<profile>/claims.md): Lift with its GMM base from scripted demonstrations, ours against the
# baselines over a run's first steps; the threshold's claims on the 2-D teaching task; every
# paper-profile figure redrawn from the run records in git. The rest of the paper's grid (Can, Square,
# Franka Kitchen, the ablations on the real tasks) is paper/dvc.yaml: `dvc repro paper/dvc.yaml`.
# Each stage runs a notebook's jupytext source with papermill (scripts/run_notebook.py), parameterised
# from its params file and the budget profile in params/profile.yaml; the executed notebook is a DVC
# output, the small result tables and the figures are committed. Every profile has its own folders
# (uarrl/experiments/layout.py): data/<profile>, runs/<profile>, results/<profile>, figures/<profile>.
vars:
  - params/profile.yaml
  - params/cells.yaml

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

  point_gap_claims:  # the threshold's claims on the 2-D task under drift: a teaching figure, minutes
    cmd: python scripts/run_notebook.py notebooks/10_point_gap_claims.py params/10_point_gap_claims.yaml runs/${profile}/notebooks/10_point_gap_claims.ipynb
    deps:
      - notebooks/10_point_gap_claims.py
      - scripts/run_notebook.py
      - uarrl
    params:
      - params/profile.yaml:
          - profile
      - params/10_point_gap_claims.yaml:
    outs:
      - runs/${profile}/notebooks/10_point_gap_claims.ipynb
      - figures/${profile}/point_gap_drift.png:
          cache: false
      - figures/${profile}/point_gap_gates.png:
          cache: false
      - figures/${profile}/point_gap_strategies.png:
          cache: false
      - figures/${profile}/point_gap_strategies.pdf:
          cache: false
      - figures/${profile}/point_gap_decay_rates.png:
          cache: false
      - figures/${profile}/point_gap_decay_rates.pdf:
          cache: false
      - results/${profile}/point_gap_claims.csv:
          cache: false
      - results/${profile}/point_gap_claims_summary.csv:
          cache: false

  demonstrations:
    foreach: [lift]  # Can's and Square's: paper/dvc.yaml
    do:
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

  base_policies:
    foreach:  # (the other base policies: paper/dvc.yaml) policy -> its dataset and env module (the spec in params/03_base_policies.yaml must name the same)
      lift-gmm: {data: lift_mh, env: manipulation}
    do:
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

  # notebook 04 once per family of base policies (params/04_uncertainty_calibration.yaml lists them): the main
  # job's (Lift's GMM) here, the others' in paper/dvc.yaml
  calibration_lift:
    cmd: python scripts/run_notebook.py notebooks/04_uncertainty_calibration.py params/04_uncertainty_calibration.yaml runs/${profile}/notebooks/04_uncertainty_calibration_lift.ipynb -p family lift
    deps:
      - notebooks/04_uncertainty_calibration.py
      - scripts/run_notebook.py
      - uarrl/experiments/calibration.py
      - uarrl/uncertainty.py
      - runs/${profile}/base_policies/lift-gmm.pt
      - runs/${profile}/base_policies/lift-gmm_rollouts.npz
      - results/${profile}/base_policies/lift-gmm.json
      - data/${profile}/lift_mh.hdf5
    params:
      - params/profile.yaml:
          - profile
      - params/04_uncertainty_calibration.yaml:
    outs:
      - runs/${profile}/notebooks/04_uncertainty_calibration_lift.ipynb
      - figures/${profile}/base_policies_lift.png:
          cache: false
      - figures/${profile}/uncertainty_calibration_lift.png:
          cache: false
      - results/${profile}/base_policies_lift.csv:
          cache: false
      - results/${profile}/calibration_lift.csv:
          cache: false
      - results/${profile}/calibration/lift-gmm.json:
          cache: false

  runs:
    foreach: ${cells}  # params/cells.yaml: cell (base policy, method, condition) -> one run per seed of the profile
    do:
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

  claims:  # the main job's Lift figure and the claims table, results/<profile>/claims.md (shown in the README)
    cmd: python scripts/run_notebook.py notebooks/11_claims.py params/11_claims.yaml runs/${profile}/notebooks/11_claims.ipynb
    deps:
      - notebooks/11_claims.py
      - scripts/run_notebook.py
      - uarrl/experiments/claims.py
      - uarrl/experiments/results.py
      - uarrl/plotting.py
      - results/${profile}/base_policies/lift-gmm.json
      - results/${profile}/runs/lift-gmm_ours-distance
      - results/${profile}/runs/lift-gmm_rpl
      - results/${profile}/runs/lift-gmm_policy-decorator
      - results/${profile}/runs/lift-gmm_ibrl
      - results/${profile}/point_gap_claims.csv
      - results/paper/studies/h20-bound-confirm/records/lift-gmm_ours-distance_scale0.1
      - results/paper/studies/h21-rpl-bounded/records/lift-gmm_rpl_scale0.1
      - results/paper/critic_long
      - results/paper/kitchen_partial_short
      - results/paper/kitchen_mixed_short
    params:
      - params/profile.yaml:
          - profile
      - params/11_claims.yaml:
    outs:
      - runs/${profile}/notebooks/11_claims.ipynb
      - figures/${profile}/lift_main.png:
          cache: false
      - figures/${profile}/lift_main.pdf:
          cache: false
      - results/${profile}/claims.csv:
          cache: false
      - results/${profile}/claims.md:
          cache: false

  paper_figures:  # the paper-profile figures of docs/, redrawn from the run records in git in seconds
    cmd: python scripts/paper_figures.py
    deps:
      - scripts/paper_figures.py
      - uarrl/plotting.py
      - uarrl/experiments/results.py
      - results/paper/lift_long_bounded
      - results/paper/lift_baselines_short
      - results/paper/can_baselines_short
      - results/paper/critic_long
      - results/paper/kitchen_complete_short
      - results/paper/kitchen_partial_short
      - results/paper/kitchen_mixed_short
      - results/paper/studies/h12-bound/records  # the bound sweep (lift_bound_sweep)
      - results/paper/studies/h18-bound-learned/records
      - results/paper/studies/h19-bound-between/records
      - results/paper/studies/h20-bound-confirm/records
      - results/paper/studies/h21-rpl-bounded/records  # ours against RPL, bounded (lift_bounded_confirm)
      - results/paper/studies/h22-critic-bounded-gmm/records  # the critic ablation, bounded (critic_ablation_bounded)
      - uarrl/experiments/base_policies.py  # the paper's base levels
      - results/paper/base_policies/lift-gmm.json
      - results/paper/base_policies/kitchen-complete-diffusion.json
      - results/paper/base_policies/kitchen-partial-diffusion.json
      - results/paper/base_policies/kitchen-mixed-diffusion.json
    params:
      - params/paper_figures.yaml:
    outs:
      - figures/paper/lift_long_bounded.png:
          cache: false
      - figures/paper/lift_long_bounded.pdf:
          cache: false
      - results/paper/lift_long_bounded.csv:
          cache: false
      - docs/results/lift_long_bounded.md:
          cache: false
      - figures/paper/critic_ablation_bounded.png:
          cache: false
      - figures/paper/critic_ablation_bounded.pdf:
          cache: false
      - results/paper/critic_ablation_bounded.csv:
          cache: false
      - docs/results/critic_ablation_bounded.md:
          cache: false
      - figures/paper/lift_bounded_confirm.png:
          cache: false
      - figures/paper/lift_bounded_confirm.pdf:
          cache: false
      - results/paper/lift_bounded_confirm.csv:
          cache: false
      - docs/results/lift_bounded_confirm.md:
          cache: false
      - figures/paper/lift_baselines_short.png:
          cache: false
      - figures/paper/lift_baselines_short.pdf:
          cache: false
      - results/paper/lift_baselines_short.csv:
          cache: false
      - docs/results/lift_baselines_short.md:
          cache: false
      - figures/paper/can_baselines_short.png:
          cache: false
      - figures/paper/can_baselines_short.pdf:
          cache: false
      - results/paper/can_baselines_short.csv:
          cache: false
      - docs/results/can_baselines_short.md:
          cache: false
      - figures/paper/critic_ablation_long.png:
          cache: false
      - figures/paper/critic_ablation_long.pdf:
          cache: false
      - results/paper/critic_ablation_long.csv:
          cache: false
      - docs/results/critic_ablation_long.md:
          cache: false
      - figures/paper/kitchen_complete_short.png:
          cache: false
      - figures/paper/kitchen_complete_short.pdf:
          cache: false
      - results/paper/kitchen_complete_short.csv:
          cache: false
      - docs/results/kitchen_complete_short.md:
          cache: false
      - figures/paper/kitchen_ablation_short.png:
          cache: false
      - figures/paper/kitchen_ablation_short.pdf:
          cache: false
      - results/paper/kitchen_ablation_short.csv:
          cache: false
      - docs/results/kitchen_ablation_short.md:
          cache: false
      - figures/paper/lift_bound_sweep.png:
          cache: false
      - figures/paper/lift_bound_sweep.pdf:
          cache: false
      - results/paper/lift_bound_sweep.csv:
          cache: false
      - docs/results/lift_bound_sweep.md:
          cache: false

  sensitivity_figure:  # the base policy under a fixed residual (studies/residual_sensitivity.py), from its CSV
    cmd: python studies/residual_sensitivity.py --plot-only
    deps:
      - studies/residual_sensitivity.py
      - results/paper/studies/sensitivity/lift-gmm.csv
    outs:
      - figures/paper/studies/sensitivity_lift-gmm.png:
          cache: false
      - figures/paper/studies/sensitivity_lift-gmm.pdf:
          cache: false

  critic_fit_figure:  # the critic alone on fixed data of its base (studies/critic_fit.py), from its CSV
    foreach:  # measured on the episodes it trained on, and on 20 it did not
      trained: {name: lift-gmm_noise0.1, args: ""}
      holdout20: {name: lift-gmm_noise0.1_holdout20, args: --holdout 20}
    do:
      cmd: python studies/critic_fit.py --plot-only ${item.args}
      deps:
        - studies/critic_fit.py
        - results/paper/studies/critic_fit/${item.name}.csv
      outs:
        - figures/paper/studies/critic_fit_${item.name}.png:
            cache: false
        - figures/paper/studies/critic_fit_${item.name}.pdf:
            cache: false

  study_summaries:  # a learner study's table and figure, redrawn from its records in git (studies/run_study.py)
    foreach: [h1-noise, h4-recipe, h5-additions, h6-ours, h7-full-recipe, h8-demos, h10-mean-target, h11-mean-explore, h12-bound, h13-normalized, h14-authors-ends, h15-authors-networks, h16-gated, h17-authors-all, h18-bound-learned, h19-bound-between, h20-bound-confirm, h21-rpl-bounded, h22-critic-bounded-gmm]  # the grids whose records are in git (tests/test_notebooks.py checks)
    do:
      cmd: python studies/summarize.py ${item}
      deps:
        - studies/summarize.py
        - uarrl/experiments/studies.py
        - uarrl/experiments/results.py
        - uarrl/plotting.py
        - results/paper/studies/${item}/records
      outs:
        - results/paper/studies/${item}/summary.csv:
            cache: false
        - figures/paper/studies/${item}.png:
            cache: false
        - figures/paper/studies/${item}.pdf:
            cache: false

  study_table:  # the probe table of every study above, from their summaries
    cmd: python studies/probe_table.py
    deps:
      - studies/probe_table.py
      - results/paper/studies  # every grid's summary.csv, study_summaries' outputs: a new grid is listed only there
    outs:
      - docs/study_results.md:
          cache: false
