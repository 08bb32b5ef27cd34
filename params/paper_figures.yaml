# The paper-profile figures drawn from run records in git (stage paper_figures: scripts/paper_figures.py, seconds).
# Each figure: about (a paragraph for its page in docs/results/), panels {title: {curve label: [record globs, relative to the project root]}}; the seeds of a curve
# may come from several cells. Optional: max_step (cut the curves there), target (a dotted line), panel_width,
# legend_title, learner_copy {label: new label} (a copy of that curve with Policy Decorator's own protocol, the
# residual always on: learner_success_rate), y and ylabel (a record column other than success_rate: Kitchen's
# normalized reward, score), base_policies {panel title: base policy} (its level from results/paper/base_policies/
# and the paper's, as lines), and a table: steps_to_target (per run), compare_at (steps, or
# "common": the steps every curve has) or summarize (per curve, with target).
lift_long_bounded:
  about: >-
    Lift, GMM base: ours and RPL with the residual bounded (a_b + 0.1 a_r), 3 seeds x 2e5 steps; the paper reaches ~1.0 by 2.5e5 with it unbounded. Seeds 0 and 1 of ours ran as the bounded-residual probe (condition scale0.1), seed 2 as long-bounded.
  panels:
    "Lift-MH, GMM base, a_c = a_b + 0.1 a_r":
      ours (distance): ["results/paper/lift_long_bounded/lift-gmm_ours-distance_*_s?.csv"]
      RPL: ["results/paper/lift_long_bounded/lift-gmm_rpl_*_s?.csv"]
  target: 0.95
  base_policies: {"Lift-MH, GMM base, a_c = a_b + 0.1 a_r": lift-gmm}
  panel_width: 6
  table: {kind: steps_to_target, target: 0.95, path: results/paper/lift_long_bounded.csv}
lift_bounded_confirm:
  about: >-
    Lift, GMM base, the one configuration that has learned here: ours against RPL with the residual bounded (a_b + 0.1 a_r), the paper's learner otherwise, on one base (the learner studies h20, 5 seeds, and h21, 3 of those seeds; docs/studies.md), 2e5 steps; the paper reaches ~1.0 by 2.5e5 with it unbounded. RPL's seeds fall to 0.05-0.15 where ours' hold 0.20-0.45 at their lowest (0.35-0.45 on the same three seeds), and end as high: 0.73-0.90 over their last three evaluations against ours' 0.68-0.90, 0.95 first at 1.9e5 on 2 of 3 seeds against ours' 2 of 5.
  panels:
    "Lift-MH, GMM base, a_c = a_b + 0.1 a_r":
      ours (distance): ["results/paper/studies/h20-bound-confirm/records/*_scale0.1/lift-gmm_*_s?.csv"]
      RPL: ["results/paper/studies/h21-rpl-bounded/records/*_scale0.1/lift-gmm_*_s?.csv"]
  target: 0.95
  base_policies: {"Lift-MH, GMM base, a_c = a_b + 0.1 a_r": lift-gmm}
  panel_width: 6
  table: {kind: steps_to_target, target: 0.95, path: results/paper/lift_bounded_confirm.csv}
