"""Base policies pi_b: a common interface (:class:`BasePolicy`) and behaviour cloning."""

from uarrl.policies.base import BasePolicy, load_policy
from uarrl.policies.bc import train_bc
from uarrl.policies.gaussian_mlp import GaussianMLPPolicy

POLICY_CLASSES = {cls.__name__: cls for cls in (GaussianMLPPolicy,)}

__all__ = ["BasePolicy", "GaussianMLPPolicy", "POLICY_CLASSES", "load_policy", "train_bc"]
