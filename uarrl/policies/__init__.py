"""Base policies pi_b: a common interface (:class:`BasePolicy`), its kinds, and behaviour cloning."""

from uarrl.policies.base import POLICY_CLASSES, BasePolicy, build_policy, load_policy
from uarrl.policies.bc import sequence_starts, train_bc
from uarrl.policies.diffusion import DiffusionPolicy
from uarrl.policies.ensemble import Ensemble
from uarrl.policies.gaussian_mlp import GaussianMLPPolicy
from uarrl.policies.gmm_rnn import GMMRNNPolicy
from uarrl.policies.mlp import MLPPolicy

__all__ = [
    "BasePolicy", "DiffusionPolicy", "Ensemble", "GMMRNNPolicy", "GaussianMLPPolicy", "MLPPolicy",
    "POLICY_CLASSES", "build_policy", "load_policy", "sequence_starts", "train_bc",
]