critic_ablation_bounded:
  about: >-
    The critic ablation (the paper's Fig. 5) on the learner that learns here: RPL, the residual acting at every step, under a_b + 0.1 a_r with the std learned, on the stochastic GMM base, 1e5 steps: the combined-action critic Q(s, a_b + a_r) (the learner study h21's first 1e5 steps) against the residual-action critic Q(s, a_r) (h22, seeds 0 and 1 so far of 3). Both dip (each run's lowest 0.00-0.25) and stand at 0.30-0.43 over their last three evaluations to 1e5: no gap between the critics at this budget, where the paper, unbounded, finds 0.94 against 0.17 after 5e5. The MLP base's panel (h23) follows once its records are in.
  panels:
    "Lift-MH, GMM base (stochastic), a_c = a_b + 0.1 a_r":
      combined Q(s, a_b + a_r): ["results/paper/studies/h21-rpl-bounded/records/lift-gmm_rpl_scale0.1/lift-gmm_*_s?.csv"]
      residual Q(s, a_r): ["results/paper/studies/h22-critic-bounded-gmm/records/lift-gmm_rpl_residual-scale0.1/lift-gmm_*_s?.csv"]
  max_step: 100000
  legend_title: critic
  base_policies: {"Lift-MH, GMM base (stochastic), a_c = a_b + 0.1 a_r": lift-gmm}
  panel_width: 6
  table: {kind: steps_to_target, target: 0.95, path: results/paper/critic_ablation_bounded.csv}
lift_baselines_short:
  about: >-
    Lift, GMM base, every method over its first 3e4 steps (3 seeds): ours and RPL bounded (a_b + 0.1 a_r), RPL unbounded, Policy Decorator under its own switch and with the residual always on, IBRL, IBRL-RPL.
  panels:
    "Lift-MH, GMM base, first 3e4 steps":
      ours (distance), a_b + 0.1 a_r: ["results/paper/lift_long_bounded/lift-gmm_ours-distance_*_s?.csv"]
      RPL, a_b + 0.1 a_r: ["results/paper/lift_long_bounded/lift-gmm_rpl_*_s?.csv"]
      RPL: ["results/paper/critic_long/lift-gmm_rpl_critic-long_s?.csv"]
      Policy Decorator: ["results/paper/lift_baselines_short/lift-gmm_policy-decorator_*_s?.csv"]
      IBRL: ["results/paper/lift_baselines_short/lift-gmm_ibrl_*_s?.csv"]
      IBRL-RPL: ["results/paper/lift_baselines_short/lift-gmm_ibrl-rpl_*_s?.csv"]
  learner_copy: {Policy Decorator: "Policy Decorator, residual always on"}
  max_step: 30000
  panel_width: 7
  table: {kind: compare_at, steps: [0, 10000, 20000, 30000], path: results/paper/lift_baselines_short.csv}
can_baselines_short:
  about: >-
    Can, GMM and diffusion bases, every method over its first 1e4 steps (3 seeds): ours and RPL bounded (a_b + 0.1 a_r), Policy Decorator, IBRL, IBRL-RPL, DPPO.
  panels:
    "Can-MH, GMM base":
      ours (distance), a_b + 0.1 a_r: ["results/paper/can_baselines_short/can-gmm_ours-distance_*_s?.csv"]
      RPL, a_b + 0.1 a_r: ["results/paper/can_baselines_short/can-gmm_rpl_*_s?.csv"]
      Policy Decorator (alpha 0.1, H 6e5): ["results/paper/can_baselines_short/can-gmm_policy-decorator_*_s?.csv"]
      IBRL: ["results/paper/can_baselines_short/can-gmm_ibrl_*_s?.csv"]
      IBRL-RPL: ["results/paper/can_baselines_short/can-gmm_ibrl-rpl_*_s?.csv"]
    "Can-MH, diffusion base":
      ours (distance), a_b + 0.1 a_r: ["results/paper/can_baselines_short/can-diffusion_ours-distance_*_s?.csv"]
      ours (ensemble), a_b + 0.1 a_r: ["results/paper/can_baselines_short/can-diffusion_ours-ensemble_*_s?.csv"]
      RPL, a_b + 0.1 a_r: ["results/paper/can_baselines_short/can-diffusion_rpl_*_s?.csv"]
      Policy Decorator (alpha 0.2, H 4e5): ["results/paper/can_baselines_short/can-diffusion_policy-decorator_*_s?.csv"]
      IBRL: ["results/paper/can_baselines_short/can-diffusion_ibrl_*_s?.csv"]
      DPPO: ["results/paper/can_baselines_short/can-diffusion_dppo_*_s?.csv"]
  learner_copy: {"Policy Decorator (alpha 0.1, H 6e5)": "Policy Decorator (alpha 0.1, H 6e5), residual always on",
                 "Policy Decorator (alpha 0.2, H 4e5)": "Policy Decorator (alpha 0.2, H 4e5), residual always on"}
  panel_width: 6
  table: {kind: compare_at, steps: common, path: results/paper/can_baselines_short.csv}
critic_ablation_long:
  about: >-
    The critic ablation without gating (RPL, the residual unbounded), 3 seeds x 5e4 steps: the combined-action critic Q(s, a_b + a_r) against the residual-action critic Q(s, a_r), on the stochastic GMM base and the deterministic MLP base.
  panels:
    "Lift, GMM base (stochastic)":
      combined Q(s, a_b + a_r): ["results/paper/critic_long/lift-gmm_rpl_critic-long_s?.csv"]
      residual Q(s, a_r): ["results/paper/critic_long/lift-gmm_rpl_critic-long-residual_s?.csv"]
    "Lift, MLP base (deterministic)":
      combined Q(s, a_b + a_r): ["results/paper/critic_long/lift-mlp_rpl_critic-long_s?.csv"]
      residual Q(s, a_r): ["results/paper/critic_long/lift-mlp_rpl_critic-long-residual_s?.csv"]
  legend_title: critic
  panel_width: 5.2
  table: {kind: summarize, target: 0.95, path: results/paper/critic_ablation_long.csv}
kitchen_complete_short:
  about: >-
    Franka Kitchen Complete, diffusion base (normalized reward: completed sub-tasks / 4), every method over 2e4 steps (3 seeds), the paper's Fig. 4 panel at a budget this machine allows (the paper: 0.69 -> ~1.0 by 6-7e5 steps). Ours with the residual unbounded and bounded (a_b + 0.1 a_r); ours (ensemble) and RPL bounded.
  panels:
    "Kitchen Complete, diffusion base":
      ours (distance): ["results/paper/kitchen_complete_short/kitchen-complete-diffusion_ours-distance_short_s?.csv"]
      ours (distance), a_b + 0.1 a_r: ["results/paper/kitchen_complete_short/kitchen-complete-diffusion_ours-distance_short-bounded_s?.csv"]
      ours (ensemble), a_b + 0.1 a_r: ["results/paper/kitchen_complete_short/kitchen-complete-diffusion_ours-ensemble_short-bounded_s?.csv"]
      RPL, a_b + 0.1 a_r: ["results/paper/kitchen_complete_short/kitchen-complete-diffusion_rpl_short-bounded_s?.csv"]
      Policy Decorator: ["results/paper/kitchen_complete_short/kitchen-complete-diffusion_policy-decorator_short_s?.csv"]
      IBRL: ["results/paper/kitchen_complete_short/kitchen-complete-diffusion_ibrl_short_s?.csv"]
      DPPO: ["results/paper/kitchen_complete_short/kitchen-complete-diffusion_dppo_short_s?.csv"]
  y: score
  ylabel: normalized reward
  base_policies: {"Kitchen Complete, diffusion base": kitchen-complete-diffusion}
  panel_width: 7
  table: {kind: summarize, target: 0.95, path: results/paper/kitchen_complete_short.csv}
kitchen_ablation_short:
  about: >-
    The paper's Kitchen ablation, distance to data against ensemble variance where the base learned from play (Partial, Mixed), diffusion base, ours with the residual unbounded, 3 seeds x 2e4 steps.
  panels:
    "Kitchen Partial":
      ours (distance): ["results/paper/kitchen_partial_short/kitchen-partial-diffusion_ours-distance_short_s?.csv"]
      ours (ensemble): ["results/paper/kitchen_partial_short/kitchen-partial-diffusion_ours-ensemble_short_s?.csv"]
    "Kitchen Mixed":
      ours (distance): ["results/paper/kitchen_mixed_short/kitchen-mixed-diffusion_ours-distance_short_s?.csv"]
      ours (ensemble): ["results/paper/kitchen_mixed_short/kitchen-mixed-diffusion_ours-ensemble_short_s?.csv"]
  y: score
  ylabel: normalized reward
  base_policies: {"Kitchen Partial": kitchen-partial-diffusion, "Kitchen Mixed": kitchen-mixed-diffusion}
  table: {kind: summarize, target: 0.95, path: results/paper/kitchen_ablation_short.csv}
lift_bound_sweep:
  about: >-
    Lift, GMM base: ours under a bound on its residual, a_c = a_b + alpha a_r, the paper's learner otherwise, on one base (the learner studies h12, h18, h19, h20; docs/studies.md). With the std learned, alpha 0.1 dips to 0.35-0.45 and comes back (h20's 5 seeds: last three evaluations 0.90, 0.68, 0.88, 0.83 and 0.85 at 2e5, 0.95 first reached by two, at 1.7e5 and 1.9e5); 0.2, 0.3 and 0.5 fall as the unbounded residual does (h19, alpha 0.2, was recorded to 7e4 only). With the noise fixed at 0.1 (before the bound) and no entropy term, 0.3 and 0.5 hold the base, touching 0.95 once at 1.9e5, while their residual shrinks to nothing.
  panels:
    "the std learned":
      alpha 0.1: ["results/paper/studies/h20-bound-confirm/records/*_scale0.1/lift-gmm_*_s?.csv"]
      alpha 0.2: ["results/paper/studies/h19-bound-between/records/*_scale0.2/lift-gmm_*_s?.csv"]
      alpha 0.3: ["results/paper/studies/h18-bound-learned/records/*_scale0.3/lift-gmm_*_s?.csv"]
      alpha 0.5: ["results/paper/studies/h18-bound-learned/records/*_scale0.5/lift-gmm_*_s?.csv"]
    "the noise fixed at 0.1":
      alpha 0.3: ["results/paper/studies/h12-bound/records/*_scale0.3-std0.1-fixed-noent/lift-gmm_*_s?.csv"]
      alpha 0.5: ["results/paper/studies/h12-bound/records/*_scale0.5-std0.1-fixed-noent/lift-gmm_*_s?.csv"]
  target: 0.95
  legend_title: a_b + alpha a_r
  panel_width: 6
  table: {kind: summarize, target: 0.95, path: results/paper/lift_bound_sweep.csv}
