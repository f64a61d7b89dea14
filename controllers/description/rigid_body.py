"""Rigid-link dynamics in a body frame {X} and its 13-parameter regressor (spec §3).

``M_X d/dt(XV) + C_X(Xω) XV + G_X = XF*`` (14), (15), with the inertia tensor ``I`` about the
centre of mass and ``g = XRI Ig``, ``Ig = [0, 0, 9.8]`` (G_X is the load that holds the link).
"""
from __future__ import annotations

import numpy as np

from .spatial import cross, skew

N_THETA = 13


def theta_from_physical(m: float, r: np.ndarray, I: np.ndarray) -> np.ndarray:
    """θ of Zhu 2010 (A.43)–(A.55); I is the inertia tensor about the centre of mass."""
    rx, ry, rz = r
    return np.array([
        m, m * rx, m * ry, m * rz, m * rx * rx, m * ry * ry, m * rz * rz,
        m * rx * ry - I[0, 1], m * rx * rz - I[0, 2], m * ry * rz - I[1, 2],
        I[0, 0], I[1, 1], I[2, 2],
    ])


def physical_from_theta(theta: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """(m, r, I) from θ. θ5–θ7 are implied by θ1–θ4 and are not read (13 entries, 10 unknowns)."""
    m = theta[0]
    r = theta[1:4] / m
    Ixy, Ixz, Iyz = m * r[0] * r[1] - theta[7], m * r[0] * r[2] - theta[8], m * r[1] * r[2] - theta[9]
    I = np.array([[theta[10], Ixy, Ixz], [Ixy, theta[11], Iyz], [Ixz, Iyz, theta[12]]])
    return m, r, I


def mass_matrix(m: float, r: np.ndarray, I: np.ndarray) -> np.ndarray:
    """M_X (spec §3)."""
    S = skew(r)
    M = np.zeros((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * S
    M[3:, :3] = m * S
    M[3:, 3:] = I - m * S @ S
    return M


def mass_matrix_from_theta(theta: np.ndarray) -> np.ndarray:
    """M_X written linearly in θ: h = m r = θ2..4 and I_o = I − m(r×)(r×) (spec §3)."""
    t = theta
    M = np.zeros((6, 6))
    M[:3, :3] = t[0] * np.eye(3)
    M[:3, 3:] = -skew(t[1:4])
    M[3:, :3] = skew(t[1:4])
    M[3:, 3:] = [[t[10] + t[5] + t[6], -t[7], -t[8]], [-t[7], t[11] + t[4] + t[6], -t[9]],
                 [-t[8], -t[9], t[12] + t[4] + t[5]]]
    return M


def coriolis_matrix(m: float, r: np.ndarray, I: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """C_X(ω), skew-symmetric (spec §3)."""
    S, W = skew(r), skew(omega)
    C = np.zeros((6, 6))
    C[:3, :3] = m * W
    C[:3, 3:] = -m * W @ S
    C[3:, :3] = m * S @ W
    C[3:, 3:] = W @ I + I @ W - m * S @ W @ S
    return C


def gravity_vector(m: float, r: np.ndarray, g: np.ndarray) -> np.ndarray:
    """G_X = [m g; m (r×) g] with g the upward gravity vector in {X}."""
    return np.concatenate([m * g, m * cross(r, g)])


def link_dynamics(m, r, I, dV, V, omega, g) -> np.ndarray:
    """M_X dV + C_X(ω) V + G_X: (14), (15) with the true motion, (12), (13) with the required one."""
    return mass_matrix(m, r, I) @ dV + coriolis_matrix(m, r, I, omega) @ V + gravity_vector(m, r, g)


def _inertia_jacobian(x: np.ndarray) -> np.ndarray:
    """∂(I_o x)/∂θ5..13 (3×9): I_o, the inertia about the frame origin, is linear in θ."""
    x1, x2, x3 = x
    return np.array([
        [0.0, x1, x1, -x2, -x3, 0.0, x1, 0.0, 0.0],
        [x2, 0.0, x2, -x1, 0.0, -x3, 0.0, x2, 0.0],
        [x3, x3, 0.0, 0.0, -x1, -x2, 0.0, 0.0, x3],
    ])


def regressor(dVr: np.ndarray, Vr: np.ndarray, omega: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Closed-form Y_X (6×13) with Y_X θ = M_X d/dt(XVr) + C_X(Xω) XVr + G_X (12), (13).

    With h = m r and I_o = I − m(r×)(r×) (both linear in θ) the right-hand side reads
    f = m a + dωr × h + ω × (ωr × h),  a = dvr + ω × vr + g,
    n = h × a + I_o dωr + ω × (I_o ωr) + I_o (ω × ωr) − m|r|² (ω × ωr),  m|r|² = θ5 + θ6 + θ7.
    """
    dv, dw, v, w = dVr[:3], dVr[3:], Vr[:3], Vr[3:]
    a = dv + cross(omega, v) + g
    w_x_wr = cross(omega, w)
    Y = np.zeros((6, N_THETA))
    Y[:3, 0] = a
    Y[:3, 1:4] = skew(dw) + skew(omega) @ skew(w)
    Y[3:, 1:4] = -skew(a)
    Y[3:, 4:] = _inertia_jacobian(dw) + skew(omega) @ _inertia_jacobian(w) + _inertia_jacobian(w_x_wr)
    Y[3:, 4:7] -= w_x_wr[:, None]
    return Y
