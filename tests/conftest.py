import numpy as np
import pytest
import torch

from uarrl.envs import make_demonstrations
from uarrl.policies import GaussianMLPPolicy, train_bc
from uarrl.uncertainty import DistanceToData

torch.set_num_threads(1)


@pytest.fixture(scope="session")
def demos():
    return make_demonstrations(30, seed=0)


@pytest.fixture(scope="session")
def base_policy(demos):
    torch.manual_seed(0)
    policy = GaussianMLPPolicy(2, 2)
    train_bc(policy, demos["obs"], demos["actions"], steps=1500, progress=False)
    return policy


@pytest.fixture(scope="session")
def distance(demos):
    return DistanceToData(demos["obs"])


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def pytest_collection_modifyitems(items):
    """The smoke pipeline first: with `-n 2 --dist loadfile` (pyproject.toml) its file goes to
    one worker at once and runs its minutes there, while the other worker takes every other file."""
    items.sort(key=lambda item: item.path.name != "test_pipeline.py")  # stable: the rest keep their order
