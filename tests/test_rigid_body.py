"""The link dynamics and the closed-form 13-parameter regressor (spec §3)."""
import numpy as np
import pytest
from tests.support.checks import rel_err

from controllers.description.rigid_body import (coriolis_matrix, link_dynamics, mass_matrix, physical_from_theta, regressor,
                                    theta_from_physical)
from controllers.description.spatial import U, rotation_from_rpy


def random_link(rng):
    m = rng.uniform(0.2, 5.0)
    r = rng.normal(scale=0.2, size=3)
    A = rng.normal(size=(3, 3))
    return m, r, A @ A.T + 0.05 * np.eye(3)


def test_regressor_times_theta_is_the_link_dynamics(rng):
    for _ in range(200):
        m, r, I = random_link(rng)
        dV, V, w, g = rng.normal(size=6), rng.normal(size=6), rng.normal(size=3), rng.normal(size=3) * 9.8
        Y = regressor(dV, V, w, g)
        assert rel_err(Y @ theta_from_physical(m, r, I), link_dynamics(m, r, I, dV, V, w, g)) <= 1e-12


@pytest.mark.parametrize("same_rate", [True, False])
def test_regressor_matches_a_newton_euler_balance(rng, same_rate):
    """An independent form: momentum balance about the centre of mass, shifted to the frame origin.
    With the measured ω inside C and the required Vr = (v_r, ω_r) it carries, (12)–(15) read
    f = m (v̇_r + ω̇_r × r + ω × v_r + ω × (ω_r × r) + g),
    n = I ω̇_r + ω × (I ω_r) + I (ω × ω_r) + r × f   (the skew-symmetric C; ω_r = ω: Newton–Euler)."""
    for _ in range(50):
        m, r, I = random_link(rng)
        dV, V, w, g = rng.normal(size=6), rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
        if same_rate:
            V[3:] = w
        v_r, w_r = V[:3], V[3:]
        a_c = dV[:3] + np.cross(dV[3:], r) + np.cross(w, v_r) + np.cross(w, np.cross(w_r, r))
        f = m * (a_c + g)
        n = I @ dV[3:] + np.cross(w, I @ w_r) + I @ np.cross(w, w_r) + np.cross(r, f)
        Y = regressor(dV, V, w, g)
        assert rel_err(Y @ theta_from_physical(m, r, I), np.concatenate([f, n])) <= 1e-12


def test_coriolis_is_skew_symmetric_and_mass_matrix_positive(rng):
    for _ in range(100):
        m, r, I = random_link(rng)
        C = coriolis_matrix(m, r, I, rng.normal(size=3))
        assert np.abs(C + C.T).max() <= 1e-14 * max(1.0, np.abs(C).max())
        assert np.linalg.eigvalsh(mass_matrix(m, r, I)).min() > 0


def test_theta_round_trip(rng):
    m, r, I = random_link(rng)
    m2, r2, I2 = physical_from_theta(theta_from_physical(m, r, I))
    assert m2 == pytest.approx(m) and np.allclose(r2, r, rtol=1e-14) and np.allclose(I2, I, rtol=1e-13)


def test_regressor_structure_and_rank(rng):
    """Rows 1–3 of columns 5–13 vanish; 11 combinations are identifiable (10 when ω = ω_r)."""
    Ys, Ys_equal = [], []
    for _ in range(40):
        dV, V, w, g = rng.normal(size=6), rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
        Y = regressor(dV, V, w, g)
        assert np.all(Y[:3, 4:] == 0.0)
        Ys.append(Y)
        Ys_equal.append(regressor(dV, V, V[3:], g))
    assert np.linalg.matrix_rank(np.vstack(Ys), tol=1e-9) == 11
    assert np.linalg.matrix_rank(np.vstack(Ys_equal), tol=1e-9) == 10


def test_force_transform_preserves_virtual_power_and_composes(rng):
    R1, R2 = rotation_from_rpy(rng.normal(size=3)), rotation_from_rpy(rng.normal(size=3))
    r1, r2 = rng.normal(size=3), rng.normal(size=3)
    AUB, BUC = U(R1, r1), U(R2, r2)
    BF, AV = rng.normal(size=6), rng.normal(size=6)
    assert (AUB.T @ AV) @ BF == pytest.approx(AV @ (AUB @ BF), rel=1e-13)
    # AUC = AUB BUC, with C's pose in A composed directly
    assert np.allclose(AUB @ BUC, U(R1 @ R2, r1 + R1 @ r2), atol=1e-14)
