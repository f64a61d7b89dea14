"""FMU parameter values (by FMI name) from the robot description and the controller settings."""
from __future__ import annotations

import numpy as np

from controllers.module_control import MODES, TE_HARMONICS
from controllers.reference import ModuleSettings
from controllers.description.robot import Robot, Transform


def _vector(name: str, values) -> dict[str, float]:
    values = np.ravel(values)
    if values.size == 1:
        return {name: float(values[0])}
    return {f"{name}[{i + 1}]": float(v) for i, v in enumerate(values)}


def _transform(prefix: str, tf: Transform) -> dict[str, float]:
    return {**_vector(f"{prefix}.R", tf.rotation.R), **_vector(f"{prefix}.p", tf.translation)}


def master_parameters(robot: Robot, lam: float) -> dict[str, float]:
    out = {"lambda": float(lam), **_vector("gravity", robot.g), **_transform("base", robot.base)}
    for k, m in enumerate(robot.modules, start=1):
        for field in ("B_U_C", "A_U_T", "T_U_Bnext"):
            out.update(_transform(f"module[{k}].{field}", getattr(m, field)))
    return out


def module_parameters(s: ModuleSettings) -> dict[str, float]:
    g, ad, fr, x0 = s.gains, s.adaptation, s.friction, s.initial
    out = {**_vector("K_A", g.K_A), **_vector("K_C", g.K_C), "k": g.k, "lambda": g.lam, "T": s.T,
           "adaptation_step": s.adaptation_step,
           **_vector("rho_A", ad.rho_A), **_vector("rho_C", ad.rho_C), "rho_m": ad.rho_m, "rho_d": ad.rho_d,
           **_vector("theta_A_lo", ad.theta_A_lo), **_vector("theta_A_hi", ad.theta_A_hi),
           **_vector("theta_C_lo", ad.theta_C_lo), **_vector("theta_C_hi", ad.theta_C_hi),
           **_vector("theta_A0", x0.theta_A), **_vector("theta_C0", x0.theta_C),
           "I_m_lo": ad.I_m_lo, "I_m_hi": ad.I_m_hi, "I_m0": x0.I_m, "d_lo": ad.d_lo, "d_hi": ad.d_hi, "d0": x0.d,
           "F_c": fr.F_c, "b": fr.b, "eps": fr.eps}
    c = s.compliance
    out["compliance.mode"] = MODES.index(c.mode)
    if c.drive is not None:
        out.update({f"drive.{x}": getattr(c.drive, x) for x in ("K1", "K2", "K3", "T1", "T2")})
    out.update({"compliance.omega_f": c.omega_f, "compliance.omega_c": c.omega_c, "compliance.tau_s0": c.tau_s0,
                "compliance.alpha": c.alpha, "compliance.omega_d": c.omega_d,
                "compliance.omega_g": c.omega_g, "compliance.J": c.J})
    if c.te:  # the harmonics first, the rest unused (a = 0)
        f, a, p = (list(x) + [0.0] * (TE_HARMONICS - len(c.te)) for x in zip(*c.te))
        out.update({**_vector("compliance.te_f", f), **_vector("compliance.te_a", a), **_vector("compliance.te_p", p)})
    if s.truth is not None:
        out.update({**_vector("truth.theta_A", s.truth.theta_A), **_vector("truth.theta_C", s.truth.theta_C),
                    "truth.I_m": s.truth.I_m, "truth.d": s.truth.d})
    return {k: float(v) for k, v in out.items()}
