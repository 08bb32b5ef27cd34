# Parameters of notebooks/07_threshold_ablations.py: the run cells (notebook 05) compared.
strategies:
  exponential to 0: lift-gmm_ours-distance
  exponential to 0.25 U: lift-gmm_ours-distance_tau-minimum
  constant U: lift-gmm_ours-distance_tau-constant
decay_rates: [lift-gmm_ours-distance_decay-fast, lift-gmm_ours-distance, lift-gmm_ours-distance_decay-slow]
target_success: 0.95
