"""The controller's settings: the scenario's ``controller`` section (λ, gains, adaptation, friction
compensation) and what it implies for each module's controller, from the robot's truth."""
from __future__ import annotations

from typing import Annotated, Literal, Optional, Union

import numpy as np
from pydantic import Field, model_validator

from . import module_control as mc
from .description.rigid_body import mass_matrix
from .description.robot import Robot, TransmissionHarmonic
from .description.schema import Finite, NonNegative, PerJoint, Positive, Strict, per_joint
from .reference import ModuleSettings, inverse_dynamics, joint_inertia


class Adaptation(Strict):
    enabled: bool = Field(True, description="run the adaptation laws (18), (19), (32), (33); false: fixed estimates")
    rho_link: Union[Positive, Annotated[list[Positive], Field(min_length=13, max_length=13)]] = Field(
        100.0, description="ρ of (18), (19): one value or 13; the rate of θ̂ per unit of s_A, s_C, so SI units of θ per (s · s_A)")
    rho_m: Positive = Field(1000.0, description="ρ_m of (32): kg m² per (s · its regressor's rad²/s³)")
    rho_d: Positive = Field(1e4, description="ρ_d of (33): N m per (s · rad/s)")
    initial_error: Annotated[float, Field(gt=-1, allow_inf_nan=False)] = Field(
        0.3, description="θ̂ and Î_m start at (1 + initial_error) × truth; d̂ as initial_disturbance says")
    initial_disturbance: Literal["zero", "holding"] = Field(
        "zero", description="d̂'s start: zero (the paper's experiment), or holding: the torque that holds the arm "
                            "at its start less what the initial estimates' model holds it with, so the controller "
                            "takes over the holding command without a bump (d̂'s bounds widened to take it in)")
    bound_width: Positive = Field(1.0, description="bounds are truth ± bound_width·|truth| ± bound_floor "
                                                  "(I_m's lower bound at least 1e-3 × truth: an inertia stays positive)")
    bound_floor: NonNegative = Field(0.05, description="absolute margin of every bound, in the unit of each parameter (kg, kg m, kg m², N m)")
    step: Positive = Field(1e-4, description="internal step of the adaptation laws, s")

    @model_validator(mode="after")
    def _start_inside(self):
        if abs(self.initial_error) > self.bound_width:
            raise ValueError(f"initial_error = {self.initial_error} puts the estimates outside bound_width = "
                             f"{self.bound_width}")
        return self


class FrictionCompensation(Strict):
    coulomb_scale: NonNegative = Field(1.0, description="F_c of §5.3 as a fraction of the robot's")
    viscous_scale: NonNegative = Field(1.0, description="b of §5.3 as a fraction of the robot's")
    eps: Positive = Field(1e-3, description="ε of tanh(q̇_r/ε), rad/s")


class DriveDamping(Strict):
    """The drive damping of dual (docs/drive-damping.md): each joint's required rate (1) — its own loop's
    and the master's, which A carries it to — gives way by α_k φ̃_k low-passed at ω_g,k, φ̃ the
    second-order high-pass at ω_d of the wind-up the two encoders measure less J_k q̈_kd / K1_k, what
    the desired motion's acceleration needs. α_k given per joint, or from the robot's data: α_k =
    2 ratio ω_k, ω_k = √(K1_k / J_k) the drive's frequency with its rotor held, J_k the link-side
    inertia about the joint at the start pose — the ratio the link's mode would have on a motor that
    followed its required rate exactly (the friction, the loops and the arm's other joints take some)."""

    ratio: Optional[Positive] = Field(None, description="the damping ratio α_k = 2 ratio ω_k aims at")
    gain: Optional[PerJoint] = Field(None, description="α_k itself, one value or one per joint, 1/s (≥ 0)")
    corner: Positive = Field(10.0, description="ω_d, the corner of the wind-up's second-order high-pass (the "
                                               "static wind-up and the motion's slow one it leaves alone), 1/s")
    roll_off: Positive = Field(4.0, description="ω_g,k / ω_k, the give's low-pass as a multiple of the drive's "
                                                "frequency ω_k (its lag at the drive mode offsets the high-pass's lead)")

    @model_validator(mode="after")
    def _one_gain(self):
        if (self.ratio is None) == (self.gain is None):
            raise ValueError("give ratio (α from the robot's data) or gain (α per joint, 1/s), not both or neither")
        return self


