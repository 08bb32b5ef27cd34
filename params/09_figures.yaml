# Parameters of notebooks/09_figures.py: the panels of the GMM figure, each {curve label: run cell}.
panels:
  Lift (MH):
    ours (distance): lift-gmm_ours-distance
    RPL: lift-gmm_rpl
  Can (MH):
    ours (distance): can-gmm_ours-distance
    RPL: can-gmm_rpl
  Square (PH):
    ours (distance): square-gmm_ours-distance
    RPL: square-gmm_rpl
target_success: 0.95
