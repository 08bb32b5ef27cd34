"""Checkpoints, calibrations, base policies and runs that clash: one error naming the file and the
fix, and nothing already written is lost (table: docs/bad_inputs.md)."""

import hashlib

import numpy as np
import pytest
import torch

from uarrl.agent import ResidualSAC, SACConfig
from uarrl.algorithm import RunConfig, run
from uarrl.checkpoints import CheckpointInUse, checkpoint_lock
from uarrl.envs import make
from uarrl.experiments.layout import Layout
from uarrl.experiments.runs import RunSpec, calibrated_threshold, run_experiment
from uarrl.io import atomic_path, atomic_torch_save, load_checkpoint
from uarrl.policies import GaussianMLPPolicy
from uarrl.schedules import ExponentialDecay
from uarrl.uncertainty import DistanceToData

SAC = SACConfig(hidden_sizes=(16, 16), batch_size=16, learning_starts=50, device="cpu")


def short_run(tmp, base=None, total=100, seed=0):
    if base is None:
        torch.manual_seed(seed)
        base = GaussianMLPPolicy(2, 2, hidden_sizes=(8,))
    cfg = RunConfig(total_steps=total, eval_every=100, eval_episodes=1, checkpoint_every=20, progress=False,
                    checkpoint_path=str(tmp / "run.pt"))
    return run(make("point-gap"), make("point-gap"), base, DistanceToData(np.zeros((4, 2))),
               ExponentialDecay(0.1, 100), SAC, cfg)


def calibration(tmp, text):
    (tmp / "c.json").write_text(text)
    return calibrated_threshold(tmp / "c.json", "distance")


def run_in_use(tmp):
    with checkpoint_lock(tmp / "run.pt"):  # another run holds it (flock: per open file, so in one process too)
        short_run(tmp)


def resume_short(tmp):
    short_run(tmp, total=100)
    short_run(tmp, total=60)


def resume_other_base(tmp):
    short_run(tmp, total=60, seed=0)
    short_run(tmp, total=100, seed=1)


def act_wrong_dims(tmp):
    ResidualSAC(2, 2, SAC).act(np.zeros((1, 2)), np.zeros((1, 3)))


def unknown_base(tmp):
    layout = Layout("smoke", tmp)
    layout.base_policies.mkdir(parents=True)
    torch.save({}, layout.base_policies / "lift-gmm.pt")
    run_experiment(RunSpec(base="lift-gnm", method="rpl"), layout, device="cpu", progress=False)


CASES = [
    ("a second run of a checkpoint in use", run_in_use, CheckpointInUse,
     r"run.pt is in use by process \d+ on .*: a second run of it would overwrite"),
    ("resuming with total_steps below the checkpoint's step", resume_short, ValueError,
     r"run.pt is at step 100, past total_steps 60: ask for at least 100 steps"),
    ("resuming with another base policy", resume_other_base, ValueError, r"written with other settings \(base\)"),
    ("a corrupt checkpoint", lambda tmp: (tmp / "x.pt").write_bytes(b"junk") and load_checkpoint(tmp / "x.pt", "ResidualRun"),
     ValueError, r"x.pt is corrupt or not a torch file"),
    ("a truncated calibration JSON", lambda tmp: calibration(tmp, '{"U": {"distance": 0.'), ValueError,
     r"c.json is not a calibration file \(JSONDecodeError"),
    ("a calibrated U of \"2.5x\"", lambda tmp: calibration(tmp, '{"U": {"distance": "2.5x"}}'), ValueError,
     r"c.json: U of 'distance' must be a number >= 0, got '2.5x'; rerun notebook 04"),
    ("a calibrated U of NaN", lambda tmp: calibration(tmp, '{"U": {"distance": NaN}}'), ValueError,
     r"c.json: U of 'distance' must be a number >= 0, got nan"),
    ("a negative calibrated U", lambda tmp: calibration(tmp, '{"U": {"distance": -1}}'), ValueError,
     r"c.json: U of 'distance' must be a number >= 0, got -1"),
    ("agent.act with an a_b of the wrong dimension", act_wrong_dims, ValueError,
     r"ResidualSAC.act: expected base actions a_b of shape \(B, 2\), got \(1, 3\)"),
    ("a run on a base policy that was never trained", unknown_base, FileNotFoundError,
     r"no base policy 'lift-gnm' .* trained here: \['lift-gmm'\]"),
]


@pytest.mark.parametrize("what, call, error, message", CASES, ids=[c[0] for c in CASES])
def test_a_clash_is_named(tmp_path, what, call, error, message):
    with pytest.raises(error, match=message):
        call(tmp_path)


def test_a_refused_second_run_leaves_the_first_ones_checkpoint_as_it_was(tmp_path):
    short_run(tmp_path, total=60)
    before = (tmp_path / "run.pt").read_bytes()
    with pytest.raises(CheckpointInUse):
        run_in_use(tmp_path)
    assert (tmp_path / "run.pt").read_bytes() == before
    short_run(tmp_path, total=100)  # the lock went with its holder: the run resumes
    assert not (tmp_path / "run.pt.lock").exists()


def test_temporaries_a_killed_writer_left_are_removed_by_the_next_write(tmp_path):
    stale = tmp_path / ".run.pt.abc123.tmp"  # kill -9 during a checkpoint write leaves one of these
    stale.write_bytes(b"half a checkpoint")
    other = tmp_path / ".other.pt.abc123.tmp"  # another file's: not touched
    other.write_bytes(b"x")
    atomic_torch_save({"kind": "ResidualRun"}, tmp_path / "run.pt")
    assert not stale.exists() and other.exists()
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "run.pt") as tmp:
        open(tmp, "w").write("partial")
        raise RuntimeError("killed")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".other.pt.abc123.tmp", "run.pt"]


def test_equal_weights_save_to_equal_bytes(tmp_path):
    """torch.save given a path names the zip's root after it: a retrained, identical base got a
    new SHA-256, so DVC and every run's provenance saw a new file."""
    torch.manual_seed(0)
    policy = GaussianMLPPolicy(2, 2, hidden_sizes=(8,))
    policy.save(tmp_path / "a.pt", note="same")
    policy.save(tmp_path / "b.pt", note="same")
    digests = {hashlib.sha256((tmp_path / n).read_bytes()).hexdigest() for n in ("a.pt", "b.pt")}
    assert len(digests) == 1
