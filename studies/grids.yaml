# Learner studies (issue 36): `python studies/run_study.py <grid>`. Each grid runs every method x setting x
# seed on one base policy of the paper profile; a setting is a notebook-05 condition (RunSpec fields, `sac`
# overriding SACConfig). Records: results/paper/studies/<grid>/records/; summary: studies/summarize.py <grid>.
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
    default: {}  # the same code's reference: the log-std head's default initialisation
    std0.1: {sac: {init_log_std: -2.302585}}  # log 0.1
    std0.1-fixed: {sac: {init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}  # no entropy drift
h2-episode-ends:
  about: >-
    Hypothesis 2: the authors' code stored time-outs as terminal and bootstrapped successes
    (docs/authors_code.md). A fidelity probe: does learning on their value scale hold Lift up?
  base: lift-gmm
  methods: [rpl]
  seeds: [0, 1]
  total_steps: 15000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    authors-ends: {sac: {timeout_terminal: true, success_terminal: false}}
h3-networks:
  about: >-
    Hypothesis 3: the authors' networks, one departure at a time: tanh activations, actor dropout 0.5,
    learning rates warmed up over 2000 updates, the actor on the mean of the critics. (Their std clip,
    [1e-5, 5], differs from the default [e^-5, e^2] only where the std never goes here.)
  base: lift-gmm
  methods: [rpl]
  seeds: [0, 1]
  total_steps: 15000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    tanh: {sac: {activation: tanh}}
    dropout0.5: {sac: {actor_dropout: 0.5}}
    warmup2000: {sac: {lr_warmup: 2000}}
    actor-mean: {sac: {actor_q: mean}}
h4-recipe:
  about: >-
    Hypothesis 4, first part: the authors' target has no entropy term. With the soft backup, a time-out
    after 300 steps of entropy bonus is worth more than a success that ends the episode (the default's
    critic: Q 1.2 on time-outs whose return is 0), so the residual learns to avoid success. Alone, and
    with the noise fixed small.
  base: lift-gmm
  methods: [rpl]
  seeds: [0, 1]
  total_steps: 15000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    no-backup-entropy: {sac: {backup_entropy: false}}
    no-backup-entropy-std0.1-fixed: {sac: {backup_entropy: false, init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}
h5-additions:
  about: >-
    Hypothesis 5: additions that keep a critic honest under sparse rewards: a slower actor (lr 1e-5, one
    actor update per 4 critic updates) and the target clipped to the reward's range [0, 1].
  base: lift-gmm
  methods: [rpl]
  seeds: [0, 1]
  total_steps: 15000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    slow-actor: {sac: {actor_lr: 1.0e-5, actor_every: 4}}
    target-clip: {sac: {target_clip: [0.0, 1.0]}}
    # with the noise fixed at 0.1 and no entropy term in the target (h1, h4): neither alone holds Lift, and
    # with the noise fixed the deterministic residual still reaches |a_r| ~ 0.4 per dimension by 6e3 steps
    slow-actor-std0.1-fixed-noent: {sac: {actor_lr: 1.0e-5, actor_every: 4, backup_entropy: false,
                                          init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}
    # the residual pulled to 0 (an addition): a constant a_r of 0.03 per dimension halves the base's success
    # (studies/residual_sensitivity.py), and the learned one drifts to 0.05-0.3
    l2-std0.1-fixed-noent: {sac: {residual_l2: 1.0, backup_entropy: false,
                                  init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}
h6-ours:
  about: >-
    The paper's method (ours, distance to data, the residual unbounded) with what slowed the residual's
    drift most in the RPL screens: the noise fixed at 0.1, no entropy term in the target, a 40x slower actor
    (h5). RPL collapses Lift with it too (0.1 / 0.05 at 1e4), but there the residual acts at every step;
    ours gates it to the states far from the demonstrations.
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 30000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    slow-actor-std0.1-fixed-noent: {sac: {actor_lr: 1.0e-5, actor_every: 4, backup_entropy: false,
                                          init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}
h7-full-recipe:
  about: >-
    Hypothesis 4 whole: the authors' update recipe together (8 critic and 2 actor updates per env step,
    10 critics with the target's minimum over a random 2, a 10k-step critic-only burn-in, no entropy term in
    the target) at their Can script's batch of 64 (at 256 it runs at half the speed here), with the noise
    fixed at 0.1 (h1: the default's near-uniform noise breaks Lift wherever the residual acts). On ours, the
    paper's method, the residual unbounded.
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 30000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    full-b64-std0.1-fixed: {sac: {utd_ratio: 8, actor_every: 4, num_critics: 10, critic_subset: 2,
                                  critic_burn_in: 10000, backup_entropy: false, batch_size: 64,
                                  init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}
h8-demos:
  about: >-
    Hypothesis 5 on ours: the critic never sees enough successes to rank actions (one in hundreds of
    transitions; every RPL screen's critic scored successes at 0.00-0.12 for returns of 0.5-0.6), so half of
    each batch comes from the base's demonstrations (RLPD's 50/50; their a_b labelled by running the base
    policy), alone and with 3-step returns (IBRL, RLPD), with the least-drifting learner of the screens (the
    noise fixed at 0.1, no entropy term in the target) at the default update rate (UTD 1). An addition to the
    paper's method, reported beside it.
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 60000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    demos-std0.1-fixed-noent: {sac: {demo_ratio: 0.5, backup_entropy: false,
                                     init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}
    demos-nstep3-std0.1-fixed-noent: {sac: {demo_ratio: 0.5, n_step: 3, backup_entropy: false,
                                            init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}
h9-recipe-anchored:
  about: >-
    h7's recipe held ours at its base's level for 6e4 steps while its critic sank below every return (-1.2
    to -1.9 on every transition, returns 0-0.6): the target's minimum over a random 2 of 10 critics is biased
    low, and with time-outs bootstrapped the bias compounds along each episode. Two anchors: the authors'
    episode ends (time-outs terminal, successes bootstrapped: their code's, h2) and the target clipped to the
    reward's range [0, 1] (an addition).
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 60000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    full-b64-std0.1-fixed-authors-ends: {sac: {utd_ratio: 8, actor_every: 4, num_critics: 10, critic_subset: 2,
                                               critic_burn_in: 10000, backup_entropy: false, batch_size: 64,
                                               init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585],
                                               timeout_terminal: true, success_terminal: false}}
    full-b64-std0.1-fixed-clip: {sac: {utd_ratio: 8, actor_every: 4, num_critics: 10, critic_subset: 2,
                                       critic_burn_in: 10000, backup_entropy: false, batch_size: 64,
                                       init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585],
                                       target_clip: [0.0, 1.0]}}
h10-mean-target:
  about: >-
    The critic alone (studies/critic_fit.py) sank below every return with the minimum of two critics in its
    target and lost its ranking, on fixed data with no actor; with their mean (or one critic) it levelled off
    near the data's values and kept its ranking. Ours with that target (target_q mean, an addition), 3-step
    returns (IBRL, RLPD), the noise fixed at 0.1 and no entropy term (the least-drifting learner of the
    screens), at the default update rate, no demonstrations in the buffer (the paper's).
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 60000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    mean-nstep3-std0.1-fixed-noent: {sac: {target_q: mean, n_step: 3, backup_entropy: false,
                                           init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}
h11-mean-explore:
  about: >-
    h10's learner (the mean of two critics in the target, 3-step returns, the noise fixed at 0.1, no entropy
    term) held ours at its base's level to 1e5 steps with its critic near the returns, while its
    deterministic residual shrank to 0.0004 per dimension: no drift left, and nothing learned. The paper's
    curve dips (to ~0.47) before it climbs, as a residual that explores widely would. Two ways to explore
    more on the mean target: the paper's learner otherwise unchanged (the std learned against its entropy
    target, the entropy term in the target), and h10's with the noise fixed at 0.3.
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 60000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    mean: {sac: {target_q: mean}}
    mean-nstep3-std0.3-fixed-noent: {sac: {target_q: mean, n_step: 3, backup_entropy: false,
                                           init_log_std: -1.203973, log_std_bounds: [-1.203973, -1.203973]}}
h12-bound:
  about: >-
    The issue's fallback question: with the exploration noise fixed, how large a bound on the residual still
    learns? Policy Decorator's bound of 0.1 (executed a_b + 0.1 a_r) on the paper's learner dipped to 0.35 and
    came back to 0.80-0.95 by 1.8e5-2e5 steps (results/paper/lift_long_bounded/), but there the bound also
    shrank the learned std's near-uniform noise tenfold; unbounded, the same learner fell to 0.00 by 1.1e5.
    Here the noise is fixed (pre-squash std 0.1, no entropy term in the target, as h1/h4 fix it) and the
    bound is 0.3 or 0.5; the paper's learner otherwise (two critics, the minimum in the target, 1-step).
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 200000
  eval_every: 10000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    scale0.3-std0.1-fixed-noent: {sac: {residual_scale: 0.3, backup_entropy: false,
                                        init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}
    scale0.5-std0.1-fixed-noent: {sac: {residual_scale: 0.5, backup_entropy: false,
                                        init_log_std: -2.302585, log_std_bounds: [-2.302585, -2.302585]}}
h13-normalized:
  about: >-
    The learner saw raw states, while the base policy and Eq. 3 standardise them: on Lift the features that
    decide a grasp and a lift vary by millimetres (the cube's height: std 0.003 over the demonstrations; the
    fingers' opening: 0.007; the cube's position: 0.02) beside quaternion parts of 0.3-0.7, and a network at its
    default initialisation, its first layer's weights ~0.2, is nearly blind to them: a critic that cannot tell
    the states apart gives every state the same action gradient, and a residual that follows it drifts as a
    constant, what every probe saw. Ours with the states standardised by the base's normaliser
    (normalize_obs, an addition): on the paper's learner, and on h10's (the mean target, 3-step returns, the
    noise fixed at 0.1, no entropy term); and h10's with the noise fixed at 0.3, where on raw states (h11) the
    mean target overvalued the residual's actions and the residual drifted: does a critic that tells the states
    apart value wider exploration right?
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 60000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    normalized: {sac: {normalize_obs: true}}
    normalized-mean-nstep3-std0.1-fixed-noent: {sac: {normalize_obs: true, target_q: mean, n_step: 3,
                                                      backup_entropy: false, init_log_std: -2.302585,
                                                      log_std_bounds: [-2.302585, -2.302585]}}
    normalized-mean-nstep3-std0.3-fixed-noent: {sac: {normalize_obs: true, target_q: mean, n_step: 3,
                                                      backup_entropy: false, init_log_std: -1.203973,
                                                      log_std_bounds: [-1.203973, -1.203973]}}
h14-authors-ends:
  about: >-
    Hypothesis 2 on ours, where the authors' method learned: their code stored time-outs as terminal and
    bootstrapped successes (docs/authors_code.md), so a success's value climbs towards 1 / (1 - gamma) while a
    time-out is pinned at 0, a gap far larger than the correct semantics' ~0.5 against ~0.2 that every critic here
    struggled to keep. Their target (no entropy term) with their episode ends; the paper's learner otherwise (the
    std learned, two critics and their minimum, one update per step). A fidelity check, never the default unless
    the evidence says so.
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 60000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    authors-ends-noent: {sac: {timeout_terminal: true, success_terminal: false, backup_entropy: false}}
h15-authors-networks:
  about: >-
    Hypothesis 3 on ours, where the authors' method learned (h3's RPL screens were never run): their networks
    together, tanh activations in actor and critic, actor dropout 0.5 (also when sampling a'_r for the target),
    learning rates warmed up over 2000 updates, the actor on the mean of the critics; the paper's learner
    otherwise (the std learned, two critics, the minimum in the target, one update per step). Every unbounded
    learner so far either shrank its residual to ~0 or committed ~0.5 per dimension that its critic overvalued;
    a ReLU critic extrapolates linearly in the action away from the data, a tanh one saturates, and dropout
    smooths the actor and the target's a'_r.
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 60000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    networks: {sac: {activation: tanh, actor_dropout: 0.5, lr_warmup: 2000, actor_q: mean}}
h16-gated:
  about: >-
    Where the gate is closed the residual never acts and the critic has seen a_b only, yet the paper's updates
    use a_b + a_r there: Eq. 9's target bootstraps from Q(s', a'_b + a'_r) at every s', the critic's
    extrapolation wherever the gate stayed closed, and Eq. 11 moves the actor in states it never acts in, whose
    residual then acts as tau falls and the gate opens. The committed residuals the paper's learner reached
    (0.5-0.6 per dimension, mostly varying with the state: h11, h13, h14) and its critics' overvaluation of
    every transition fit that. Here the updates follow the gated policy that acts, at tau now (an addition:
    `gated_target`, a'_c = a'_b where U(s') < tau; `gated_actor`, Eq. 11 over the states where the residual
    acts); the paper's learner otherwise.
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 60000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    gated: {sac: {gated_target: true, gated_actor: true}}
h17-authors-all:
  about: >-
    Hypotheses 3 and 4 together, as the authors' code runs them: their update recipe (8 critic and 2 actor
    updates per env step, 10 critics with the target's minimum over a random 2, a 10k-step critic-only burn-in,
    no entropy term in the target), their networks (tanh, actor dropout 0.5, learning rates warmed up over 2000
    updates, the actor on the mean of the critics, the std clipped to [1e-5, 5]) and the std learned, at their
    Can script's batch of 64. h7 ran the recipe with the noise fixed at 0.1 (h1's screen), which held ours at its
    base with a residual of 0.001: nothing explored. Here nothing of the authors' is left out but their episode
    ends (a bug; h14 ran them).
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 60000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    authors-all-b64: {sac: {utd_ratio: 8, actor_every: 4, num_critics: 10, critic_subset: 2, critic_burn_in: 10000,
                            backup_entropy: false, batch_size: 64, activation: tanh, actor_dropout: 0.5,
                            lr_warmup: 2000, actor_q: mean, log_std_bounds: [-11.512925, 1.609438]}}
h18-bound-learned:
  about: >-
    The fallback question from the other side: h12 fixed the noise (std 0.1, no entropy term) and its residual
    shrank to nothing under bounds of 0.3 and 0.5, holding the base and learning nothing; Policy Decorator's
    bound of 0.1 learned with the paper's learner, its std learned (results/paper/lift_long_bounded/). Here the
    paper's learner, the std learned and the entropy term in the target, under bounds of 0.3 and 0.5: how large a
    bound still lets the exploring residual dip and come back?
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 200000
  eval_every: 10000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    scale0.3: {sac: {residual_scale: 0.3}}
    scale0.5: {sac: {residual_scale: 0.5}}
h19-bound-between:
  about: >-
    Between the bound that learned and those that fell, the std learned: Policy Decorator's 0.1 on the paper's
    learner dipped to 0.35 and came back to 0.80-0.95 by 2e5 (results/paper/lift_long_bounded/), while 0.3 and 0.5
    (h18) fell as the unbounded residual does, once its entropy reached the target and it committed ~0.6 per
    dimension. A bound of 0.2: where between does the committed residual stop breaking what the critic must learn from?
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1]
  total_steps: 200000
  eval_every: 10000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    scale0.2: {sac: {residual_scale: 0.2}}
h20-bound-confirm:
  about: >-
    The one configuration that has learned, on the base h18 and h19 ran on: the paper's learner (the std learned,
    the entropy term in the target) under Policy Decorator's bound a_b + 0.1 a_r, 5 seeds x 2e5 (the issue's Lift
    targets). results/paper/lift_long_bounded/ ran it on an earlier base (3 seeds, last three 0.78-0.93); here the
    bounds 0.1, 0.2 (h19), 0.3 and 0.5 (h18) share one base.
  base: lift-gmm
  methods: [ours-distance]
  seeds: [0, 1, 2, 3, 4]
  total_steps: 200000
  eval_every: 10000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    scale0.1: {sac: {residual_scale: 0.1}}
h21-rpl-bounded:
  about: >-
    RPL beside h20: the same learner and bound (a_b + 0.1 a_r, the std learned) on the same base, 3 of h20's seeds,
    the residual acting at every step. The issue's Lift target asks ours' lowest mean-over-seeds evaluation to lie
    above RPL's; results/paper/lift_long_bounded/ has the pair on an earlier base.
  base: lift-gmm
  methods: [rpl]
  seeds: [0, 1, 2]
  total_steps: 200000
  eval_every: 10000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    scale0.1: {sac: {residual_scale: 0.1}}
h22-critic-bounded-gmm:
  about: >-
    The critic ablation (the paper's Fig. 5) on the learner that learns here: RPL, the residual acting at every step,
    under a_b + 0.1 a_r with the std learned, the residual-action critic Q(s, a_r) on the stochastic GMM base, 3 seeds
    x 1e5. Its other side, the combined-action critic Q(s, a_b + a_r), is h21's first 1e5 steps (the same settings and
    seeds: the same numbers), so it is not run twice. Unbounded, both critics fell to ~0 within 5e3 steps
    (results/paper/critic_long/), so that ablation compared two collapses.
  base: lift-gmm
  methods: [rpl]
  seeds: [0, 1, 2]
  total_steps: 100000
  eval_every: 10000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    residual-scale0.1: {sac: {residual_scale: 0.1, critic_input: residual}}
h23-critic-bounded-mlp:
  about: >-
    The critic ablation of h21 and h22 on the deterministic MLP base (paper/dvc.yaml's base_policies@lift-mlp), where
    the paper finds the two critics alike: a_b is a function of s, so Q(s, a_r) loses nothing.
  base: lift-mlp
  methods: [rpl]
  seeds: [0, 1, 2]
  total_steps: 100000
  eval_every: 10000
  eval_episodes: 20
  checkpoint_every: 2000
  settings:
    combined-scale0.1: {sac: {residual_scale: 0.1}}
    residual-scale0.1: {sac: {residual_scale: 0.1, critic_input: residual}}
