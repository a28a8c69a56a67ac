"""Network helpers shared by the deep agents: the soft target update (eq. 4.4, 4.9, 4.10)."""

from __future__ import annotations

import torch
from torch import nn

__all__ = ["soft_update"]


def soft_update(target: nn.Module, online: nn.Module, tau: float) -> None:
    """Eq. 4.4: φ_t ← τ·φ + (1 − τ)·φ_t for every parameter, in place, without gradient.

    ``tau`` is the smoothing factor (MATLAB's TargetSmoothFactor, 1e-3 there); tau=1 copies.
    Only ``target`` changes; ``online`` is read.
    """
    with torch.no_grad():
        for phi_t, phi in zip(target.parameters(), online.parameters(), strict=True):
            phi_t.mul_(1.0 - tau).add_(phi, alpha=tau)
