# Parameters of notebooks/03_uncertainty_calibration.py: which base policies of notebook 02 to
# calibrate, and the quantile of U(s) on successful episodes' states that sets U.
policies: [lift-gmm, can-gmm, square-gmm, can-diffusion, square-diffusion, kitchen-complete-diffusion,
           kitchen-partial-diffusion, kitchen-mixed-diffusion]
quantile: 0.9
seed: 0
device: auto
table_policies: [lift-gmm, can-gmm, square-gmm, lift-mlp, can-diffusion, square-diffusion, kitchen-complete-diffusion,
                 kitchen-partial-diffusion, kitchen-mixed-diffusion]