class TransmissionErrorMap(Strict):
    """The gear's transmission error as the controller knows it: e(θ_m) = Σ a_i sin(i θ_m + p_i), a
    calibration's harmonics (`vdcsim te-map` of a calibration run) or the robot's, their amplitudes
    scaled and the wave generator's angle offset as a calibration may have them wrong. The drive's
    estimates read the motor encoder as the gear's output θ + ê(θ), and the loops its rate
    (docs/drive-damping.md)."""

    harmonics: Optional[list[list[TransmissionHarmonic]]] = Field(
        None, description="the map's harmonics, one list per joint (order, amplitude rad at the link, phase rad); "
                          "none: the robot file's (harmonic_drive.transmission_error)")
    scale: NonNegative = Field(1.0, description="the map's amplitudes as a multiple of these (1: as given)")
    offset: Finite = Field(0.0, description="the map's wave-generator angle less the true one, rad of the motor "
                                            "(harmonic i's phase off by i × offset)")


class Compliance(Strict):
    mode: Literal[mc.MODES] = Field(
        "none", description="none: the encoder's angle is the link's; deflection: q̂ = θ − Φ(τ̄_s) from the motor "
                            "encoder and the drive's stiffness law; dual: a link encoder corrects it, q̂ = θ − Φ(τ̄_s) − δ̂")
    omega_f: Positive = Field(30.0, description="low-pass of the flexspline-torque estimate τ̂_s = τ_a + d̂, 1/s")
    omega_c: Positive = Field(20.0, description="crossover of the dual-encoder filter of δ̂: the link encoder below it, "
                                               "the motor encoder above, 1/s")
    stiffness_scale: Positive = Field(1.0, description="the controller's K1, K2, K3 as a multiple of the robot's drive "
                                                       "data (1: an exact stiffness model)")
    damping: Optional[DriveDamping] = Field(None, description="the drive damping (dual only: it reads the link "
                                                              "encoder); none: off")
    transmission_error: Optional[TransmissionErrorMap] = Field(
        None, description="the transmission error's map the drive's estimates subtract (deflection, dual); none: off")

    @model_validator(mode="after")
    def _damping_reads_the_link_encoder(self):
        if self.damping is not None and self.mode != "dual":
            raise ValueError(f"damping needs mode: dual (it measures the wind-up with the link encoder); mode is "
                             f"{self.mode}")
        return self

    @model_validator(mode="after")
    def _map_of_a_drive(self):
        if self.transmission_error is not None and self.mode == "none":
            raise ValueError("transmission_error needs mode: deflection or dual (the map corrects the drive's "
                             "estimates); mode is none")
        return self


class Bandwidth(Strict):
    """K_X = bandwidth × M_X: the link's own spatial mass matrix about its frame's origin (rigid_body.
    mass_matrix), so that the link's velocity error decays at one rate whatever its size — a gain
    derived from the robot's data, the same rule for every link and every arm."""

    bandwidth: Positive = Field(description="the rate the link's velocity error decays at, 1/s")


Gain6 = Union[Annotated[list[Positive], Field(min_length=6, max_length=6)],
              Annotated[list[Finite], Field(min_length=36, max_length=36)], Bandwidth]


