import os

# Two test workers share two cores: one OpenMP thread per process (torch here and in every
# notebook kernel, which inherits it). Beside two busy processes a smoke run notebook took 34 s
# with torch's default two threads, 21 s with one.
os.environ["OMP_NUM_THREADS"] = "1"

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import torch  # noqa: E402

from uarrl.envs import make_demonstrations
from uarrl.policies import GaussianMLPPolicy, train_bc
from uarrl.uncertainty import DistanceToData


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
    """The two smoke pipelines first: with `-n 2 --dist loadfile` (pyproject.toml) the first file
    goes to one worker and the second to the other, so robosuite's minutes run on one core while
    Franka Kitchen's and then every other file share the other."""
    first = ("test_pipeline.py", "test_pipeline_kitchen.py")
    items.sort(key=lambda item: first.index(item.path.name) if item.path.name in first else len(first))
