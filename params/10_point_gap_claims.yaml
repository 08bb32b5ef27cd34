# Parameters of notebooks/10_point_gap_claims.py: the threshold's claims on PointGap under drift (a teaching
# figure). Each setting is a set of uarrl.experiments.teaching.TeachingSpec overrides on top of `common`; a label
# in both groups is one setting, run once. The strategies differ in the share of base actions (constant U: ~0.6 to
# the end; to 0: ~0.3), not in success (all ~0.97 at 6e3 steps, 5 seeds): see the notebook's introduction.
seeds: [0, 1, 2, 3, 4]
common: {drift: 0.03, total_steps: 8000, eval_every: 1000, eval_episodes: 50}
strategies:
  to 0, decay rate 5000: {}
  to 0.5 U: {minimum: 0.5}  # reached at step 3466 (0.25 U would be reached only after 6.9e3)
  constant U: {schedule: constant}
decay_rates:
  decay rate 1500: {decay_rate: 1500}
  to 0, decay rate 5000: {}
  decay rate 20000: {decay_rate: 20000}
target_success: 0.95
workers: 2
profiles:
  paper: {}
  quick:  # 25 runs of about a minute each, two at a time
    common: {total_steps: 6000, eval_episodes: 30}
  smoke:  # plumbing: tiny runs
    seeds: [0]
    common: {total_steps: 60, eval_every: 30, eval_episodes: 2, num_demos: 5, bc_steps: 20, hidden: 8}
    workers: 1
