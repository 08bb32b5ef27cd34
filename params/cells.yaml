# The run cells of the pipeline, (base policy, method, condition) each, written once: dvc.yaml's stage
# `runs` makes one stage per key (runs@<cell>, foreach), and the figure notebooks' params name the cells
# they draw (tests/test_notebooks.py checks both against this list). A cell runs every seed of its
# profile (params/05_residual_rl.yaml) and writes results/<profile>/runs/<cell>/.
cells:
  lift-gmm_ours-distance: {base: lift-gmm, method: ours-distance, condition: default}
  lift-gmm_rpl: {base: lift-gmm, method: rpl, condition: default}
  can-gmm_ours-distance: {base: can-gmm, method: ours-distance, condition: default}
  can-gmm_rpl: {base: can-gmm, method: rpl, condition: default}
  square-gmm_ours-distance: {base: square-gmm, method: ours-distance, condition: default}
  square-gmm_rpl: {base: square-gmm, method: rpl, condition: default}
  lift-gmm_policy-decorator: {base: lift-gmm, method: policy-decorator, condition: default}
  can-gmm_policy-decorator: {base: can-gmm, method: policy-decorator, condition: default}
  square-gmm_policy-decorator: {base: square-gmm, method: policy-decorator, condition: default}
  lift-gmm_ibrl: {base: lift-gmm, method: ibrl, condition: default}
  can-gmm_ibrl: {base: can-gmm, method: ibrl, condition: default}
  square-gmm_ibrl: {base: square-gmm, method: ibrl, condition: default}
  lift-gmm_ibrl-rpl: {base: lift-gmm, method: ibrl-rpl, condition: default}
  can-gmm_ibrl-rpl: {base: can-gmm, method: ibrl-rpl, condition: default}
  square-gmm_ibrl-rpl: {base: square-gmm, method: ibrl-rpl, condition: default}
  can-diffusion_ours-distance: {base: can-diffusion, method: ours-distance, condition: default}
  can-diffusion_ours-ensemble: {base: can-diffusion, method: ours-ensemble, condition: default}
  can-diffusion_rpl: {base: can-diffusion, method: rpl, condition: default}
  can-diffusion_policy-decorator: {base: can-diffusion, method: policy-decorator, condition: default}
  can-diffusion_ibrl: {base: can-diffusion, method: ibrl, condition: default}
  can-diffusion_dppo: {base: can-diffusion, method: dppo, condition: default}
  square-diffusion_ours-distance: {base: square-diffusion, method: ours-distance, condition: default}
  square-diffusion_ours-ensemble: {base: square-diffusion, method: ours-ensemble, condition: default}
  square-diffusion_rpl: {base: square-diffusion, method: rpl, condition: default}
  square-diffusion_policy-decorator: {base: square-diffusion, method: policy-decorator, condition: default}
  square-diffusion_ibrl: {base: square-diffusion, method: ibrl, condition: default}
  square-diffusion_dppo: {base: square-diffusion, method: dppo, condition: default}
  lift-gmm_rpl_residual-critic: {base: lift-gmm, method: rpl, condition: residual-critic}
  lift-mlp_rpl: {base: lift-mlp, method: rpl, condition: default}
  lift-mlp_rpl_residual-critic: {base: lift-mlp, method: rpl, condition: residual-critic}
  lift-gmm_ours-distance_tau-minimum: {base: lift-gmm, method: ours-distance, condition: tau-minimum}
  lift-gmm_ours-distance_tau-constant: {base: lift-gmm, method: ours-distance, condition: tau-constant}
  lift-gmm_ours-distance_decay-fast: {base: lift-gmm, method: ours-distance, condition: decay-fast}
  lift-gmm_ours-distance_decay-slow: {base: lift-gmm, method: ours-distance, condition: decay-slow}
  kitchen-complete-diffusion_ours-distance: {base: kitchen-complete-diffusion, method: ours-distance, condition: default}
  kitchen-complete-diffusion_ours-ensemble: {base: kitchen-complete-diffusion, method: ours-ensemble, condition: default}
  kitchen-complete-diffusion_rpl: {base: kitchen-complete-diffusion, method: rpl, condition: default}
  kitchen-complete-diffusion_policy-decorator: {base: kitchen-complete-diffusion, method: policy-decorator, condition: default}
  kitchen-complete-diffusion_ibrl: {base: kitchen-complete-diffusion, method: ibrl, condition: default}
  kitchen-complete-diffusion_dppo: {base: kitchen-complete-diffusion, method: dppo, condition: default}
  kitchen-partial-diffusion_ours-distance: {base: kitchen-partial-diffusion, method: ours-distance, condition: default}
  kitchen-partial-diffusion_ours-ensemble: {base: kitchen-partial-diffusion, method: ours-ensemble, condition: default}
  kitchen-mixed-diffusion_ours-distance: {base: kitchen-mixed-diffusion, method: ours-distance, condition: default}
  kitchen-mixed-diffusion_ours-ensemble: {base: kitchen-mixed-diffusion, method: ours-ensemble, condition: default}
