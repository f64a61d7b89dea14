"""The slave node's computations for module k (paper §2.3, steps 4 and 8; spec §5.2–5.3).

Plain functions of one module's signals; the adaptation state is passed in and returned, so the
same code serves as the oracle of the module-controller FMU and of the closed-loop reference run.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .kinematics import link_required_acceleration, required_joint_acceleration, required_joint_velocity
from .pfunction import p_update
from .description.rigid_body import regressor
from .description.spatial import Rz, U_joint, z_tau


@dataclass(frozen=True)
class BMessage:
    """What Communication B delivers to slave k (spec §4)."""

    qdot_r: float  # q̇_kr
    C_V: np.ndarray  # C_kV (6,)
    C_Vr: np.ndarray  # C_kVr (6,)
    dC_Vr: np.ndarray  # d/dt(C_kVr) (6,)
    C_g: np.ndarray  # C_kR_I g (3,)
    qd: float  # q_kd, q̇_kd, q̈_kd at the period start
    qd_dot: float
    qd_ddot: float
    seq: int = 0  # number of the period (0: no message)
    t0: float = 0.0  # start time of the period, when the samples hold


@dataclass(frozen=True)
class Gains:
    K_A: np.ndarray  # (6,6) positive definite
    K_C: np.ndarray  # (6,6) positive definite
    k: float  # k_k > 0
    lam: float  # λ of (1), the same as the master's


@dataclass(frozen=True)
class Adaptation:
    """Update gains ρ and bounds of every adapted parameter, (18), (19), (32), (33)."""

    rho_A: np.ndarray  # (13,)
    rho_C: np.ndarray
    rho_m: float
    rho_d: float
    theta_A_lo: np.ndarray
    theta_A_hi: np.ndarray
    theta_C_lo: np.ndarray
    theta_C_hi: np.ndarray
    I_m_lo: float
    I_m_hi: float
    d_lo: float
    d_hi: float


@dataclass(frozen=True)
class Friction:
    """The friction compensation model of spec §5.3."""

    F_c: float = 0.0  # Coulomb level, N m
    b: float = 0.0  # viscous, N m s/rad
    eps: float = 1e-3  # smooth-sign width, rad/s


@dataclass(frozen=True)
class Stiffness:
    """The controller's model of its drive: the catalog law's K1, K2, K3 (N m/rad) and T1, T2 (N m)."""

    K1: float
    K2: float
    K3: float
    T1: float
    T2: float


TE_HARMONICS = 4  # the transmission-error map's harmonics a module controller (and its FMU) holds
MODES = ("none", "deflection", "dual")  # their codes 0, 1, 2 are the module FMU's compliance.mode


@dataclass(frozen=True)
class Compliance:
    """The link-angle estimate of a module with a harmonic drive: none (the encoder's angle is q),
    deflection (motor encoder, q̂ = θ − Φ(τ̄_s)) or dual (and a link encoder, q̂ = θ − Φ(τ̄_s) − δ̂)."""

    mode: str = "none"
    drive: Stiffness | None = None  # Φ's data; needed by deflection and dual
    omega_f: float = 30.0  # 1/s, the low-pass of the flexspline-torque estimate
    omega_c: float = 20.0  # 1/s, the complementary filter's crossover (dual)
    tau_s0: float = 0.0  # N m, τ̄_s at the start: the holding torque of the start pose
    alpha: float = 0.0  # 1/s, the drive damping's gain (dual; 0: off)
    omega_d: float = 10.0  # 1/s, the corner of the measured wind-up's second-order high-pass (dual)
    omega_g: float = 400.0  # 1/s, the low-pass of the give (dual)
    J: float = 0.0  # kg m², the link side's inertia: the wind-up J q̈_kd / K1 the desired motion needs is not damped
    # the drive's transmission-error map ê(θ) = Σ a sin(f θ + p), as (f, a, p): f = order × N per rad
    # of θ, a at the link (rad); empty: none (deflection, dual)
    te: tuple[tuple[float, float, float], ...] = ()


@dataclass(frozen=True)
class DriveEstimate:
    """The state of the link-angle estimate: τ̄_s (N m), the deflection correction δ̂ (rad), and the
    drive damping's two low-passes φ̄₁, φ̄₂ (rad) of its high-pass and its give (rad/s)."""

    tau_s: float = 0.0
    delta: float = 0.0
    phi_bar: tuple[float, float] = (0.0, 0.0)
    give: float = 0.0


def with_te(x, theta, c: Compliance):
    """x + ê(θ): a quantity the motor encoder's θ enters, read as the gear's output θ + ê(θ) by the
    transmission-error map (x itself without a map, bit for bit). ê is added last, to the wind-up's small
    differences rather than to θ, so that single precision does not round it into θ's last bits."""
    return x + sum(a * np.sin(f * theta + p) for f, a, p in c.te) if c.te else x


def gear_output_rate(theta, theta_dot, c: Compliance):
    """d/dt (θ + ê(θ)) = θ̇ + θ̇ ê'(θ): the gear output's rate, the joint rate the loops use."""
    return theta_dot + theta_dot * sum(a * f * np.cos(f * theta + p) for f, a, p in c.te) if c.te else theta_dot


def deflection_law(drive: Stiffness, tau):
    """Φ(τ) = κ⁻¹(τ): the catalog's piecewise-linear wind-up at a transmitted torque (spec §3)."""
    phi1 = drive.T1 / drive.K1
    phi2 = phi1 + (drive.T2 - drive.T1) / drive.K2
    a = abs(tau)
    phi = a / drive.K1 if a <= drive.T1 else (phi1 + (a - drive.T1) / drive.K2 if a <= drive.T2
                                              else phi2 + (a - drive.T2) / drive.K3)
    return float(np.sign(tau) * phi)


def deflection_estimate(de: DriveEstimate, c: Compliance) -> float:
    """φ̂ = Φ(τ̄_s); none: 0."""
    return 0.0 if c.mode == "none" else deflection_law(c.drive, de.tau_s)


def link_angle_estimate(theta, de: DriveEstimate, c: Compliance):
    """q̂ = θ + ê(θ) − φ̂ − δ̂ (δ̂ = 0 with deflection); none: the encoder's angle as it is."""
    if c.mode == "none":
        return theta
    return with_te(theta - deflection_estimate(de, c) - de.delta, theta, c)


def wind_up(theta, q_link, qd_ddot, c: Compliance) -> float:
    """φ_e = θ + ê(θ) − q_link − J q̈_kd / K1: the wind-up the encoders measure less what the desired
    motion's acceleration needs."""
    return with_te(theta - q_link - c.J * qd_ddot / c.drive.K1, theta, c)


def seeded_drive(de: DriveEstimate, theta, q_link, qd_ddot, c: Compliance) -> DriveEstimate:
    """The estimate before the first step: dual starts δ̂ where its filter would settle on the first
    reading, θ + ê(θ) − Φ(τ̄_s) − q_link (so q̂ = q_link at the start), not at a stiffness model's error,
    and the damping's high-pass at rest on the reading (φ̄₁ = φ_e, φ̄₂ = 0: no give at the start)."""
    if c.mode != "dual":
        return de
    return DriveEstimate(de.tau_s, with_te(theta - deflection_law(c.drive, de.tau_s) - q_link, theta, c),
                         (wind_up(theta, q_link, qd_ddot, c), 0.0), de.give)


def high_passed_give(theta, q_link, qd_ddot, de: DriveEstimate, c: Compliance) -> float:
    """α φ̃, φ̃ = φ_e − φ̄₁ − φ̄₂: φ_e through the second-order high-pass s²/(s + ω_d)²."""
    return c.alpha * (wind_up(theta, q_link, qd_ddot, c) - de.phi_bar[0] - de.phi_bar[1])


def drive_damping(de: DriveEstimate, c: Compliance) -> float:
    """The rate the joint gives way by — in its own loop and, sent up in A, in the master's (1)
    (docs/drive-damping.md): α φ̃ low-passed at ω_g; 0 without a link encoder."""
    return de.give if c.mode == "dual" else 0.0


def filter_drive(de: DriveEstimate, theta, q_link, qd_ddot, tau_a, d_hat, c: Compliance, dt: float) -> DriveEstimate:
    """One step of the exact first-order holds: τ̄_s → τ̂_s = τ_ak + d̂ at ω_f (the flexspline carries
    what the link needs, τ_a, and what the joint loop has found missing, d̂); δ̂ → θ + ê(θ) − Φ(τ̄_s) −
    q_link at ω_c (dual: the link encoder corrects the stiffness model's error at low frequency); at ω_d
    φ̄₁ → φ_e and φ̄₂ → φ_e − φ̄₁, and the give → α φ̃ at ω_g (dual)."""
    if c.mode == "none":
        return de
    delta, phi_bar, give = de.delta, de.phi_bar, de.give
    if c.mode == "dual":
        delta += -np.expm1(-c.omega_c * dt) * with_te(theta - deflection_law(c.drive, de.tau_s) - q_link - delta,
                                                      theta, c)
        give += -np.expm1(-c.omega_g * dt) * (high_passed_give(theta, q_link, qd_ddot, de, c) - give)
        g, hp = -np.expm1(-c.omega_d * dt), wind_up(theta, q_link, qd_ddot, c) - phi_bar[0]
        phi_bar = (float(phi_bar[0] + g * hp), float(phi_bar[1] + g * (hp - phi_bar[1])))
    tau_s = de.tau_s + -np.expm1(-c.omega_f * dt) * (tau_a + d_hat - de.tau_s)
    return DriveEstimate(float(tau_s), float(delta), phi_bar, float(give))


@dataclass(frozen=True)
class Estimates:
    theta_A: np.ndarray  # θ̂_A (13,)
    theta_C: np.ndarray  # θ̂_C (13,)
    I_m: float  # Î_m
    d: float  # d̂


@dataclass(frozen=True)
class LinkStep:
    """Step 4 of slave k: link motion, required net forces (10), (11) and adaptation signals."""

    A_V: np.ndarray
    A_Vr: np.ndarray
    dA_Vr: np.ndarray
    Y_A: np.ndarray
    Y_C: np.ndarray
    A_Fstar_r: np.ndarray
    C_Fstar_r: np.ndarray
    s_A: np.ndarray
    s_C: np.ndarray


def link_velocities(q, qdot, qdot_r, C_V, C_Vr):
    """A_kV = C_kU_A_k^T C_kV + zτ q̇_k (8);  A_kVr = C_kU_A_k^T C_kVr + zτ q̇_kr (9)."""
    UT = U_joint(q).T
    return UT @ C_V + z_tau * qdot, UT @ C_Vr + z_tau * qdot_r


def required_net_force(Y, theta_hat, K, Vr, V):
    """F*_r = Y θ̂ + K (Vr − V)   (10), (11)"""
    return Y @ theta_hat + K @ (Vr - V)


def link_adaptation_signal(Y, Vr, V):
    """s = Y^T (Vr − V)   (16), (17)"""
    return Y.T @ (Vr - V)


def link_step(q, qdot, B: BMessage, est: Estimates, gains: Gains) -> LinkStep:
    """Step 4: (8)–(13), (16), (17) after Communication B has arrived."""
    A_V, A_Vr = link_velocities(q, qdot, B.qdot_r, B.C_V, B.C_Vr)
    qddot_r = required_joint_acceleration(B.qd_dot, B.qd_ddot, qdot, gains.lam)
    dA_Vr = link_required_acceleration(q, qdot, qddot_r, B.C_Vr, B.dC_Vr)
    A_g = Rz(q).T @ B.C_g
    Y_A = regressor(dA_Vr, A_Vr, A_V[3:], A_g)  # (12), measured ω inside C
    Y_C = regressor(B.dC_Vr, B.C_Vr, B.C_V[3:], B.C_g)  # (13)
    return LinkStep(
        A_V, A_Vr, dA_Vr, Y_A, Y_C,
        A_Fstar_r=required_net_force(Y_A, est.theta_A, gains.K_A, A_Vr, A_V),
        C_Fstar_r=required_net_force(Y_C, est.theta_C, gains.K_C, B.C_Vr, B.C_V),
        s_A=link_adaptation_signal(Y_A, A_Vr, A_V),
        s_C=link_adaptation_signal(Y_C, B.C_Vr, B.C_V),
    )


def adapt_links(est: Estimates, step: LinkStep, ad: Adaptation, dt: float) -> Estimates:
    """(18), (19): one P-function step of θ̂_A and θ̂_C."""
    return replace(
        est,
        theta_A=p_update(est.theta_A, step.s_A, ad.rho_A, ad.theta_A_lo, ad.theta_A_hi, dt),
        theta_C=p_update(est.theta_C, step.s_C, ad.rho_C, ad.theta_C_lo, ad.theta_C_hi, dt),
    )


def desired_at(B: BMessage, t_since_B: float) -> tuple[float, float, float]:
    """q_kd, q̇_kd, q̈_kd extrapolated from the samples B carried (spec §5.2)."""
    tau = t_since_B
    return (B.qd + B.qd_dot * tau + 0.5 * B.qd_ddot * tau * tau, B.qd_dot + B.qd_ddot * tau, B.qd_ddot)


def friction_compensation(qdot_r, fr: Friction):
    """f_kr = F_c tanh(q̇_kr/ε) + b q̇_kr: non-decreasing in q̇_kr, so (30) holds with s_k = 0."""
    return fr.F_c * np.tanh(qdot_r / fr.eps) + fr.b * qdot_r


def joint_command(q, qdot, qd, qd_dot, qd_ddot, est: Estimates, gains: Gains, fr: Friction, give: float = 0.0):
    """τ*_k = Î_mk q̈_kr + f_kr + k_k(q̇_kr − q̇_k) + d̂_k (29), with (1) evaluated locally, less the
    rate the drive damping gives way by (drive_damping).

    Returns τ*_k, q̇_kr, q̈_kr.
    """
    qdot_r = required_joint_velocity(qd, qd_dot, q, gains.lam) - give  # (1)
    qddot_r = required_joint_acceleration(qd_dot, qd_ddot, qdot, gains.lam)
    tau_star = est.I_m * qddot_r + friction_compensation(qdot_r, fr) + gains.k * (qdot_r - qdot) + est.d
    return tau_star, qdot_r, qddot_r


def joint_adaptation_signals(qdot_r, qdot, qddot_r):
    """s_mk = (q̇_kr − q̇_k) q̈_kr (34);  s_dk = q̇_kr − q̇_k (35)."""
    return (qdot_r - qdot) * qddot_r, qdot_r - qdot


def adapt_joint(est: Estimates, qdot_r, qdot, qddot_r, ad: Adaptation, dt: float) -> Estimates:
    """(32), (33): one P-function step of Î_m and d̂."""
    s_m, s_d = joint_adaptation_signals(qdot_r, qdot, qddot_r)
    return replace(
        est,
        I_m=float(p_update(est.I_m, s_m, ad.rho_m, ad.I_m_lo, ad.I_m_hi, dt)),
        d=float(p_update(est.d, s_d, ad.rho_d, ad.d_lo, ad.d_hi, dt)),
    )


def joint_torque(tau_star, tau_a):
    """τ_k = τ*_k + τ_ak   (28)"""
    return tau_star + tau_a
