# Parameters of notebooks/05_residual_rl.py; the cell (base, method, condition) comes from the
# DVC foreach. `run` holds the paper's budgets (docs/paper_notes.md: Lift 5e5, Can 1.1e6,
# Square 1.75e6, Kitchen 9e5 env steps; 5 seeds; evaluation every 50k steps over 20 episodes) and
# its decay rates (Table 3; it gives none for Kitchen partial and mixed, which take Kitchen
# Complete's); `profiles` scales them down. U is always the calibrated one (notebook 04).
run:  # a cell's settings, as uarrl.experiments.runs.cell_specs takes them (the notebook's `run`)
  seeds: [0, 1, 2, 3, 4]
  total_steps: {lift-gmm: 500000, can-gmm: 1100000, square-gmm: 1750000, lift-mlp: 500000, can-diffusion: 1000000,
                square-diffusion: 2400000, kitchen-complete-diffusion: 900000, kitchen-partial-diffusion: 900000,
                kitchen-mixed-diffusion: 900000}
  eval_every: 50000
  eval_episodes: 20
  decay_rate: {lift-gmm: 200000, can-gmm: 75000, square-gmm: 150000, lift-mlp: 200000,
               can-diffusion: {distance: 400000, ensemble: 500000}, square-diffusion: {distance: 1000000, ensemble: 750000},
               kitchen-complete-diffusion: 200000, kitchen-partial-diffusion: 200000, kitchen-mixed-diffusion: 200000}
  checkpoint_every: 10000
  sac: {}  # uarrl.agent.SACConfig defaults: the paper's Appendix C (also Policy Decorator's and RPL's learner)
  sac_by_base:  # the paper's Kitchen networks and learning rates (Appendix C, Table "Hyperparameters")
    kitchen-complete-diffusion: &kitchen_sac {hidden_sizes: [256, 256, 256], actor_lr: 1.0e-5, critic_lr: 1.0e-3}
    kitchen-partial-diffusion: *kitchen_sac
    kitchen-mixed-diffusion: *kitchen_sac
  policy_decorator:  # residual bound alpha (SACConfig.residual_scale) and horizon H of progressive exploration, from the
    # paper's Appendix D grid (Kitchen Complete, where the paper names no winner of its grid alpha {0.1, 0.2, 0.3} x
    # H {400k, 600k}: the first)
    residual_scale: {lift-gmm: 0.1, can-gmm: 0.1, square-gmm: 0.05, lift-mlp: 0.1, can-diffusion: 0.2, square-diffusion: 0.05,
            kitchen-complete-diffusion: 0.1}
    H: {lift-gmm: 400000, can-gmm: 600000, square-gmm: 750000, lift-mlp: 400000, can-diffusion: 400000,
        square-diffusion: 500000, kitchen-complete-diffusion: 400000}
  ibrl: {}  # uarrl.baselines.ibrl.IBRLConfig defaults: IBRL's (1024-wide, 5 critics, beta 10)
  dppo: {}  # uarrl.baselines.dppo.DPPOConfig defaults: DPPO's robomimic state settings
  conditions:
    default: {}
    residual-critic: {sac: {critic_input: residual}}  # Q(s, a_r) of the original residual RL (Eq. 7)
    tau-minimum: {minimum: 0.25}  # tau decays to 0.25 U instead of 0
    tau-constant: {schedule: constant}  # tau stays at U
    decay-fast: {decay_scale: 0.25}
    decay-slow: {decay_scale: 2.5}
    # the rest of Appendix D's Policy Decorator grid (run a cell with -p condition alpha-0.05 ...)
    alpha-0.05: {sac: {residual_scale: 0.05}}
    alpha-0.2: {sac: {residual_scale: 0.2}}
    alpha-0.3: {sac: {residual_scale: 0.3}}
    alpha-0.5: {sac: {residual_scale: 0.5}}
    H-600k: {H: 600000}
    H-800k: {H: 800000}
    H-1M: {H: 1000000}
    # the committed Lift result: until success 0.95 (stage long@..., frozen: hours of CPU)
    long: {seeds: [0, 1, 2], total_steps: 300000, eval_every: 10000, eval_episodes: 20, decay_rate: 200000}
    # the same with the residual bounded as Policy Decorator bounds it (a_b + 0.1 a_r): the unbounded one's
    # critic overestimates where the residual acts and the runs collapse; bounded, they dip and recover
    long-bounded: {seeds: [0, 1, 2], total_steps: 200000, eval_every: 10000, eval_episodes: 20, decay_rate: 200000,
                   sac: {residual_scale: 0.1}}
    # the critic ablation at a budget this machine allows (3 seeds x 5e4 steps; with method rpl, as the paper)
    critic-long: {seeds: [0, 1, 2], total_steps: 50000, eval_every: 5000, eval_episodes: 20}
    critic-long-residual: {seeds: [0, 1, 2], total_steps: 50000, eval_every: 5000, eval_episodes: 20,
                           sac: {critic_input: residual}}
    # Franka Kitchen (Complete, Partial, Mixed) against its base at a budget this machine allows (3 seeds x 2e4 steps);
    # IBRL 256 wide, as in baselines-short below
    short: &short {seeds: [0, 1, 2], total_steps: 20000, eval_every: 5000, eval_episodes: 20, ibrl: {hidden_sizes: [256, 256]}}
    short-bounded: {<<: *short, sac: {residual_scale: 0.1}}  # the residual bounded (a_b + 0.1 a_r), as on Lift and Can
    # the baselines on Lift at a budget this machine allows (3 seeds x 3e4 steps); IBRL's networks 256 wide, as in the
    # quick profile: its 1024-wide five-critic update runs 4.9 times a second on a CPU core, against 39 at 256
    baselines-short: &baselines_short {seeds: [0, 1, 2], total_steps: 30000, eval_every: 5000, eval_episodes: 20,
                                       ibrl: {hidden_sizes: [256, 256]}}
    # ours and RPL beside them with the residual bounded (a_b + 0.1 a_r), as their rows in Lift's table (long-bounded)
    baselines-short-bounded: {<<: *baselines_short, sac: {residual_scale: 0.1}}
  horizon: null  # the task's own horizon (robomimic's)
