"""The P function (Zhu's Definition 2.11, spec §5.4) and Lemma 2.9."""
import numpy as np
import pytest

from controllers.pfunction import check_bounds, kappa, p_update


def samples(rng, n=20000):
    lo = rng.uniform(-2, 1, n)
    hi = lo + rng.uniform(0, 3, n)
    hi[::50] = lo[::50]  # degenerate intervals too
    theta = rng.uniform(lo, hi)  # the true parameter, inside the bounds
    theta_hat = rng.uniform(lo, hi)
    theta_hat[::7] = lo[::7]  # sitting on a bound
    theta_hat[3::7] = hi[3::7]
    s = rng.normal(scale=rng.choice([1e-3, 1.0, 1e3], n))
    rho = rng.uniform(1e-2, 1e4, n)
    return lo, hi, theta, theta_hat, s, rho


def test_lemma_2_9_continuous(rng):
    lo, hi, theta, theta_hat, s, rho = samples(rng)
    assert np.all((theta - theta_hat) * (s - kappa(s, theta_hat, lo, hi)) <= 0.0)


def test_discrete_update_stays_in_bounds_and_keeps_lemma_2_9(rng):
    lo, hi, theta, theta_hat, s, rho = samples(rng)
    for dt in (1e-6, 1e-3, 1.0):
        new = p_update(theta_hat, s, rho, lo, hi, dt)
        assert np.all((lo <= new) & (new <= hi))
        # the step's mean rate satisfies the lemma at the updated estimate, up to the rounding of new − θ̂
        rounding = 4 * np.finfo(float).eps * (np.abs(new) + np.abs(theta_hat)) / (dt * rho)
        assert np.all((theta - new) * (s - (new - theta_hat) / (dt * rho)) <= np.abs(theta - new) * rounding)


def test_inside_the_bounds_the_update_is_plain_integration(rng):
    theta_hat, s = np.array([0.5]), np.array([0.2])
    assert p_update(theta_hat, s, 10.0, 0.0, 1.0, 1e-3) == pytest.approx(0.5 + 1e-3 * 10.0 * 0.2)
    assert p_update(np.array([1.0]), np.array([0.2]), 10.0, 0.0, 1.0, 1e-3) == 1.0  # frozen at the top


def test_bad_bounds_are_named():
    with pytest.raises(ValueError, match=r"theta_A\[2\]: lower bound 3 is above upper bound 1"):
        check_bounds("theta_A", [0, 0, 3], [1, 1, 1], [0.5, 0.5, 1])
    with pytest.raises(ValueError, match="I_m: initial estimate 2 is outside"):
        check_bounds("I_m", 0.1, 1.0, 2.0)


def test_closed_bounds_hold_the_estimate():
    """lo = hi = θ̂(0) (adaptation off): accepted, and the update never moves it."""
    check_bounds("d", 0.5, 0.5, 0.5)
    check_bounds("theta_A", [0.0, 1.0], [0.0, 2.0], [0.0, 1.5])
    assert p_update(0.5, 3.0, 100.0, 0.5, 0.5, 1e-3) == 0.5
    with pytest.raises(ValueError, match=r"theta_A\[1\]: initial estimate 3 is outside \[0, 2\]"):
        check_bounds("theta_A", [0.0, 0.0], [1.0, 2.0], [0.5, 3.0])
    with pytest.raises(ValueError, match=r"^d: initial estimate -1 is outside \[0, 1\]$"):
        check_bounds("d", 0.0, 1.0, -1.0)