class Controller(Strict):
    lambda_: Positive = Field(50.0, alias="lambda", description="λ of (1), 1/s")
    K_A: Gain6 = Field([200.0, 200.0, 200.0, 2.0, 2.0, 2.0], description="K_A of (10): a diagonal (6) or 6×6 rows (36); "
                       "N s/m for the force rows, N m s/rad for the moment rows; or {bandwidth: 1/s}: that rate times "
                       "each link a's spatial mass matrix")
    K_C: Gain6 = Field([200.0, 200.0, 200.0, 2.0, 2.0, 2.0], description="K_C of (11), as K_A (for each link b): N s/m, "
                       "N m s/rad")
    k: Optional[PerJoint] = Field(None, description="k_k of (29), N m s/rad; default k_ratio × I_m")
    k_ratio: Positive = Field(300.0, description="k_k / I_mk when k is not given, 1/s")
    adaptation: Adaptation = Field(Adaptation(), description="the parameter adaptation (18), (19), (32), (33)")
    friction_compensation: FrictionCompensation = Field(
        FrictionCompensation(), description="the friction the controller compensates (spec §5.3)")
    compliance: Compliance = Field(Compliance(), description="the link-angle estimate on harmonic drives")


def _gain(values, link) -> np.ndarray:
    """K of (10), (11) for a link: given, or its bandwidth times the link's spatial mass matrix."""
    if isinstance(values, Bandwidth):
        return values.bandwidth * mass_matrix(link.mass, np.array(link.com, dtype=float), link.inertia.matrix)
    v = np.array(values, dtype=float)
    return np.diag(v) if v.size == 6 else v.reshape(6, 6)


def _bounds(truth, width, floor):
    truth = np.asarray(truth, dtype=float)
    return truth - width * np.abs(truth) - floor, truth + width * np.abs(truth) + floor


def link_inertia(robot: Robot, q0) -> np.ndarray:
    """J_k = M_kk(q0) − N_k² J_mk: the link side's inertia about joint k with every other joint held."""
    return np.diag(joint_inertia(robot, q0)) - [m.joint.I_m for m in robot.modules]


def drive_frequency(robot: Robot, J) -> np.ndarray:
    """ω_k = √(K1_k / J_k): the drive's frequency with its rotor held (the catalog K1, not the
    controller's scaled model)."""
    with np.errstate(divide="ignore"):  # a link without inertia: ω = inf, which the scenario's checks refuse
        return np.sqrt([m.harmonic_drive.K1 for m in robot.modules] / np.asarray(J))


def damping_gains(d: DriveDamping, robot: Robot, J) -> np.ndarray:
    """α_k: given, or 2 ratio ω_k (drive_frequency at the link-side inertias J, link_inertia's)."""
    if d.gain is not None:
        return per_joint(d.gain, robot.n)
    return 2 * d.ratio * drive_frequency(robot, J)


def compliance(c: Compliance, robot: Robot, holding, q0) -> list[mc.Compliance]:
    """Each module's link-angle estimate: its drive's law with K scaled by stiffness_scale, τ̄_s from
    the holding torque; and its drive damping's gain and link-side inertia."""
    if c.mode == "none":
        return [mc.Compliance()] * robot.n
    damped = [{}] * robot.n  # without the damping its fields keep mc.Compliance's defaults (α = 0: off)
    if (d := c.damping) is not None:
        J = link_inertia(robot, q0)
        damped = [dict(alpha=float(a), omega_d=d.corner, omega_g=float(g), J=float(j)) for a, g, j in
                  zip(damping_gains(d, robot, J), d.roll_off * drive_frequency(robot, J), J)]
    out = []
    for mod, tau, extra in zip(robot.modules, holding, damped):
        hd, s = mod.harmonic_drive, c.stiffness_scale
        drive = mc.Stiffness(s * hd.K1, s * hd.K2, s * hd.K3, hd.T1, hd.T2)
        out.append(mc.Compliance(c.mode, drive, c.omega_f, c.omega_c, float(tau), **extra,
                                 te=transmission_error_map(c.transmission_error, mod, len(out))))
    return out


