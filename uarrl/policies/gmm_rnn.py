"""A recurrent Gaussian-mixture policy, as robomimic's BC-RNN-GMM.

An LSTM (2 layers x 400) reads the normalised observations; a linear head gives, at every
step, a mixture of ``num_modes`` diagonal Gaussians over the action: tanh'd means (actions
lie in [-1, 1]), softplus'd standard deviations plus ``min_std``, and mixture logits. It
trains on windows of ``seq_len`` consecutive demonstration steps by the negative
log-likelihood of the demonstrated action at every step of the window.

Rollouts are stateful like robomimic's: each :meth:`sample` steps the LSTM once for a batch
of B environments, and the LSTM state restarts every ``seq_len`` steps (so the policy never
runs longer than the windows it was trained on) and at :meth:`reset`. With
``low_noise_eval`` (robomimic's option of that name) the standard deviations are replaced by
1e-4 when sampling: the mode is still drawn from the mixture weights, but given the mode the
action is practically its mean.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn
from torch.distributions import Categorical, Independent, MixtureSameFamily, Normal

from uarrl.policies.base import BasePolicy

LOW_NOISE_STD = 1e-4


class GMMRNNPolicy(BasePolicy):
    bc_lr, bc_batch_size = 1e-4, 100  # robomimic's BC-RNN: 100 windows of seq_len steps

    def __init__(self, obs_dim: int, act_dim: int, hidden_size: int = 400, num_layers: int = 2,
                 seq_len: int = 10, num_modes: int = 5, min_std: float = 1e-4,
                 low_noise_eval: bool = False):
        super().__init__(obs_dim, act_dim)
        self.hidden_size, self.num_layers, self.seq_len = hidden_size, num_layers, seq_len
        self.num_modes, self.min_std, self.low_noise_eval = num_modes, min_std, low_noise_eval
        self.lstm = nn.LSTM(obs_dim, hidden_size, num_layers, batch_first=True)
        self.head = nn.Linear(hidden_size, num_modes * (2 * act_dim + 1))  # means, stds, logits
        self.reset()

    def init_kwargs(self) -> dict:
        return dict(obs_dim=self.obs_dim, act_dim=self.act_dim, hidden_size=self.hidden_size,
                    num_layers=self.num_layers, seq_len=self.seq_len, num_modes=self.num_modes,
                    min_std=self.min_std, low_noise_eval=self.low_noise_eval)

    def reset(self) -> None:
        self.rnn_state, self.rollout_step = None, 0

    def distribution(self, obs: torch.Tensor, rnn_state=None, low_noise: bool = False):
        """The action mixture at every step of ``obs`` (B, T, obs_dim), and the LSTM state after it."""
        features, rnn_state = self.lstm(self.normalize(obs), rnn_state)
        k, a = self.num_modes, self.act_dim
        means, pre_std, logits = self.head(features).split([k * a, k * a, k], dim=-1)
        means = torch.tanh(means.unflatten(-1, (k, a)))
        if low_noise:
            std = torch.full_like(means, LOW_NOISE_STD)
        else:
            std = F.softplus(pre_std.unflatten(-1, (k, a))) + self.min_std
        # no argument validation: the parameters are valid by construction (tanh, softplus + min_std),
        # and torch's checks cost more than the mixture itself at the batch of one env step
        modes = Independent(Normal(means, std, validate_args=False), 1, validate_args=False)
        weights = Categorical(logits=logits, validate_args=False)
        return MixtureSameFamily(weights, modes, validate_args=False), rnn_state

    def loss(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        if obs.dim() != 3:
            raise ValueError(f"GMMRNNPolicy.loss needs windows (B, seq_len, obs_dim), got {tuple(obs.shape)}")
        mixture, _ = self.distribution(obs)
        return -mixture.log_prob(actions).mean()

    def sample(self, obs: torch.Tensor) -> torch.Tensor:
        """One rollout step for a batch of B environments: ``(B, obs_dim) -> (B, act_dim)``."""
        if self.rollout_step % self.seq_len == 0:
            self.rnn_state = None  # restart from a zero state, as at the start of a training window
        elif self.rnn_state[0].shape[1] != len(obs):
            raise ValueError(
                f"GMMRNNPolicy: got {len(obs)} observations but the rollout in progress has "
                f"{self.rnn_state[0].shape[1]}; call reset() to start new episodes"
            )
        # ATen's own LSTM kernel: for one step of a few environments oneDNN's costs ~5x more (1.7 vs
        # 0.33 ms at batch 1 on one thread), and its float sums run in another order (actions ~1e-8 apart)
        with torch.backends.mkldnn.flags(enabled=False, deterministic=None, allow_tf32=None, fp32_precision=None):
            mixture, self.rnn_state = self.distribution(obs[:, None], self.rnn_state, self.low_noise_eval)
        self.rollout_step += 1
        return mixture.sample()[:, 0]
