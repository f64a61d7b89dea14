"""Virtual stability bookkeeping (paper §3): accompanying functions and virtual power flows."""
from __future__ import annotations

import numpy as np


def nu_link(M, Vr, V, theta, theta_hat, rho) -> float:
    """ν_A or ν_C: ½ΔVᵀ M ΔV + ½ Σ (θ_γ − θ̂_γ)²/ρ_γ   (37), (38)"""
    dV = Vr - V
    return 0.5 * dV @ M @ dV + 0.5 * np.sum((theta - theta_hat) ** 2 / rho)


def nu_joint(I_m, qdot_r, qdot, I_m_hat, rho_m, d, d_hat, rho_d) -> float:
    """ν_k = ½ I_m (q̇_r − q̇)² + ½ (I_m − Î_m)²/ρ_m + ½ (d − d̂)²/ρ_d   (39)"""
    return 0.5 * I_m * (qdot_r - qdot) ** 2 + 0.5 * (I_m - I_m_hat) ** 2 / rho_m + 0.5 * (d - d_hat) ** 2 / rho_d


def virtual_power(Vr, V, Fr, F):
    """p = (Vr − V)ᵀ (Fr − F) at an interface, (41) and (42); rows are modules."""
    return np.einsum("...i,...i->...", Vr - V, Fr - F)
