import numpy as np
import pytest
import torch

from uarrl.agent import ResidualSAC, SACConfig
from uarrl.algorithm import RunConfig, learn, run
from uarrl.episodes import evaluate
from uarrl.buffer import ReplayBuffer
from uarrl.envs import make
from uarrl.schedules import ExponentialDecay

SAC = SACConfig(hidden_sizes=(32, 32), batch_size=32, learning_starts=100, device="cpu")


def short_run(base_policy, distance, tmp_path=None, total=400, resume=True, sac=SAC, horizon=None, **cfg):
    cfg = dict(dict(eval_every=200, eval_episodes=3, seed=7, progress=False, checkpoint_every=50), **cfg)
    if tmp_path is not None:
        cfg["checkpoint_path"] = str(tmp_path / "run.pt")
    records, _ = run(make("point-gap", horizon=horizon), make("point-gap"), base_policy, distance,
                     ExponentialDecay(0.1, 200), sac, RunConfig(total_steps=total, **cfg), resume=resume)
    return records


def outcomes(records):
    """Records without the wall time, which is all that may differ between two runs of a seed."""
    assert all(r["wall_s"] >= 0 for r in records)
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in records]


def test_records_are_tidy_and_cover_every_evaluation(base_policy, distance):
    records = short_run(base_policy, distance)
    assert [r["step"] for r in records] == [0, 200, 400]
    for key in ("success_rate", "return_mean", "base_action_fraction", "tau", "critic_loss",
                "actor_loss", "train_base_action_fraction"):
        assert all(key in r for r in records)
    assert records[0]["tau"] == pytest.approx(0.1)
    assert records[2]["tau"] == pytest.approx(0.1 * np.exp(-2))
    assert np.isfinite(records[2]["critic_loss"])
    assert 0.0 <= records[2]["train_base_action_fraction"] <= 1.0


def test_same_seed_gives_identical_records(base_policy, distance):
    a = short_run(base_policy, distance)
    b = short_run(base_policy, distance)
    np.testing.assert_equal(outcomes(a), outcomes(b))
    c = short_run(base_policy, distance, seed=8)
    assert outcomes(c) != outcomes(a)


def test_a_runs_records_do_not_depend_on_its_budget(base_policy, distance):
    # a budget's records are the first of any longer run of its seed, so a study reads a shorter run off a longer one
    shorter, longer = (short_run(base_policy, distance, total=total) for total in (400, 600))
    assert [r["step"] for r in longer] == [0, 200, 400, 600]
    np.testing.assert_equal(outcomes(shorter), outcomes(longer)[:3])


def test_resumed_run_reproduces_the_uninterrupted_run(base_policy, distance, tmp_path):
    full = short_run(base_policy, distance, total=600)
    # "interrupt" after 300 steps (mid-episode), then resume from the checkpoint to 600
    short_run(base_policy, distance, tmp_path, total=300)
    state = torch.load(tmp_path / "run.pt", weights_only=False)
    assert 0 < state["step"] <= 300  # written at an episode end before the interruption
    resumed = short_run(base_policy, distance, tmp_path, total=600)
    np.testing.assert_equal(outcomes(resumed), outcomes(full))  # NaN-aware: step 0 has no losses yet
    assert resumed[-1]["wall_s"] > resumed[0]["wall_s"]


def test_a_run_updates_on_its_own_thread_count_and_gives_the_callers_back(base_policy, distance, monkeypatch):
    from uarrl.agent import ResidualSAC

    seen, update = [], ResidualSAC.update

    def spy(self, *args, **kwargs):
        seen.append(torch.get_num_threads())
        return update(self, *args, **kwargs)

    monkeypatch.setattr(ResidualSAC, "update", spy)
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        short_run(base_policy, distance)
        assert torch.get_num_threads() == 2
        assert seen and set(seen) == {1}  # RunConfig.threads: one, whatever the caller had
        seen.clear()
        short_run(base_policy, distance, threads=None)
        assert set(seen) == {2}
    finally:
        torch.set_num_threads(before)
    with pytest.raises(ValueError, match="RunConfig.threads"):
        RunConfig(threads=0)


def test_resume_with_other_settings_fails_clearly(base_policy, distance, tmp_path):
    short_run(base_policy, distance, tmp_path, total=300)
    other = SACConfig(hidden_sizes=(32, 32), batch_size=32, learning_starts=100, device="cpu", gamma=0.5)
    with pytest.raises(ValueError, match=r"other settings \(config.gamma\)"):
        short_run(base_policy, distance, tmp_path, total=600, sac=other)


