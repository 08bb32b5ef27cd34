"""The methods a run can use, one entry each (as robomimic registers its algorithms).

A method is its module (:mod:`uarrl.agent` and :mod:`uarrl.gating` for the paper's; one per baseline in
:mod:`uarrl.baselines`) plus one :class:`Method` here: the settings dataclass of its learner, the learner,
and the switch that decides at each step whether the residual acts (Algorithm 1, line 6). The runner
(:mod:`uarrl.experiments.runs`), the parameter checks and the figure notebooks read :data:`METHODS`;
adding a method is its module and one :func:`register` call.

The residual's bound has one name everywhere, ``residual_scale`` (Policy Decorator's alpha):
a_c = clip(a_b + residual_scale * a_r, -1, 1), in :class:`uarrl.agent.SACConfig` and
:class:`uarrl.baselines.ibrl.IBRLConfig` alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from uarrl.agent import ResidualSAC, SACConfig
from uarrl.baselines import dppo, ibrl_rpl, policy_decorator, rpl
from uarrl.baselines.dppo import DPPOConfig
from uarrl.baselines.ibrl import IBRL, IBRLConfig


@dataclass(frozen=True)
class Method:
    """How the runner builds one method.

    ``settings`` names the run spec's field (and the params section) whose entries override ``config``'s
    fields. ``agent(obs_dim, act_dim, config)`` builds the learner for :func:`uarrl.algorithm.learn`;
    ``switch(spec, gate)`` its switch, where ``gate()`` builds the paper's Eq. 5 gate (distance or
    ensemble U against the decaying tau) for a method that uses it. A method with its own loop gives
    ``loop(env, eval_env, base, config, run_config, resume)`` instead (DPPO, on-policy). ``own`` lists
    the method's own run-spec settings, given per base policy in a params section of its name
    (Policy Decorator's H); ``learner_evaluation``: also evaluate with the residual at every step, as the
    method's own code reports."""

    summary: str
    config: type
    settings: str = "sac"
    agent: Callable[[int, int, Any], Any] | None = None
    switch: Callable[[Any, Callable[[], Any]], Any] | None = None
    loop: Callable | None = None
    gated: bool = False  # has a threshold tau and an uncertainty metric (the run spec's metric, decay_rate, ...)
    own: tuple[str, ...] = ()
    learner_evaluation: bool = False

    def __post_init__(self):
        if (self.loop is None) == (self.agent is None or self.switch is None):
            raise ValueError(f"method {self.summary!r}: give agent and switch, or a loop of its own")


METHODS: dict[str, Method] = {}


def register(name: str, method: Method) -> Method:
    """Add ``method`` under ``name`` (a short lowercase name: it becomes part of run ids and cell names)."""
    if not name.replace("-", "").isalnum() or name != name.lower() or "_" in name:
        raise ValueError(f"a method name is lowercase letters, digits and '-', got {name!r}")
    if name in METHODS:
        raise ValueError(f"method {name!r} is registered already")
    METHODS[name] = method
    return method


def get(name: str) -> Method:
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; choose from {tuple(METHODS)}")
    return METHODS[name]


register("ours", Method("the paper's: a_b where U(s) < tau (Eq. 5), else a_b + a_r; critic on a_c", SACConfig,
                        agent=ResidualSAC, switch=lambda spec, gate: gate(), gated=True))
register("rpl", Method("residual RL without a gate: a_b + a_r at every step", SACConfig,
                       agent=ResidualSAC, switch=lambda spec, gate: rpl.switch()))
register("policy-decorator", Method("bounded residual a_b + alpha a_r, applied with probability min(t / H, 1)",
                                    SACConfig, agent=policy_decorator.make_agent,
                                    switch=lambda spec, gate: policy_decorator.ProgressiveExploration(spec.H),
                                    own=("H",), learner_evaluation=True))
register("ibrl", Method("an RL actor beside the base, proposals chosen by Q", IBRLConfig, "ibrl",
                        agent=IBRL, switch=lambda spec, gate: rpl.switch()))
register("ibrl-rpl", Method("IBRL with a residual actor", IBRLConfig, "ibrl", agent=ibrl_rpl.make_agent,
                            switch=lambda spec, gate: rpl.switch()))
register("dppo", Method("the diffusion base's last denoising steps fine-tuned with PPO", DPPOConfig, "dppo",
                        loop=dppo.run))
