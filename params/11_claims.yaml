# Parameters of notebooks/11_claims.py: the main job's Lift figure and the claims table (results/<profile>/claims.md).
# A claim: the paper's statement and result, where this project's evidence comes from, and its comparisons, each
# two groups of run records ({records: glob(s) relative to the project root, {profile} filled in; where: {column:
# value}}), the measure taken per run (final | lowest | mean of `y` over its evaluations) and the sign the paper
# expects of a - b (uarrl.experiments.claims). The figures named under `figure` show each claim.
panels:  # the main job's figure: the run cells of params/cells.yaml
  "Lift (MH), GMM base":
    ours (distance): lift-gmm_ours-distance
    RPL: lift-gmm_rpl
    Policy Decorator: lift-gmm_policy-decorator
    IBRL: lift-gmm_ibrl
base_policy: lift-gmm  # its level alone is marked, with the paper's
bootstrap_seed: 0
claims:
  early-phase:
    claim: "Lift, early in training: ours dips less than RPL, whose residual acts on every state (ours: where U(s) >= tau)"
    paper: "Fig. 3: ours dips briefly, then climbs to ~1.0 by 2.5e5 steps; RPL improves only on Lift, slowly"
    evidence: "main job, figures/{profile}/lift_main.png"
    comparisons:
      - {label: ours vs RPL, measure: lowest, a: {records: "results/{profile}/runs/lift-gmm_ours-distance/*_s[0-9]*.csv"},
         b: {records: "results/{profile}/runs/lift-gmm_rpl/*_s[0-9]*.csv"}}
      - {label: ours vs RPL, measure: final, a: {records: "results/{profile}/runs/lift-gmm_ours-distance/*_s[0-9]*.csv"},
         b: {records: "results/{profile}/runs/lift-gmm_rpl/*_s[0-9]*.csv"}}
  baselines:
    claim: "Lift: ours above Policy Decorator and IBRL"
    paper: "Fig. 3: ours outperforms every baseline; IBRL comes close on Lift after a deeper early dip"
    evidence: "main job, figures/{profile}/lift_main.png"
    comparisons:
      - {label: ours vs Policy Decorator, measure: final,
         a: {records: "results/{profile}/runs/lift-gmm_ours-distance/*_s[0-9]*.csv"},
         b: {records: "results/{profile}/runs/lift-gmm_policy-decorator/*_s[0-9]*.csv"}}
      - {label: ours vs IBRL, measure: final, a: {records: "results/{profile}/runs/lift-gmm_ours-distance/*_s[0-9]*.csv"},
         b: {records: "results/{profile}/runs/lift-gmm_ibrl/*_s[0-9]*.csv"}}
  long-budget:
    claim: "Lift: with a long budget, ours improves on its base and beats RPL"
    paper: "Fig. 3: ours ~1.0 by 2.5e5 steps (from the base's 0.80), residual unbounded"
    evidence: "paper-profile study records in git, 2e5 steps, residual bounded (a_b + 0.1 a_r): figures/paper/lift_bounded_confirm.png"
    comparisons:
      - {label: ours vs RPL, measure: last3,
         a: {records: "results/paper/studies/h20-bound-confirm/records/lift-gmm_ours-distance_scale0.1/*_s?.csv"},
         b: {records: "results/paper/studies/h21-rpl-bounded/records/lift-gmm_rpl_scale0.1/*_s?.csv"}}
      - {label: ours vs RPL, measure: lowest,
         a: {records: "results/paper/studies/h20-bound-confirm/records/lift-gmm_ours-distance_scale0.1/*_s?.csv"},
         b: {records: "results/paper/studies/h21-rpl-bounded/records/lift-gmm_rpl_scale0.1/*_s?.csv"}}
      - {label: ours vs RPL, measure: mean,
         a: {records: "results/paper/studies/h20-bound-confirm/records/lift-gmm_ours-distance_scale0.1/*_s?.csv"},
         b: {records: "results/paper/studies/h21-rpl-bounded/records/lift-gmm_rpl_scale0.1/*_s?.csv"}}
  critic:
    claim: "A stochastic base needs the combined-action critic Q(s, a_b + a_r)"
    paper: "Fig. 5: on Lift's GMM base 0.94 (combined) vs 0.17 (residual) after 5e5 steps; on the MLP base both work"
    evidence: "paper-profile records in git (RPL, no gate): figures/paper/critic_ablation_long.png"
    comparisons:
      - {label: combined vs residual critic (GMM base), measure: mean,
         a: {records: "results/paper/critic_long/lift-gmm_rpl_critic-long_s?.csv"},
         b: {records: "results/paper/critic_long/lift-gmm_rpl_critic-long-residual_s?.csv"}}
  threshold-strategies:
    claim: "Decaying tau to 0 does best; a constant tau keeps the base acting and the residual from escaping it"
    paper: "Fig. 9: exponential decay to 0 is the most stable; to a minimum converges lower; constant stays near the base"
    evidence: "main job, the 2-D teaching task under drift: figures/{profile}/point_gap_strategies.png"
    comparisons:
      - {label: "share of base actions, constant vs to 0", measure: final, y: base_action_fraction,
         a: {records: "results/{profile}/point_gap_claims.csv", where: {setting: constant U}},
         b: {records: "results/{profile}/point_gap_claims.csv", where: {setting: "to 0, decay rate 5000"}}}
      - {label: "success, to 0 vs constant", measure: mean,
         a: {records: "results/{profile}/point_gap_claims.csv", where: {setting: "to 0, decay rate 5000"}},
         b: {records: "results/{profile}/point_gap_claims.csv", where: {setting: constant U}}}
      - {label: "success, to 0 vs to 0.5 U", measure: final,
         a: {records: "results/{profile}/point_gap_claims.csv", where: {setting: "to 0, decay rate 5000"}},
         b: {records: "results/{profile}/point_gap_claims.csv", where: {setting: to 0.5 U}}}
  decay-rates:
    claim: "A low decay rate explores aggressively (a deeper dip); a high one converges slower"
    paper: "Fig. 10"
    evidence: "main job, the 2-D teaching task under drift: figures/{profile}/point_gap_decay_rates.png"
    comparisons:
      - {label: "success, decay 20000 vs 1500", measure: lowest,
         a: {records: "results/{profile}/point_gap_claims.csv", where: {setting: decay rate 20000}},
         b: {records: "results/{profile}/point_gap_claims.csv", where: {setting: decay rate 1500}}}
      - {label: "share of base actions, decay 20000 vs 1500", measure: final, y: base_action_fraction,
         a: {records: "results/{profile}/point_gap_claims.csv", where: {setting: decay rate 20000}},
         b: {records: "results/{profile}/point_gap_claims.csv", where: {setting: decay rate 1500}}}
  kitchen-metric:
    claim: "Where the data hold random play, ensemble variance is the better uncertainty"
    paper: "Fig. 11: ensemble variance beats distance to data on Kitchen Partial and Mixed"
    evidence: "paper-profile records in git (3 seeds x 2e4 steps): figures/paper/kitchen_ablation_short.png"
    comparisons:
      - {label: "ensemble vs distance, Kitchen Partial", measure: final, y: score,
         a: {records: "results/paper/kitchen_partial_short/kitchen-partial-diffusion_ours-ensemble_*_s?.csv"},
         b: {records: "results/paper/kitchen_partial_short/kitchen-partial-diffusion_ours-distance_*_s?.csv"}}
      - {label: "ensemble vs distance, Kitchen Mixed", measure: final, y: score,
         a: {records: "results/paper/kitchen_mixed_short/kitchen-mixed-diffusion_ours-ensemble_*_s?.csv"},
         b: {records: "results/paper/kitchen_mixed_short/kitchen-mixed-diffusion_ours-distance_*_s?.csv"}}
