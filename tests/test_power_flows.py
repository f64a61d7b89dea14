"""The virtual power flows (41)–(44) and the per-module balance behind (40)."""
import numpy as np
import pytest

from controllers import kinematics as kin
from controllers.description.robot import generated_robot
from controllers.stability import virtual_power


@pytest.mark.parametrize("n", [1, 3, 7])
def test_power_flows_cancel_between_modules(n, rng):
    chain = kin.Chain.from_robot(generated_robot(n, seed=20 + n, twisted=True))
    for _ in range(20):
        q, qdot, qdot_r = rng.uniform(-3, 3, n), rng.normal(size=n), rng.normal(size=n)
        V, Vr = kin.velocities(chain, q, qdot), kin.velocities(chain, q, qdot_r)
        A_Fs, C_Fs, A_Fs_r, C_Fs_r = (rng.normal(size=(n, 6)) for _ in range(4))
        F = kin.forces(chain, q, A_Fs, C_Fs)  # (23)–(25)
        Fr = kin.forces(chain, q, A_Fs_r, C_Fs_r)  # (20)–(22)
        p_B = virtual_power(Vr.B, V.B, Fr.B, F.B)  # (41)
        p_T = virtual_power(Vr.T, V.T, Fr.T, F.T)  # (42)
        scale = np.abs(p_B).max() + np.abs(p_T).max() + 1.0
        assert p_B[0] == 0.0 and p_T[-1] == 0.0  # fixed base, free tip
        assert np.abs(p_T[:-1] - p_B[1:]).max(initial=0.0) <= 1e-12 * scale  # (43)
        assert abs(np.sum(p_B - p_T)) <= 1e-12 * scale  # (44)
        # per module: p_B − p_T = ΔV_Cᵀ ΔF*_C + ΔV_Aᵀ ΔF*_A − Δq̇ (τ_ar − zτᵀ A_kF), the balance in (40)
        tau_ar, tau_a = kin.joint_torque_shares(Fr.A), kin.joint_torque_shares(F.A)
        balance = (virtual_power(Vr.C, V.C, C_Fs_r, C_Fs) + virtual_power(Vr.A, V.A, A_Fs_r, A_Fs)
                   - (qdot_r - qdot) * (tau_ar - tau_a))
        assert np.abs((p_B - p_T) - balance).max() <= 1e-12 * scale
