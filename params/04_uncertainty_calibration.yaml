# Parameters of notebooks/04_uncertainty_calibration.py: the base policies of notebook 03 to
# calibrate, per family (the DVC stages calibration_lift, the main job's, and paper/dvc.yaml's
# calibration_robosuite and calibration_kitchen set `family`), and the quantile of U(s) on successful
# episodes' states that sets U.
family: lift
policies:
  lift: [lift-gmm]
  robosuite: [can-gmm, square-gmm, lift-mlp, can-diffusion, square-diffusion]
  kitchen: [kitchen-complete-diffusion, kitchen-partial-diffusion, kitchen-mixed-diffusion]
quantile: 0.9
seed: 0
device: auto
