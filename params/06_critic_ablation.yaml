# Parameters of notebooks/06_critic_ablation.py: which run cells (notebook 05) form each panel.
panels:
  GMM base (stochastic):
    combined Q(s, a_b + a_r): lift-gmm_rpl
    residual Q(s, a_r): lift-gmm_rpl_residual-critic
  MLP base (deterministic):
    combined Q(s, a_b + a_r): lift-mlp_rpl
    residual Q(s, a_r): lift-mlp_rpl_residual-critic
target_success: 0.95