target_success: 0.95
workers: 2
# where the runs execute: local worker processes, or one task per run on a Ray cluster (docs/cluster.md); either
# gives the same records, so neither is a DVC param of the run stages (switching reruns nothing)
executor: local  # local | ray
ray: {address: null, num_cpus: 1, num_gpus: 0, storage: null, max_retries: 3}  # uarrl.experiments.cluster.RayConfig
device: auto
study: null  # the pipeline's folders (an interactive run of the notebook writes to the study `scratch`)
profiles:
  paper: {}  # the values above
  quick:  # the main job: every run's first 2e3 env steps with the paper's settings, 5 seeds (its 4 Lift cells' times:
    # results/quick/stage_times.csv); the paper grid's cells (paper/dvc.yaml) alike, hours in all
    run:
      seeds: [0, 1, 2, 3, 4]
      total_steps: 2000  # every base: updates from step 1000 (SACConfig.learning_starts), RPL's fall shows by 2e3
      eval_every: 1000
      eval_episodes: 10  # 50 episodes per point over the 5 seeds
      ibrl: {hidden_sizes: [256, 256]}  # 1024-wide ensembles are GPU-sized: 4.9 updates a second on a CPU core
      dppo: {n_steps: 500}  # four PPO updates in 2e3 steps
    workers: 3  # 5 seeds on 2 cores: 3 then 2 runs side by side keep both cores busy (2 at a time idles one for the fifth)
  smoke:
    run:
      seeds: [0]  # one run a cell: the smoke pipeline checks plumbing (seed aggregation: tests/test_results.py)
      total_steps: 40  # every base; so are decay_rate and H
      eval_every: 20
      eval_episodes: 1
      decay_rate: 20
      sac: {learning_starts: 10, batch_size: 8, hidden_sizes: [16, 16]}
      sac_by_base: {kitchen-complete-diffusion: {hidden_sizes: [16, 16]}, kitchen-partial-diffusion: {hidden_sizes: [16, 16]},
                    kitchen-mixed-diffusion: {hidden_sizes: [16, 16]}}
      policy_decorator: {H: 40}
      ibrl: {learning_starts: 10, batch_size: 8, hidden_sizes: [16, 16]}
      dppo: {n_steps: 10, minibatch_size: 8, update_epochs: 1, critic_warmup_updates: 1, critic_hidden_sizes: [16]}
      horizon: 10  # short episodes: the pipeline's tests are about plumbing, not learning
    workers: 1  # 40-step runs: spawning a process per seed would cost more than it saves
