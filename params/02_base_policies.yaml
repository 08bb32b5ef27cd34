# Parameters of notebooks/02_base_policies.py. One spec per base policy
# (uarrl.experiments.base_policies.BasePolicySpec): dataset ph/mh, optional filter_key and
# num_demos, behaviour-cloning steps, ensemble size. Chosen with benchmarks/base_policy_sweep.py
# (evaluation seed 0) to start near the paper's base success; measured here on eval_seed.
policies:
  lift-gmm: {task: lift, kind: gmm, dataset: mh, steps: 1000}
eval_episodes: 50
eval_seed: 1
curve_points: 0
curve_episodes: 10
workers: 2
device: auto
