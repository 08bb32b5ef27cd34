# Parameters of notebooks/08_kitchen.py: the curves of each panel, {curve label: run cell}.
complete_panels:  # Fig. 4's Kitchen Complete panel: normalized reward vs env steps
  Kitchen Complete:
    ours (distance): kitchen-complete-diffusion_ours-distance
    ours (ensemble): kitchen-complete-diffusion_ours-ensemble
    RPL: kitchen-complete-diffusion_rpl
    Policy Decorator: kitchen-complete-diffusion_policy-decorator
    IBRL: kitchen-complete-diffusion_ibrl
    DPPO: kitchen-complete-diffusion_dppo
ablation_panels:  # the Kitchen ablation figure: distance to data vs ensemble variance on play data
  Kitchen Partial:
    ours (distance): kitchen-partial-diffusion_ours-distance
    ours (ensemble): kitchen-partial-diffusion_ours-ensemble
  Kitchen Mixed:
    ours (distance): kitchen-mixed-diffusion_ours-distance
    ours (ensemble): kitchen-mixed-diffusion_ours-ensemble
target_score: 0.95
