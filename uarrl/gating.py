"""Eq. 5: execute the base action where the base policy is confident, else base + residual."""

from __future__ import annotations

import numpy as np


def gate(a_b: np.ndarray, a_r: np.ndarray, uncertainty: np.ndarray, tau: float):
    """Return ``(a_c, use_residual)`` for batches ``a_b, a_r: (B, A)`` and ``uncertainty: (B,)``.

    ``a_c = a_b`` where ``uncertainty < tau`` and ``clip(a_b + a_r, -1, 1)`` otherwise (Eq. 5);
    ``use_residual`` marks the rows that used the residual, so the fraction of base actions
    can be logged. Actions live in the normalised box [-1, 1]; ``a_c`` is clipped to it.
    """
    uncertainty = np.asarray(uncertainty)
    if a_b.shape != a_r.shape or uncertainty.shape != a_b.shape[:1]:
        raise ValueError(
            f"gate: a_b {a_b.shape}, a_r {a_r.shape} and uncertainty {uncertainty.shape} disagree"
        )
    if np.isnan(uncertainty).any():
        raise ValueError("gate: uncertainty is NaN")
    use_residual = ~(uncertainty < tau)  # Eq. 5: base only if uncertainty < tau
    a_c = np.where(use_residual[:, None], a_b + a_r, a_b)
    return np.clip(a_c, -1.0, 1.0), use_residual
