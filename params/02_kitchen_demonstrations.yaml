# Parameters of notebooks/02_kitchen_demonstrations.py: episodes per Franka Kitchen dataset.
# Minari's D4RL kitchen sizes: complete 19 demonstrations; partial and mixed 621 episodes each.
episodes: {complete: 19, partial: 621, mixed: 621}
full_share: 0.25  # partial: the share of episodes performing the four targets in order
seed: 0
workers: 2
profiles:
  quick: {episodes: {complete: 20, partial: 20, mixed: 20}}
  smoke: {episodes: {complete: 2, partial: 2, mixed: 2}, workers: 1}
