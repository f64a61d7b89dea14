"""What a scenario implies for the controller nodes: their settings, from the robot's truth."""
from __future__ import annotations

import numpy as np

from controllers import module_control as mc
from controllers.reference import ModuleSettings
from controllers.robot import Robot

from .scenario import Scenario, per_joint


def _gain(values) -> np.ndarray:
    v = np.array(values, dtype=float)
    return np.diag(v) if v.size == 6 else v.reshape(6, 6)


def _bounds(truth, width, floor):
    truth = np.asarray(truth, dtype=float)
    return truth - width * np.abs(truth) - floor, truth + width * np.abs(truth) + floor


def module_settings(sc: Scenario, robot: Robot) -> list[ModuleSettings]:
    """One ModuleSettings per module: gains, adaptation bounds around the truth, initial estimates
    (1 + initial_error) × truth, friction compensation from the robot's friction data."""
    c, ad = sc.controller, sc.controller.adaptation
    I_m = np.array([m.joint.I_m for m in robot.modules])
    k_gain = per_joint(c.k, robot.n) if c.k is not None else c.k_ratio * I_m
    rho = np.full(13, ad.rho_link) if not isinstance(ad.rho_link, list) else np.array(ad.rho_link)
    out = []
    for j, mod in enumerate(robot.modules):
        truth = mc.Estimates(mod.link_a.theta, mod.link_b.theta, mod.joint.I_m, mod.joint.disturbance)
        e = ad.initial_error
        initial = mc.Estimates((1 + e) * truth.theta_A, (1 + e) * truth.theta_C, (1 + e) * truth.I_m, 0.0)
        if ad.enabled:
            (A_lo, A_hi), (C_lo, C_hi) = (_bounds(truth.theta_A, ad.bound_width, ad.bound_floor),
                                          _bounds(truth.theta_C, ad.bound_width, ad.bound_floor))
            I_lo, I_hi = max(truth.I_m * (1 - ad.bound_width), 1e-3 * truth.I_m), truth.I_m * (1 + ad.bound_width)
            d_lo, d_hi = _bounds(truth.d, ad.bound_width, ad.bound_floor)
        else:  # bounds closed on the initial estimates: the P function holds them
            A_lo = A_hi = initial.theta_A
            C_lo = C_hi = initial.theta_C
            I_lo = I_hi = initial.I_m
            d_lo = d_hi = initial.d
        adaptation = mc.Adaptation(rho, rho, ad.rho_m, ad.rho_d, A_lo, A_hi, C_lo, C_hi, I_lo, I_hi,
                                   float(d_lo), float(d_hi))
        fc = c.friction_compensation
        friction = mc.Friction(fc.coulomb_scale * mod.joint.coulomb, fc.viscous_scale * mod.joint.viscous, fc.eps)
        gains = mc.Gains(_gain(c.K_A), _gain(c.K_C), float(k_gain[j]), c.lambda_)
        out.append(ModuleSettings(gains, adaptation, friction, initial, sc.T, ad.step, truth))
    return out
