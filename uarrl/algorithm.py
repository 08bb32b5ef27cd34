"""Algorithm 1 (uncertainty-aware residual RL) as one loop: :func:`run` calls :func:`learn`.

Each environment step samples a_r ~ pi_r(s) and a_b ~ pi_b(s), computes tau (Eq. 6) and the
base policy's uncertainty U(s) (Eq. 3 or 4), executes a_b where U(s) < tau and a_b + a_r
otherwise (Eq. 5), stores the transition and updates the residual SAC agent (Eqs. 9-11).
Every ``eval_every`` steps it evaluates over ``eval_episodes`` episodes with the residual at
its mean and the same gating, and appends one tidy record (with ``wall_s``, the run's wall
time so far: the one field that differs between two runs of the same seed).

:func:`learn` is that loop with its two method-specific parts passed in, so the off-policy
baselines (:mod:`uarrl.baselines`) run in it unchanged:

* the *agent* proposes the learner's action, ``agent.act(s, a_b) -> (a, from_base)``
  (ResidualSAC: ``clip(a_b + a_r)``, Eq. 1; IBRL: the higher-valued of its own and a_b), and
  learns from replayed batches, ``agent.update(batch, update_actor)``; its ``cfg`` carries
  ``learning_starts, batch_size, utd_ratio, actor_every, critic_burn_in, timeout_terminal, success_terminal,
  n_step, gamma, demo_ratio, buffer_size``;
* the *switch* decides per step whether the learner's action or a_b is executed,
  ``switch(s, step) -> bool`` (ours: Eq. 5's ``U(s) >= tau``, :class:`uarrl.gating.UncertaintyGate`;
  Policy Decorator: a coin with probability min(step / H, 1)); ``switch.reset(seed)`` starts an
  episode, ``switch.describe(step)`` is what a record logs about it (tau).

Success terminates an episode (no bootstrap); the horizon truncates it (bootstrap from s'), unless
``timeout_terminal`` and ``success_terminal=False`` store them as the authors' code did (for comparison only).
A run checkpoints at episode ends (networks, optimisers, buffer, RNG states, step) and a
resumed run reproduces the uninterrupted run's numbers exactly: every episode's reset is
seeded from (seed, episode index), and the checkpoint is written before the next reset.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field

from uarrl.agent import ResidualSAC, SACConfig
from uarrl.buffer import ReplayBuffer, demonstration_buffer, sample_mixed, terminal_flag
from uarrl.checkpoints import TrainStats, checkpoint_lock, save_run, start_or_resume
from uarrl.episodes import episode_seed, evaluate, executed_action, start_episode
from uarrl.gating import UncertaintyGate
from uarrl.utils import check_number, keep_freed_memory, progress_bar, seed_everything, torch_threads


@dataclass
class RunConfig:
    """How long to run, how to evaluate, where to checkpoint."""

    total_steps: int = 100_000
    eval_every: int = 10_000
    eval_episodes: int = 20
    seed: int = 0
    checkpoint_path: str | None = None
    checkpoint_every: int = 10_000  # checkpoint at the first episode end after each multiple
    progress: bool = True
    progress_mininterval: float = 5.0  # seconds between bar refreshes (one papermill output each)
    provenance: dict = field(default_factory=dict)  # what else a checkpoint must match (code, base policy)
    progress_desc: str = "residual RL"
    progress_position: int = 0  # line of the bar when runs share a terminal
    eval_learner_only: bool = False  # also evaluate with the learner acting at every step (no switch)
    # torch CPU threads while the run goes (None: torch's setting). One: a 256-wide network's
    # update gains little from a second thread (benchmarks/bench_loop.py), and the float sums'
    # order, so every number, depends on the thread count: one run alone gives the numbers it
    # gives beside others
    threads: int | None = 1

    def __post_init__(self):
        for name in ("total_steps", "eval_every", "eval_episodes", "checkpoint_every"):
            check_number(self, name, "[1, inf)", integer=True)
        check_number(self, "seed", "[0, inf)", integer=True)
        check_number(self, "progress_mininterval", "[0, inf)")
        if self.threads is not None:
            check_number(self, "threads", "[1, inf)", integer=True)


def run(env, eval_env, base, metric, schedule, sac: SACConfig | None = None,
        cfg: RunConfig | None = None, resume: bool = True,
        demos: dict | None = None) -> tuple[list[dict], ResidualSAC]:
    """Algorithm 1 with a residual SAC agent. Returns one record per evaluation and the agent.

    ``metric`` is an uncertainty metric (``metric(obs) -> U``) or ``None`` for residual RL
    without gating; ``schedule(step) -> tau``. With ``cfg.checkpoint_path`` set and
    ``resume=True``, an existing checkpoint there is continued (a larger ``total_steps`` is
    allowed; every other setting must match). ``demos`` are replayed beside the online data when
    ``sac.demo_ratio`` > 0 (see :func:`learn`).
    """
    sac = sac or SACConfig()
    return learn(env, eval_env, base, lambda obs_dim, act_dim: ResidualSAC(obs_dim, act_dim, sac),
                 UncertaintyGate(metric, schedule), cfg, resume, demos)


def learn(env, eval_env, base, make_agent, switch, cfg: RunConfig | None = None,
          resume: bool = True, demos: dict | None = None) -> tuple[list[dict], object]:
    """The loop of Algorithm 1 for any agent and switch (see the module docstring).

    ``make_agent(obs_dim, act_dim)`` builds the agent after the run is seeded, so its initial
    weights are the seed's. With the agent's ``demo_ratio`` > 0 (an addition, not the paper's
    method) that share of every batch comes from ``demos`` (robomimic's flat fields), replayed
    as transitions labelled by the base policy (:func:`uarrl.buffer.demonstration_buffer`).
    """
    cfg = cfg or RunConfig()
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    if (base.obs_dim, base.act_dim) != (obs_dim, act_dim):
        raise ValueError(
            f"base policy dims (obs {base.obs_dim}, act {base.act_dim}) do not match the "
            f"environment's (obs {obs_dim}, act {act_dim})"
        )
    with torch_threads(cfg.threads), checkpoint_lock(cfg.checkpoint_path):  # one run per checkpoint at a time
        seed_everything(cfg.seed)
        keep_freed_memory()  # no page faults per update (Linux)
        agent = make_agent(obs_dim, act_dim)
        hp = agent.cfg
        if getattr(hp, "normalize_obs", False):  # the learner sees states as the base policy does (an addition)
            agent.set_obs_normalizer(base.obs_mean, base.obs_std)
        buffer = ReplayBuffer(obs_dim, act_dim, hp.buffer_size, seed=cfg.seed)
        demo_buffer = None
        if hp.demo_ratio > 0:
            if demos is None:
                raise ValueError(f"{type(agent).__name__}: demo_ratio {hp.demo_ratio} needs demonstrations (demos=...)")
            demo_buffer = demonstration_buffer(demos, copy.deepcopy(base), hp.success_terminal)
            demo_buffer.rng = buffer.rng  # one sampling stream, checkpointed with the online buffer
        eval_base, eval_switch = copy.deepcopy(base), copy.deepcopy(switch)  # own recurrent state
        gated = getattr(hp, "gated_target", False) or getattr(hp, "gated_actor", False)  # an addition
        if gated and not isinstance(switch, UncertaintyGate):
            raise ValueError(f"gated_target / gated_actor need Eq. 5's uncertainty gate, got {type(switch).__name__}")
        # U(s), U(s') stored with each transition for the gated updates (one query per step; 0 otherwise)
        uncertainty = switch.uncertainty if gated else (lambda obs: 0.0)
        ckpt, fingerprint, (step, episode, records, stats, wall_before) = start_or_resume(cfg, agent, switch, buffer,
                                                                                       resume, base)
        started = time.perf_counter()

        def wall() -> float:  # seconds spent in this run, summed over resumes
            return wall_before + time.perf_counter() - started
        next_checkpoint = (step // cfg.checkpoint_every + 1) * cfg.checkpoint_every

        def record(at_step: int) -> None:
            result = evaluate(eval_env, eval_base, agent, eval_switch, at_step, cfg.eval_episodes, cfg.seed)
            if cfg.eval_learner_only:
                learner = evaluate(eval_env, eval_base, agent, None, at_step, cfg.eval_episodes, cfg.seed)
                result.update(learner_success_rate=learner["success_rate"], learner_return_mean=learner["return_mean"])
            about = switch.describe(at_step)
            records.append({"step": at_step, **result, **about, "episodes": episode, **stats.summary(),
                            "wall_s": wall()})
            shown = {k: f"{v:.3g}" for k, v in about.items() if not math.isnan(v)}  # Policy Decorator has no tau
            bar.set_postfix(success=result["success_rate"], **shown, refresh=False)

        bar = progress_bar(total=cfg.total_steps, initial=step, desc=cfg.progress_desc, disable=not cfg.progress,
                           mininterval=cfg.progress_mininterval, position=cfg.progress_position)
        s, a_b = start_episode(env, base, switch, episode_seed(cfg.seed, 0, episode))  # a_b ~ pi_b(s_0)
        u = uncertainty(s)
        while step < cfg.total_steps:
            if step % cfg.eval_every == 0:
                record(step)
                stats = TrainStats()
            burn_in = step < hp.critic_burn_in  # critic-only burn-in: execute the base action
            # a_r ~ pi_r(s_t), a = clip(a_b + a_r) for ours; Eq. 5: the switch compares U(s_t) (Eq. 3 or 4) with
            # tau (Eq. 6) and a_c is a or a_b
            a_c, learner_acted = executed_action(agent, switch, s, a_b, step, burn_in=burn_in)
            s_next, r, terminated, truncated, info = env.step(a_c)
            a_b_next = base.act(s_next[None])[0]  # a'_b ~ pi_b(s_t+1), executed next if not done
            u_next = uncertainty(s_next)
            buffer.add(s, a_c, a_b, r, s_next, a_b_next, terminal_flag(terminated, truncated, hp),
                       last=terminated or truncated, u=u, next_u=u_next)
            step += 1
            stats.steps += 1
            stats.base_steps += int(not learner_acted)

            if step >= hp.learning_starts and len(buffer) >= hp.batch_size:
                for _ in range(hp.utd_ratio):  # Eqs. 9-11
                    update_actor = not burn_in and agent.num_updates % hp.actor_every == 0
                    batch = sample_mixed(buffer, demo_buffer, hp.batch_size, hp.demo_ratio, agent.device,
                                         hp.n_step, hp.gamma)
                    if gated:  # where the gate opens at tau now, at s and s' (Eq. 5)
                        batch.update(switch.replayed(batch, step))
                    stats.add_losses(agent.update(batch, update_actor))

            if terminated or truncated:
                episode += 1
                if ckpt is not None and step >= next_checkpoint:
                    save_run(ckpt, fingerprint, step, episode, records, stats, agent, buffer, wall())
                    next_checkpoint = (step // cfg.checkpoint_every + 1) * cfg.checkpoint_every
                s, a_b = start_episode(env, base, switch, episode_seed(cfg.seed, 0, episode))
                u = uncertainty(s)
            else:
                s, a_b, u = s_next, a_b_next, u_next
            bar.update()
        if not records or records[-1]["step"] != step:
            record(step)
        bar.close()
        return records, agent


