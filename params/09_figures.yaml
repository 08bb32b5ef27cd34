# Parameters of notebooks/09_figures.py: the panels of the GMM and diffusion figures, each {curve label: run cell}.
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
diffusion_panels:  # Fig. 4: the diffusion base policies (DPPO's robomimic MH data)
  Can (MH):
    ours (distance): can-diffusion_ours-distance
    ours (ensemble): can-diffusion_ours-ensemble
    RPL: can-diffusion_rpl
    Policy Decorator: can-diffusion_policy-decorator
    IBRL: can-diffusion_ibrl
    DPPO: can-diffusion_dppo
  Square (MH):
    ours (distance): square-diffusion_ours-distance
    ours (ensemble): square-diffusion_ours-ensemble
    RPL: square-diffusion_rpl
    Policy Decorator: square-diffusion_policy-decorator
    IBRL: square-diffusion_ibrl
    DPPO: square-diffusion_dppo
target_success: 0.95
