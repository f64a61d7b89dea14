"""Random, valid module-controller settings for the FMU tests."""
import numpy as np

from controllers import module_control as mc
from controllers.module_control import TE_HARMONICS
from controllers.reference import ModuleSettings


def random_pd(rng, scale):
    A = rng.normal(size=(6, 6))
    return scale * (A @ A.T / 6 + np.eye(6))


def random_compliance(rng, mode: str) -> mc.Compliance:
    """A soft drive (φ̂ of the order of the angles) with segment ends the torques cross, fast filters:
    every branch of Φ and both filters move within a short run; a transmission-error map of 1 to 4
    harmonics, mrad-sized, several periods over the run's angles."""
    if mode == "none":
        return mc.Compliance()
    T1 = rng.uniform(0.2, 0.5)
    damped = mode == "dual"  # the drive damping reads the link encoder
    return mc.Compliance(mode, mc.Stiffness(*rng.uniform(2, 20, 3), T1, T1 + rng.uniform(0.2, 0.6)),
                         omega_f=rng.uniform(100, 500), omega_c=rng.uniform(100, 500), tau_s0=rng.normal(),
                         alpha=rng.uniform(5, 50) if damped else 0.0, omega_d=rng.uniform(100, 500),
                         omega_g=rng.uniform(100, 1000),
                         J=rng.uniform(0.05, 0.5) if damped else 0.0,
                         te=tuple((rng.uniform(50, 300), rng.uniform(1e-3, 1e-2), rng.uniform(-np.pi, np.pi))
                                  for _ in range(rng.integers(1, TE_HARMONICS + 1))))


def random_settings(rng, tight_bounds=True, compliance: str = "none") -> ModuleSettings:
    theta_A0, theta_C0 = rng.uniform(-1, 1, 13), rng.uniform(-1, 1, 13)
    width = 0.05 if tight_bounds else 100.0  # tight: the P function's clipping is exercised
    ad = mc.Adaptation(
        rho_A=rng.uniform(10, 1e3, 13), rho_C=rng.uniform(10, 1e3, 13), rho_m=rng.uniform(10, 1e3),
        rho_d=rng.uniform(10, 1e4), theta_A_lo=theta_A0 - width * rng.uniform(0.1, 1, 13),
        theta_A_hi=theta_A0 + width * rng.uniform(0.1, 1, 13), theta_C_lo=theta_C0 - width,
        theta_C_hi=theta_C0 + width, I_m_lo=0.05, I_m_hi=0.5, d_lo=-1.0, d_hi=1.0)
    return ModuleSettings(
        gains=mc.Gains(random_pd(rng, 50.0), random_pd(rng, 20.0), rng.uniform(10, 80), rng.uniform(20, 80)),
        adaptation=ad, friction=mc.Friction(F_c=rng.uniform(0, 0.5), b=rng.uniform(0, 0.3), eps=1e-2),
        initial=mc.Estimates(theta_A0, theta_C0, 0.2, 0.1), T=1e-3, adaptation_step=2.5e-4,
        truth=mc.Estimates(theta_A0 + 0.01, theta_C0 - 0.01, 0.25, -0.05), compliance=random_compliance(rng, compliance))
