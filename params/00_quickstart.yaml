# Parameters of notebooks/00_quickstart.py (papermill). Defaults: about 1 minute on 2 CPU cores.
num_demos: 50
bc_steps: 3000
quantile: 0.95
decay_rate: 5000
total_steps: 8000
eval_every: 1000
eval_episodes: 50
hidden: 64
seed: 0
device: auto
figures_dir: ../figures  # the pipeline's outputs (an interactive run of the notebook writes to runs/scratch/)
results_path: ../results/quickstart.json
