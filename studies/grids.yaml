# Learner studies (issue 36): `python studies/run_study.py <grid>`. Each grid runs every method x setting x
# seed on one base policy of the paper profile; a setting is a notebook-04 condition (RunSpec fields, `sac`
# overriding SACConfig). Records: results/paper/studies/<grid>/runs/; summary: studies/summarize.py <grid>.
h1-noise:
  about: >-
    Hypothesis 1: the residual explores with near-uniform noise (log-std head at its default init, a
    pre-squash std near 1) and the critic it trains on that data is flat. Start the noise small, or fix it.
    With RPL (the residual acts at every step) the default collapses Lift-GMM to 0 by 5e3 steps
    (results/paper/critic_long/), so a short budget screens.
  base: lift-gmm
  methods: [rpl]
  seeds: [0, 1]
  total_steps: 15000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000  # the critic is read from the last checkpoint: the first episode end after a multiple
  settings:
    std0.1: {sac: {init_log_std: -2.302585}}  # log 0.1
    std0.03: {sac: {init_log_std: -3.506558}}  # log 0.03
    std0.1-fixed: {sac: {init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}
