# Parameters of notebooks/03_base_policies.py (the policy `name` comes from the DVC foreach).
# One spec per base policy (uarrl.experiments.base_policies.BasePolicySpec): dataset ph/mh,
# optional filter_key and num_demos, behaviour-cloning steps, ensemble size. Chosen with
# studies/base_policy_sweep.py (evaluation seed 0) to start near the paper's base success;
# measured on eval_seed.
policies:
  lift-gmm: {task: lift, kind: gmm, dataset: mh, filter_key: train, steps: 1000}
  can-gmm: {task: can, kind: gmm, dataset: mh, filter_key: train, steps: 3900}
  square-gmm: {task: square, kind: gmm, dataset: ph, filter_key: train, steps: 5000, lr: 0.001}
  lift-mlp: {task: lift, kind: mlp, dataset: ph, filter_key: train, steps: 1500}
  can-diffusion: {task: can, kind: diffusion, dataset: mh, filter_key: train, steps: 7500, ensemble: 5}
  square-diffusion: {task: square, kind: diffusion, dataset: mh, filter_key: train, steps: 5000, ensemble: 5}
  # Franka Kitchen: diffusion ensembles on the D4RL-like datasets of notebook 02, trained as DPPO trains
  # its gym-suite (D4RL) diffusion policies: lr 1e-3 with a cosine decay to 1e-4. One member on Kitchen Complete:
  # 0.56 at 40k steps, against 0.475 at a constant 1e-3 and 0.24 at robomimic's 1e-4
  # (results/benchmarks/base_policy_sweep_kitchen-complete*.json)
  kitchen-complete-diffusion: {task: kitchen-complete, kind: diffusion, dataset: complete, steps: 40000, lr: 0.001,
                               lr_min: 0.0001, ensemble: 5}
  kitchen-partial-diffusion: {task: kitchen-partial, kind: diffusion, dataset: partial, steps: 40000, lr: 0.001,
                              lr_min: 0.0001, ensemble: 5}
  kitchen-mixed-diffusion: {task: kitchen-mixed, kind: diffusion, dataset: mixed, steps: 40000, lr: 0.001,
                            lr_min: 0.0001, ensemble: 5}
eval_episodes: 50
eval_seed: 1
curve_points: 4
curve_episodes: 10
workers: 2
device: auto
profiles:
  quick:  # Lift's GMM (the main job's base) as in the paper profile; the paper grid's others a sixth to two fifths
    # of the steps (GMM training dominated the quick base policies)
    policies:
      can-gmm: {steps: 800}
      square-gmm: {steps: 800}
      lift-mlp: {steps: 600}
      can-diffusion: {steps: 1500, ensemble: 2}
      square-diffusion: {steps: 1500, ensemble: 2}
      # kitchen: every env step samples 20 denoising passes per member (ensemble variance: all of them),
      # so the quick kitchen policies are narrower and pairs: 12 kitchen stages must fit the hour
      kitchen-complete-diffusion: {steps: 1000, ensemble: 2, policy_kwargs: {hidden_sizes: [256, 256, 256]}}
      kitchen-partial-diffusion: {steps: 1000, ensemble: 2, policy_kwargs: {hidden_sizes: [256, 256, 256]}}
      kitchen-mixed-diffusion: {steps: 1000, ensemble: 2, policy_kwargs: {hidden_sizes: [256, 256, 256]}}
    # the paper profile's 50 evaluation episodes: U is calibrated on their states (notebook 04), and the main
    # job's figure marks the base's success; no success-during-training curve
    curve_points: 0
  smoke:
    policies:
      lift-gmm: {steps: 4, policy_kwargs: {hidden_size: 8, num_layers: 1, seq_len: 4}}
      can-gmm: {steps: 4, policy_kwargs: {hidden_size: 8, num_layers: 1, seq_len: 4}}
      square-gmm: {steps: 4, policy_kwargs: {hidden_size: 8, num_layers: 1, seq_len: 4}}
      lift-mlp: {steps: 4, policy_kwargs: {hidden_sizes: [8]}}
      can-diffusion: {steps: 4, ensemble: 2, policy_kwargs: {hidden_sizes: [8]}}
      square-diffusion: {steps: 4, ensemble: 2, policy_kwargs: {hidden_sizes: [8]}}
      kitchen-complete-diffusion: {steps: 4, ensemble: 2, policy_kwargs: {hidden_sizes: [8]}}
      kitchen-partial-diffusion: {steps: 4, ensemble: 2, policy_kwargs: {hidden_sizes: [8]}}
      kitchen-mixed-diffusion: {steps: 4, ensemble: 2, policy_kwargs: {hidden_sizes: [8]}}
    eval_episodes: 2
    horizon: 40  # plumbing only: 40-step evaluation episodes instead of the task's hundreds
    curve_points: 0
    workers: 1
