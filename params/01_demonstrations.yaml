# Parameters of notebooks/01_demonstrations.py (the task comes from the DVC foreach).
# robomimic's sizes: 200 proficient (PH) and 300 multi-human (MH) demonstrations per task.
num_ph: 200
num_mh: 300
seed: 0
workers: 2
profiles:
  quick: {}  # robomimic's sizes, as the paper profile: the main job trains Lift's GMM base on them (3 min for Lift)
  smoke: {num_ph: 2, num_mh: 6, workers: 1}  # 8 episodes: two worker processes would cost more than they save
