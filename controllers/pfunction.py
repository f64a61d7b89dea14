"""The P function of Zhu 2010, Definition 2.11 (spec §5.4): bounded parameter adaptation.

``d/dt θ̂ = ρ κ`` with κ = 0 when θ̂ sits on a bound and s pushes outward, κ = s otherwise.
Elementwise on arrays; used by (18), (19), (32) and (33).
"""
from __future__ import annotations

import numpy as np


def kappa(s, theta_hat, lo, hi):
    """κ of Definition 2.11."""
    s = np.asarray(s, dtype=float)
    frozen = ((theta_hat <= lo) & (s <= 0)) | ((theta_hat >= hi) & (s >= 0))
    return np.where(frozen, 0.0, s)


def p_rate(s, rho, theta_hat, lo, hi):
    """d/dt θ̂ = ρ κ."""
    return rho * kappa(s, theta_hat, lo, hi)


def p_update(theta_hat, s, rho, lo, hi, dt):
    """The discrete form: θ̂ ← clip(θ̂ + Δt ρ κ, θ_lo, θ_hi)."""
    return np.clip(theta_hat + dt * p_rate(s, rho, theta_hat, lo, hi), lo, hi)


def check_bounds(name: str, lo, hi, initial) -> None:
    """Raise ValueError naming the parameter if lo > hi or the initial estimate lies outside."""
    lo, hi, initial = np.atleast_1d(lo), np.atleast_1d(hi), np.atleast_1d(initial)
    for i in range(len(lo)):
        label = name if len(lo) == 1 else f"{name}[{i}]"
        if not lo[i] <= hi[i]:
            raise ValueError(f"{label}: lower bound {lo[i]:g} is above upper bound {hi[i]:g}")
        if not lo[i] <= initial[i] <= hi[i]:
            raise ValueError(f"{label}: initial estimate {initial[i]:g} is outside [{lo[i]:g}, {hi[i]:g}]")