def test_resume_under_another_device_setting_continues_the_run(base_policy, distance, tmp_path):
    # device is where a run learns, not what: a checkpoint of device="cpu" resumes under "auto"
    full = short_run(base_policy, distance, total=600)
    short_run(base_policy, distance, tmp_path, total=300)
    auto = SACConfig(hidden_sizes=(32, 32), batch_size=32, learning_starts=100, device="auto")
    resumed = short_run(base_policy, distance, tmp_path, total=600, sac=auto)
    np.testing.assert_equal(outcomes(resumed), outcomes(full))


def test_corrupt_checkpoint_fails_clearly(base_policy, distance, tmp_path):
    (tmp_path / "run.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="corrupt"):
        short_run(base_policy, distance, tmp_path)


@pytest.fixture
def stored(monkeypatch):
    """Every (reward, terminated) the loop writes to the replay buffer."""
    rows = []
    original = ReplayBuffer.add

    def spy(self, obs, a_c, a_b, reward, next_obs, next_a_b, terminated, **kw):
        rows.append((reward, terminated))
        original(self, obs, a_c, a_b, reward, next_obs, next_a_b, terminated, **kw)

    monkeypatch.setattr(ReplayBuffer, "add", spy)
    return rows


def test_success_terminates(base_policy, distance, stored):
    short_run(base_policy, distance, total=600)
    rewards, terminated = np.array(stored).T
    assert rewards.sum() > 0
    assert np.all(terminated[rewards == 1.0] == 1)


def test_time_out_truncates_and_bootstraps(base_policy, distance, stored):
    # a 3-step horizon ends every episode by time-out: the goal is out of reach, the wall too
    short_run(base_policy, distance, total=300, horizon=3)
    rewards, terminated = np.array(stored).T
    assert len(stored) == 300
    assert not terminated.any()


def test_time_out_as_terminal_when_asked(base_policy, distance, stored):
    # the authors' code's masks: every 3-step episode's last transition is stored as terminal
    sac = SACConfig(hidden_sizes=(32, 32), batch_size=32, learning_starts=100, device="cpu", timeout_terminal=True)
    short_run(base_policy, distance, total=300, horizon=3, sac=sac)
    rewards, terminated = np.array(stored).T
    np.testing.assert_array_equal(terminated, np.tile([0, 0, 1], 100))


def test_the_authors_episode_ends_bootstrap_successes_and_end_time_outs(base_policy, distance, stored):
    sac = SACConfig(hidden_sizes=(32, 32), batch_size=32, learning_starts=100, device="cpu",
                    timeout_terminal=True, success_terminal=False)
    short_run(base_policy, distance, total=600, sac=sac)
    rewards, terminated = np.array(stored).T
    assert rewards.sum() > 0 and np.all(terminated[rewards == 1.0] == 0)


def test_n_step_returns_train_in_the_loop(base_policy, distance):
    sac = SACConfig(hidden_sizes=(32, 32), batch_size=32, learning_starts=100, device="cpu", n_step=3)
    records = short_run(base_policy, distance, total=300, sac=sac)
    assert np.isfinite(records[-1]["critic_loss"]) and np.isfinite(records[-1]["actor_loss"])
    assert records[-1]["critic_loss"] != short_run(base_policy, distance, total=300)[-1]["critic_loss"]


def test_demonstrations_fill_their_share_of_every_batch(base_policy, distance, demos, monkeypatch):
    seen = []
    original = ResidualSAC.update

    def spy(self, batch, update_actor=True):
        seen.append(batch["a_c"].numpy().copy())
        return original(self, batch, update_actor)

    monkeypatch.setattr(ResidualSAC, "update", spy)
    sac = SACConfig(hidden_sizes=(32, 32), batch_size=32, learning_starts=100, device="cpu", demo_ratio=0.25)
    records, _ = run(make("point-gap"), make("point-gap"), base_policy, distance, ExponentialDecay(0.1, 200), sac,
                     RunConfig(total_steps=200, eval_every=200, eval_episodes=2, progress=False), demos=demos)
    demo_actions = {tuple(a) for a in np.clip(demos["actions"], -1, 1).astype(np.float32)}
    assert seen and {len(a_c) for a_c in seen} == {32} and np.isfinite(records[-1]["critic_loss"])
    assert all(tuple(a) in demo_actions for a_c in seen for a in a_c[-8:])  # the last quarter: demonstrations
    assert not all(tuple(a) in demo_actions for a_c in seen for a in a_c[:-8])
    with pytest.raises(ValueError, match="needs demonstrations"):
        run(make("point-gap"), make("point-gap"), base_policy, distance, ExponentialDecay(0.1, 200), sac,
            RunConfig(total_steps=10, progress=False))


def test_dims_mismatch_between_base_and_env(base_policy, distance):
    class Wrong:
        obs_dim, act_dim = 3, 2

    with pytest.raises(ValueError, match="base policy dims"):
        run(make("point-gap"), make("point-gap"), Wrong(), distance, ExponentialDecay(0.1, 10),
            SAC, RunConfig(total_steps=10, progress=False))


def test_evaluate_base_alone_is_all_base_actions(base_policy):
    result = evaluate(make("point-gap"), base_policy, episodes=5, seed=0)
    assert result["base_action_fraction"] == 1.0
    assert 0.0 <= result["success_rate"] <= 1.0


def test_burn_in_executes_base_actions_and_trains_only_the_critic(base_policy, distance):
    sac = SACConfig(hidden_sizes=(32, 32), batch_size=32, learning_starts=100, critic_burn_in=400,
                    utd_ratio=2, device="cpu")
    records, agent = run(make("point-gap"), make("point-gap"), base_policy, distance,
                         ExponentialDecay(0.1, 200), sac,
                         RunConfig(total_steps=400, eval_every=400, eval_episodes=2, seed=1, progress=False))
    assert records[-1]["train_base_action_fraction"] == 1.0
    assert np.isnan(records[-1]["actor_loss"]) and np.isfinite(records[-1]["critic_loss"])
    assert np.all(agent.residual(np.zeros((3, 2)), deterministic=True) == 0.0)  # actor never moved
    assert agent.num_updates == 2 * (400 - 100 + 1)  # utd_ratio critic updates per step


def test_normalize_obs_gives_the_learner_the_base_policys_normaliser(base_policy, distance):
    sac = SACConfig(hidden_sizes=(32, 32), batch_size=32, learning_starts=100, device="cpu", normalize_obs=True)
    _, agent = run(make("point-gap"), make("point-gap"), base_policy, distance, ExponentialDecay(0.1, 200), sac,
                   RunConfig(total_steps=150, eval_every=150, eval_episodes=1, seed=7, progress=False))
    assert base_policy.obs_std.ne(1).any()  # the fixture's base has a normaliser of its own
    torch.testing.assert_close(agent.obs_mean, base_policy.obs_mean)
    torch.testing.assert_close(agent.obs_std, base_policy.obs_std)
    _, plain = run(make("point-gap"), make("point-gap"), base_policy, distance, ExponentialDecay(0.1, 200), SAC,
                   RunConfig(total_steps=150, eval_every=150, eval_episodes=1, seed=7, progress=False))
    assert plain.obs_mean.eq(0).all() and plain.obs_std.eq(1).all()  # off by default: the raw states


def test_gated_updates_see_eq5_at_tau_now_and_need_the_uncertainty_gate(base_policy, distance, monkeypatch):
    seen = []
    original = ResidualSAC.update

    def spy(self, batch, update_actor=True):
        seen.append({k: batch[k].numpy().copy() for k in ("obs", "next_obs", "acts", "next_acts", "u", "next_u")})
        return original(self, batch, update_actor)

    monkeypatch.setattr(ResidualSAC, "update", spy)
    sac = SACConfig(hidden_sizes=(32, 32), batch_size=32, learning_starts=100, device="cpu", gated_target=True,
                    gated_actor=True)
    schedule = ExponentialDecay(0.1, 200)
    records, _ = run(make("point-gap"), make("point-gap"), base_policy, distance, schedule, sac,
                     RunConfig(total_steps=200, eval_every=200, eval_episodes=1, progress=False))
    assert len(seen) == 101 and np.isfinite(records[-1]["critic_loss"])
    for i, batch in enumerate(seen):  # update i comes at env step 100 + i
        tau = schedule(100 + i)
        np.testing.assert_allclose(batch["u"], distance(batch["obs"]), rtol=1e-6)  # U(s), U(s') as stored
        np.testing.assert_allclose(batch["next_u"], distance(batch["next_obs"]), rtol=1e-6)
        np.testing.assert_array_equal(batch["acts"], batch["u"] >= tau)
        np.testing.assert_array_equal(batch["next_acts"], batch["next_u"] >= tau)
    acts = np.concatenate([b["acts"] for b in seen])
    assert 0 < acts.mean() < 1  # the gate both open and closed on replayed states

    class Coin:  # a switch without an uncertainty (Policy Decorator's)
        def reset(self, seed):
            pass

        def __call__(self, obs, step):
            return True

    with pytest.raises(ValueError, match="uncertainty gate"):
        learn(make("point-gap"), make("point-gap"), base_policy, lambda o, a: ResidualSAC(o, a, sac), Coin(),
              RunConfig(total_steps=10, progress=False))