def transmission_error_map(te: TransmissionErrorMap | None, mod, k: int) -> tuple[tuple[float, float, float], ...]:
    """ê(θ) of module k as (f, a, p): e(θ_m) at θ_m = N θ, f = i N, a = scale a_i, p = p_i + i offset."""
    if te is None:
        return ()
    N = mod.joint.gear_ratio
    given = te.harmonics[k] if te.harmonics is not None else mod.harmonic_drive.transmission_error
    return tuple((float(h.order * N), float(te.scale * h.amplitude), float(h.phase + h.order * te.offset))
                 for h in given if te.scale * h.amplitude != 0)


def module_settings(c: Controller, robot: Robot, T: float, q0=None) -> list[ModuleSettings]:
    """One ModuleSettings per module for the master period T: gains, adaptation bounds around the
    truth, initial estimates (1 + initial_error) × truth (d̂ per initial_disturbance), friction
    compensation from the robot's friction data. The arm starts held at rest at q0 (default: zeros):
    the link-angle estimate starts from the torque the motor holds it with (gravity and d, the
    plant's start), which a controller reads off its own command — not from its 30 % wrong model,
    which would put 0.3 φ into q̂."""
    ad = c.adaptation
    q0 = np.zeros(robot.n) if q0 is None else np.asarray(q0, dtype=float)
    zeros = np.zeros(robot.n)
    holding = inverse_dynamics(robot, q0, zeros, zeros) + [m.joint.disturbance for m in robot.modules]
    drives = compliance(c.compliance, robot, holding, q0)
    I_m = np.array([m.joint.I_m for m in robot.modules])
    k_gain = per_joint(c.k, robot.n) if c.k is not None else c.k_ratio * I_m
    rho = np.full(13, ad.rho_link) if not isinstance(ad.rho_link, list) else np.array(ad.rho_link)
    out = []
    for j, mod in enumerate(robot.modules):
        truth = mc.Estimates(mod.link_a.theta, mod.link_b.theta, mod.joint.I_m, mod.joint.disturbance)
        e = ad.initial_error
        # τ at rest is linear in θ (Y θ): the initial estimates' model holds the arm with (1 + e) × gravity
        gravity = holding[j] - truth.d
        d0 = holding[j] - (1 + e) * gravity if ad.initial_disturbance == "holding" else 0.0
        initial = mc.Estimates((1 + e) * truth.theta_A, (1 + e) * truth.theta_C, (1 + e) * truth.I_m, d0)
        if ad.enabled:
            (A_lo, A_hi), (C_lo, C_hi) = (_bounds(truth.theta_A, ad.bound_width, ad.bound_floor),
                                          _bounds(truth.theta_C, ad.bound_width, ad.bound_floor))
            I_lo, I_hi = max(truth.I_m * (1 - ad.bound_width), 1e-3 * truth.I_m), truth.I_m * (1 + ad.bound_width)
            d_lo, d_hi = _bounds(truth.d, ad.bound_width, ad.bound_floor)
            if ad.initial_disturbance == "holding":  # still around the truth: the P function's lemma holds
                d_lo, d_hi = min(d_lo, d0), max(d_hi, d0)
        else:  # bounds closed on the initial estimates: the P function holds them
            A_lo = A_hi = initial.theta_A
            C_lo = C_hi = initial.theta_C
            I_lo = I_hi = initial.I_m
            d_lo = d_hi = initial.d
        adaptation = mc.Adaptation(rho, rho, ad.rho_m, ad.rho_d, A_lo, A_hi, C_lo, C_hi, I_lo, I_hi,
                                   float(d_lo), float(d_hi))
        fc = c.friction_compensation
        friction = mc.Friction(fc.coulomb_scale * mod.joint.coulomb, fc.viscous_scale * mod.joint.viscous, fc.eps)
        gains = mc.Gains(_gain(c.K_A, mod.link_a), _gain(c.K_C, mod.link_b), float(k_gain[j]), c.lambda_)
        out.append(ModuleSettings(gains, adaptation, friction, initial, T, ad.step, truth, drives[j]))
    return out
