"""One real learning run on PointGap: residual RL must beat the base policy by a clear margin."""

import numpy as np

from uarrl.agent import SACConfig
from uarrl.algorithm import RunConfig, run
from uarrl.episodes import evaluate
from uarrl.envs import make, make_demonstrations
from uarrl.schedules import ExponentialDecay
from uarrl.uncertainty import calibrate

MARGIN = 0.2


def test_uncertainty_aware_residual_rl_beats_the_base_policy(base_policy, distance):
    held_out = make_demonstrations(10, seed=10_000)
    U = calibrate(distance, held_out["obs"], quantile=0.95)
    sac = SACConfig(hidden_sizes=(64, 64), actor_lr=1e-3, critic_lr=1e-3, gamma=0.97,
                    batch_size=128, learning_starts=500, device="cpu")
    cfg = RunConfig(total_steps=6000, eval_every=3000, eval_episodes=50, seed=0, progress=False)
    records, agent = run(make("point-gap"), make("point-gap"), base_policy, distance,
                  ExponentialDecay(U, decay_rate=5000), sac, cfg)
    base = evaluate(make("point-gap"), base_policy, episodes=50, seed=0)["success_rate"]
    final = records[-1]
    print("base", base, "curve", [r["success_rate"] for r in records])
    assert final["success_rate"] >= base + MARGIN, (base, [r["success_rate"] for r in records])
    assert final["base_action_fraction"] < 1.0
    assert np.isfinite(final["critic_loss"])
    # the residual is what improved: the learned residual's mean is no longer zero
    assert np.abs(agent.residual(np.array([[-0.8, 0.8]], np.float32), deterministic=True)).max() > 0.05
