# Parameters of notebooks/09_figures.py: the panels of the GMM figure, each {curve label: run cell}.
panels:
  Lift (MH):
    ours (distance): lift-gmm_ours-distance
    RPL: lift-gmm_rpl
    Policy Decorator: lift-gmm_policy-decorator
    IBRL: lift-gmm_ibrl
    IBRL-RPL: lift-gmm_ibrl-rpl
  Can (MH):
    ours (distance): can-gmm_ours-distance
    RPL: can-gmm_rpl
    Policy Decorator: can-gmm_policy-decorator
    IBRL: can-gmm_ibrl
    IBRL-RPL: can-gmm_ibrl-rpl
  Square (PH):
    ours (distance): square-gmm_ours-distance
    RPL: square-gmm_rpl
    Policy Decorator: square-gmm_policy-decorator
    IBRL: square-gmm_ibrl
    IBRL-RPL: square-gmm_ibrl-rpl
target_success: 0.95
