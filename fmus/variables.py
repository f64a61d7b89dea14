"""The one variable table of each FMU. config.h and both modelDescription.xml files come from here.

A row declares a scalar or an array of scalars: its FMI name (arrays get ``[i]`` per element,
1-based), the C member of ModelData that holds it, causality, start value(s), unit and meaning.
Arrays of a module (master FMU) are ``member[N_MODULES][size]`` and are named ``group[k].name``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from controllers.module_control import TE_HARMONICS

GENERATED = Path(__file__).resolve().parent / "generated"
EYE3 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
V6 = ["m/s"] * 3 + ["rad/s"] * 3
A6 = ["m/s2"] * 3 + ["rad/s2"] * 3
F6 = ["N"] * 3 + ["N.m"] * 3
THETA = ["kg", "kg.m", "kg.m", "kg.m"] + ["kg.m2"] * 9

# name: (kg, m, s, rad) exponents, for the UnitDefinitions of both FMI versions
UNITS = {
    "s": (0, 0, 1, 0), "1/s": (0, 0, -1, 0), "m": (0, 1, 0, 0), "m/s": (0, 1, -1, 0), "m/s2": (0, 1, -2, 0),
    "rad": (0, 0, 0, 1), "rad/s": (0, 0, -1, 1), "rad/s2": (0, 0, -2, 1), "kg": (1, 0, 0, 0),
    "kg.m": (1, 1, 0, 0), "kg.m2": (1, 2, 0, 0), "N": (1, 1, -2, 0), "N.m": (1, 2, -2, 0),
    "N.m.s/rad": (1, 2, -1, -1), "N.m/rad": (1, 2, -2, -1), "N.s/m": (1, 0, -1, 0),
    "N.m.s2/rad2": (1, 2, 0, -2), "J": (1, 2, -2, 0), "1/rad": (0, 0, 0, -1),
}


@dataclass(frozen=True)
class Row:
    name: str  # FMI name; "{k}" is the module index in the master FMU
    member: str  # C member of ModelData
    causality: str  # parameter | input | output
    size: int = 1  # elements per module (or in all)
    start: float | list = 0.0
    unit: str | list | None = None
    description: str = ""
    per_module: bool = False  # master FMU: one block per module
    logged: bool = False  # module FMU: a diagnostic the run logs every period
    continuous: bool = False  # an input that varies between communication points (a sensor); every
    # other input and output changes only at communication points: discrete, held by any importer
    integer: bool = False  # a counter: FMI 2 Integer / FMI 3 Int64 (an int64_t in ModelData); else Real / Float64

    @property
    def variability(self) -> str:
        return "fixed" if self.causality == "parameter" else "continuous" if self.continuous else "discrete"

    @property
    def seconds(self) -> bool:
        """A time or a period: held as a double in every build (fmu_types.h, vdc_real)."""
        return self.unit == "s"

    @property
    def ctype(self) -> str:
        return "int64_t" if self.integer else "double" if self.seconds else "vdc_real"


@dataclass(frozen=True)
class Scalar:
    vr: int
    name: str
    member: str
    index: int  # flat element index into the member
    causality: str
    start: float
    unit: str | None
    description: str
    logged: bool = False
    variability: str = "discrete"
    integer: bool = False
    ctype: str = "vdc_real"  # its C type in ModelData


@dataclass
class Table:
    model_identifier: str
    description: str
    rows: list[Row]
    n_modules: int | None = None  # master FMU: built for this many modules
    state_header: str | None = "state.h"  # internal state beyond the variables (ModelState)
    folder: str = "module"  # the FMU's own sources: fmus/<folder>/model.c (and its state header)
    generated: tuple = ()  # generated C files it compiles beside them (paths)
    defines: tuple = ()  # (name, value) for config.h: sizes and constants its model.c reads
    feedthrough: bool = True  # False: its outputs depend on its state alone (declared: dependencies="")
    scalars: list[Scalar] = field(default_factory=list)

    def __post_init__(self):
        vr = 1
        for row in self.rows:
            blocks = range(self.n_modules) if row.per_module else [None]
            for k in blocks:
                for i in range(row.size):
                    base = row.name.format(k=k + 1) if k is not None else row.name
                    name = f"{base}[{i + 1}]" if row.size > 1 else base
                    flat = (k or 0) * row.size + i
                    # a list: one start per element, or per element of every module
                    start = (row.start[i if len(row.start) == row.size else flat] if isinstance(row.start, list)
                             else row.start)
                    unit = row.unit[i] if isinstance(row.unit, list) else row.unit
                    self.scalars.append(Scalar(vr, name, row.member, flat, row.causality, float(start), unit,
                                               row.description, row.logged, row.variability, row.integer,
                                               row.ctype))
                    vr += 1

    def members(self):
        """(member, C declaration) in declaration order."""
        out = []
        for row in self.rows:
            dims = ("[N_MODULES]" if row.per_module else "") + (f"[{row.size}]" if row.size > 1 else "")
            out.append((row.member, f"{row.ctype} {row.member}{dims}"))
        return out

    def vr(self, name: str) -> int:
        return next(s.vr for s in self.scalars if s.name == name)


def _gain(diag):
    return np.diag(diag).ravel().tolist()


MASTER, MODULE, PLANT = "vdc_master", "vdc_module", "vdc_plant"  # the FMUs' model identifiers


def master(n: int) -> Table:
    m = dict(per_module=True)
    return Table(MASTER, f"VDC master node: kinematics of a {n}-module arm (paper §2.3 steps 2 and 6)", [
        Row("lambda", "lambda_", "parameter", start=50.0, unit="1/s", description="λ of (1)"),
        Row("gravity", "g", "parameter", 3, [0.0, 0.0, 9.8], "m/s2", "Ig, the upward gravity vector in {I}"),
        Row("base.R", "base_R", "parameter", 9, EYE3, None, "IRB_1, row by row"),
        Row("base.p", "base_p", "parameter", 3, 0.0, "m", "origin of {B_1} in {I}"),
        Row("module[{k}].B_U_C.R", "BC_R", "parameter", 9, EYE3, None, "B_kRC_k, row by row", **m),
        Row("module[{k}].B_U_C.p", "BC_p", "parameter", 3, 0.0, "m", "origin of {C_k} in {B_k}", **m),
        Row("module[{k}].A_U_T.R", "AT_R", "parameter", 9, EYE3, None, "A_kRT_k, row by row", **m),
        Row("module[{k}].A_U_T.p", "AT_p", "parameter", 3, 0.0, "m", "origin of {T_k} in {A_k}", **m),
        Row("module[{k}].T_U_Bnext.R", "TB_R", "parameter", 9, EYE3, None, "T_kRB_k+1, row by row", **m),
        Row("module[{k}].T_U_Bnext.p", "TB_p", "parameter", 3, 0.0, "m", "origin of {B_k+1} in {T_k}", **m),
        Row("seq", "seq", "input", 1, 0, None, "number of the period (1, 2, ...); B carries it", integer=True),
        Row("t0", "t0", "input", 1, 0.0, "s", "start time of the period, when the trajectory samples hold"),
        Row("A[{k}].q", "q", "input", 1, 0.0, "rad", "Communication A: joint angle q_k", **m),
        Row("A[{k}].qdot", "qdot", "input", 1, 0.0, "rad/s", "Communication A: joint rate q̇_k", **m),
        Row("A[{k}].give", "give", "input", 1, 0.0, "rad/s", "Communication A: the rate joint k gives way by (its "
            "drive damping), taken from q̇_kr (1)", **m),
        Row("traj[{k}].qd", "qd", "input", 1, 0.0, "rad", "desired angle q_kd at t0", **m),
        Row("traj[{k}].qd_dot", "qd_dot", "input", 1, 0.0, "rad/s", "desired rate at t0", **m),
        Row("traj[{k}].qd_ddot", "qd_ddot", "input", 1, 0.0, "rad/s2", "desired acceleration at t0", **m),
        Row("C[{k}].A_Fstar_r", "A_Fs_r", "input", 6, 0.0, F6, "Communication C: A_kF*_r", **m),
        Row("C[{k}].C_Fstar_r", "C_Fs_r", "input", 6, 0.0, F6, "Communication C: C_kF*_r", **m),
        Row("B[{k}].seq", "B_seq", "output", 1, 0, None, "Communication B: period number", integer=True, **m),
        Row("B[{k}].t0", "B_t0", "output", 1, 0.0, "s", "Communication B: time of the samples", **m),
        Row("B[{k}].qdot_r", "B_qdot_r", "output", 1, 0.0, "rad/s", "Communication B: q̇_kr (1)", **m),
        Row("B[{k}].C_V", "B_C_V", "output", 6, 0.0, V6, "Communication B: C_kV (2)", **m),
        Row("B[{k}].C_Vr", "B_C_Vr", "output", 6, 0.0, V6, "Communication B: C_kVr (5)", **m),
        Row("B[{k}].dC_Vr", "B_dC_Vr", "output", 6, 0.0, A6, "Communication B: d/dt(C_kVr) (spec §5.1)", **m),
        Row("B[{k}].C_g", "B_C_g", "output", 3, 0.0, "m/s2", "Communication B: C_kR_I g", **m),
        Row("B[{k}].qd", "B_qd", "output", 1, 0.0, "rad", "Communication B: q_kd at t0", **m),
        Row("B[{k}].qd_dot", "B_qd_dot", "output", 1, 0.0, "rad/s", "Communication B: q̇_kd at t0", **m),
        Row("B[{k}].qd_ddot", "B_qd_ddot", "output", 1, 0.0, "rad/s2", "Communication B: q̈_kd at t0", **m),
        Row("D[{k}].tau_a", "D_tau_a", "output", 1, 0.0, "N.m", "Communication D: τ_ak (26)", **m),
    ], n_modules=n, state_header=None, folder="master")


def module() -> Table:
    return Table(MODULE, "VDC slave node: dynamics control of one module (paper §2.3 steps 4 and 8)",
                 _module_parameters() + _module_inputs() + _module_outputs(),
                 generated=tuple(GENERATED / f for f in ("vdc_regressor.c", "vdc_regressor.h")))


def plant(name: str, n: int, step: float, x0, v0, reach, generated) -> Table:
    """The exported plant of an n-joint arm (rigid: x0 = q0; compliant: x0 = (q0, θ0)), stepped at
    step by RK44; reach: per joint H/k_h of its hysteresis slider, 0 where none. Its outputs are
    functions of its state alone: no feedthrough from τ."""
    compliant = len(x0) == 2 * n
    m = dict(per_module=True)
    state = dict(per_module=True, continuous=True)  # the arm's motion: continuous in time

    rows = [Row("step", "h", "parameter", 1, float(step), "s", "integration step (RK44); a longer communication step "
                "is cut into it, its last piece shorter"),
            Row("q0[{k}]", "q0", "parameter", 1, list(x0[:n]), "rad", "initial link angle", **m),
            Row("qdot0[{k}]", "qdot0", "parameter", 1, list(v0[:n]), "rad/s", "initial link rate", **m)]
    if compliant:
        rows += [Row("theta0[{k}]", "theta0", "parameter", 1, list(x0[n:]), "rad", "initial reflected motor angle θ_m/N",
                     **m),
                 Row("theta_dot0[{k}]", "theta_dot0", "parameter", 1, list(v0[n:]), "rad/s", "initial reflected motor rate",
                     **m)]
    rows += [Row("tau[{k}]", "tau", "input", 1, 0.0, "N.m", "joint torque command τ_k, held over the step; clipped to "
                 "the torque limit", **m),
             Row("q[{k}]", "q", "output", 1, 0.0, "rad", "link angle q_k", **state),
             Row("qdot[{k}]", "qdot", "output", 1, 0.0, "rad/s", "link rate", **state)]
    if compliant:
        rows += [Row("theta[{k}]", "theta", "output", 1, 0.0, "rad", "reflected motor angle θ_m/N", **state),
                 Row("theta_dot[{k}]", "theta_dot", "output", 1, 0.0, "rad/s", "reflected motor rate", **state),
                 Row("tau_s[{k}]", "tau_s", "output", 1, 0.0, "N.m", "torque the flexspline transmits", **state),
                 Row("slider[{k}]", "slider", "output", 1, 0.0, "rad", "the hysteresis slider's position x_k "
                     "(0 where the drive has none)", **state)]
    return Table(PLANT, f"vdcsim plant: the {n}-joint arm {name}, {'harmonic-drive compliant' if compliant else 'rigid'}"
                  f", RK44", rows, n_modules=n, folder="plant", generated=tuple(generated),
                  defines=(("N_COORD", len(x0)), ("COMPLIANT", int(compliant)),
                           ("SLIDER_REACH", "{" + ", ".join(repr(float(r)) for r in reach) + "}")), feedthrough=False)


def plant_ports(n: int, compliant: bool) -> Table:
    """The exported plant's table with neutral starts: the ports every plant FMU is mapped onto."""
    m = 2 * n if compliant else n
    return plant("of the scenario", n, 1e-4, np.zeros(m), np.zeros(m), np.ones(n), ())


def _module_parameters() -> list[Row]:
    """Gains, adaptation bounds and estimates, friction and compliance data, and the truth for ν."""
    return [
    Row("K_A", "K_A", "parameter", 36, _gain([200, 200, 200, 2, 2, 2]), None, "K_A of (10), row by row"),
    Row("K_C", "K_C", "parameter", 36, _gain([200, 200, 200, 2, 2, 2]), None, "K_C of (11), row by row"),
    Row("k", "k", "parameter", 1, 50.0, "N.m.s/rad", "k_k of (29)"),
    Row("lambda", "lambda_", "parameter", 1, 50.0, "1/s", "λ of (1), as the master's"),
    Row("T", "T", "parameter", 1, 1e-3, "s", "master period: the sensors are sampled for A at its multiples"),
    Row("adaptation_step", "h_adapt", "parameter", 1, 1e-4, "s", "internal step of the adaptation laws"),
    Row("rho_A", "rho_A", "parameter", 13, 100.0, None, "ρ_Aγ of (18)"),
    Row("rho_C", "rho_C", "parameter", 13, 100.0, None, "ρ_Cγ of (19)"),
    Row("rho_m", "rho_m", "parameter", 1, 1000.0, None, "ρ_m of (32)"),
    Row("rho_d", "rho_d", "parameter", 1, 1e4, None, "ρ_d of (33)"),
    Row("theta_A_lo", "theta_A_lo", "parameter", 13, -1e3, THETA, "lower bounds of θ_A"),
    Row("theta_A_hi", "theta_A_hi", "parameter", 13, 1e3, THETA, "upper bounds of θ_A"),
    Row("theta_C_lo", "theta_C_lo", "parameter", 13, -1e3, THETA, "lower bounds of θ_C"),
    Row("theta_C_hi", "theta_C_hi", "parameter", 13, 1e3, THETA, "upper bounds of θ_C"),
    Row("theta_A0", "theta_A0", "parameter", 13, 0.0, THETA, "initial estimate of θ_A"),
    Row("theta_C0", "theta_C0", "parameter", 13, 0.0, THETA, "initial estimate of θ_C"),
    Row("I_m_lo", "I_m_lo", "parameter", 1, 0.0, "kg.m2", "lower bound of I_m"),
    Row("I_m_hi", "I_m_hi", "parameter", 1, 10.0, "kg.m2", "upper bound of I_m"),
    Row("I_m0", "I_m0", "parameter", 1, 0.1, "kg.m2", "initial estimate of I_m"),
    Row("d_lo", "d_lo", "parameter", 1, -10.0, "N.m", "lower bound of d"),
    Row("d_hi", "d_hi", "parameter", 1, 10.0, "N.m", "upper bound of d"),
    Row("d0", "d0", "parameter", 1, 0.0, "N.m", "initial estimate of d"),
    Row("F_c", "F_c", "parameter", 1, 0.0, "N.m", "Coulomb level of the friction compensation (spec §5.3)"),
    Row("b", "b", "parameter", 1, 0.0, "N.m.s/rad", "viscous coefficient of the friction compensation"),
    Row("eps", "eps", "parameter", 1, 1e-3, "rad/s", "smooth-sign width ε of tanh(q̇_r/ε)"),
    Row("compliance.mode", "compliance_mode", "parameter", 1, 0, None,
        "link-angle estimate: 0 none (q is the link's), 1 deflection (q̂ = q − Φ(τ̄_s)), 2 dual (q̂ = q − Φ(τ̄_s) − δ̂)",
        integer=True),
    Row("drive.K1", "K1", "parameter", 1, 1e4, "N.m/rad", "the drive's stiffness up to T1, for Φ"),
    Row("drive.K2", "K2", "parameter", 1, 1e4, "N.m/rad", "stiffness from T1 to T2"),
    Row("drive.K3", "K3", "parameter", 1, 1e4, "N.m/rad", "stiffness above T2"),
    Row("drive.T1", "T1", "parameter", 1, 1.0, "N.m", "end of the first stiffness segment"),
    Row("drive.T2", "T2", "parameter", 1, 2.0, "N.m", "end of the second stiffness segment"),
    Row("compliance.omega_f", "omega_f", "parameter", 1, 30.0, "1/s", "low-pass of τ̂_s = τ_a + d̂"),
    Row("compliance.omega_c", "omega_c", "parameter", 1, 20.0, "1/s", "crossover of the δ̂ filter (dual)"),
    Row("compliance.tau_s0", "tau_s0", "parameter", 1, 0.0, "N.m", "τ̄_s at the start: the holding torque"),
    Row("compliance.alpha", "alpha", "parameter", 1, 0.0, "1/s", "the drive damping's gain α (dual; 0: off)"),
    Row("compliance.omega_d", "omega_d", "parameter", 1, 10.0, "1/s",
        "corner of the measured wind-up's second-order high-pass (dual)"),
    Row("compliance.omega_g", "omega_g", "parameter", 1, 400.0, "1/s", "low-pass of the drive damping's give (dual)"),
    Row("compliance.J", "J_link", "parameter", 1, 0.0, "kg.m2",
        "the link side's inertia J_k: the wind-up J_k q̈_kd / K1 the desired motion needs is not damped (dual)"),
    Row("compliance.te_f", "te_f", "parameter", TE_HARMONICS, 0.0, "1/rad",
        "the transmission-error map's frequencies f_i in θ (order × gear ratio): ê(θ) = Σ a_i sin(f_i θ + p_i)"),
    Row("compliance.te_a", "te_a", "parameter", TE_HARMONICS, 0.0, "rad", "the map's amplitudes a_i at the link (0: unused)"),
    Row("compliance.te_p", "te_p", "parameter", TE_HARMONICS, 0.0, "rad", "the map's phases p_i"),
    Row("truth.theta_A", "true_theta_A", "parameter", 13, 0.0, THETA, "true θ_A, for the diagnostic ν only"),
    Row("truth.theta_C", "true_theta_C", "parameter", 13, 0.0, THETA, "true θ_C, for the diagnostic ν only"),
    Row("truth.I_m", "true_I_m", "parameter", 1, 0.0, "kg.m2", "true I_m, for the diagnostic ν only"),
    Row("truth.d", "true_d", "parameter", 1, 0.0, "N.m", "true d, for the diagnostic ν only"),
    ]


def _module_inputs() -> list[Row]:
    """The sensors, and what B and D deliver."""
    return [
    Row("q", "q", "input", 1, 0.0, "rad", "measured joint angle", continuous=True),
    Row("qdot", "qdot", "input", 1, 0.0, "rad/s", "measured joint rate", continuous=True),
    Row("q_link", "q_link", "input", 1, 0.0, "rad", "the link encoder's angle (read by dual only)", continuous=True),
    Row("B.seq", "B_seq", "input", 1, 0, None, "Communication B: period number (0: none yet)", integer=True),
    Row("B.t0", "B_t0", "input", 1, 0.0, "s", "Communication B: time of the samples"),
    Row("B.qdot_r", "B_qdot_r", "input", 1, 0.0, "rad/s", "Communication B: q̇_kr"),
    Row("B.C_V", "B_C_V", "input", 6, 0.0, V6, "Communication B: C_kV"),
    Row("B.C_Vr", "B_C_Vr", "input", 6, 0.0, V6, "Communication B: C_kVr"),
    Row("B.dC_Vr", "B_dC_Vr", "input", 6, 0.0, A6, "Communication B: d/dt(C_kVr)"),
    Row("B.C_g", "B_C_g", "input", 3, 0.0, "m/s2", "Communication B: C_kR_I g"),
    Row("B.qd", "B_qd", "input", 1, 0.0, "rad", "Communication B: q_kd at t0"),
    Row("B.qd_dot", "B_qd_dot", "input", 1, 0.0, "rad/s", "Communication B: q̇_kd at t0"),
    Row("B.qd_ddot", "B_qd_ddot", "input", 1, 0.0, "rad/s2", "Communication B: q̈_kd at t0"),
    Row("D.tau_a", "D_tau_a", "input", 1, 0.0, "N.m", "Communication D: τ_ak"),
    ]


def _module_outputs() -> list[Row]:
    """A and C, the torque, and the diagnostics a log records."""
    return [
    Row("A.q", "A_q", "output", 1, 0.0, "rad", "Communication A: q_k sampled at the period start"),
    Row("A.qdot", "A_qdot", "output", 1, 0.0, "rad/s", "Communication A: q̇_k sampled at the period start"),
    Row("A.give", "A_give", "output", 1, 0.0, "rad/s", "Communication A: the drive damping's give at the period start"),
    Row("C.A_Fstar_r", "A_Fs_r", "output", 6, 0.0, F6, "Communication C: A_kF*_r (10)"),
    Row("C.C_Fstar_r", "C_Fs_r", "output", 6, 0.0, F6, "Communication C: C_kF*_r (11)"),
    Row("tau", "tau", "output", 1, 0.0, "N.m", "joint torque command τ_k = τ*_k + τ_ak (28)"),
    Row("tau_star", "tau_star", "output", 1, 0.0, "N.m", "τ*_k (29)", logged=True),
    Row("qdot_r", "qdot_r", "output", 1, 0.0, "rad/s", "q̇_kr of the local loop (1)"),
    Row("qddot_r", "qddot_r", "output", 1, 0.0, "rad/s2", "q̈_kr of the local loop"),
    Row("theta_hat_A", "theta_hat_A", "output", 13, 0.0, THETA, "θ̂_A (18)", logged=True),
    Row("theta_hat_C", "theta_hat_C", "output", 13, 0.0, THETA, "θ̂_C (19)", logged=True),
    Row("I_m_hat", "I_m_hat", "output", 1, 0.0, "kg.m2", "Î_m (32)", logged=True),
    Row("d_hat", "d_hat", "output", 1, 0.0, "N.m", "d̂ (33)", logged=True),
    Row("s_A", "s_A", "output", 13, 0.0, None, "s_A (16)"),
    Row("s_C", "s_C", "output", 13, 0.0, None, "s_C (17)"),
    Row("dV_A", "dV_A", "output", 6, 0.0, V6, "A_kVr − A_kV at the last B"),
    Row("dV_C", "dV_C", "output", 6, 0.0, V6, "C_kVr − C_kV at the last B"),
    Row("dqdot", "dqdot", "output", 1, 0.0, "rad/s", "q̇_kr − q̇_k of the local loop"),
    Row("q_hat", "q_hat", "output", 1, 0.0, "rad", "the link-angle estimate q̂ the controller uses"),
    Row("tau_s_hat", "tau_s_hat", "output", 1, 0.0, "N.m", "τ̄_s, the low-passed flexspline torque", logged=True),
    Row("phi_hat", "phi_hat", "output", 1, 0.0, "rad", "φ̂ = Φ(τ̄_s), the estimated wind-up", logged=True),
    Row("delta_hat", "delta_hat", "output", 1, 0.0, "rad", "δ̂, the link encoder's correction (dual)", logged=True),
    Row("drive_damping", "drive_damping", "output", 1, 0.0, "rad/s", "α_k φ̃_k low-passed, the rate the joint gives way by (dual)",
        logged=True),
    Row("nu_A", "nu_A", "output", 1, 0.0, "J", "ν_Ak (37), with the truth parameters", logged=True),
    Row("nu_C", "nu_C", "output", 1, 0.0, "J", "ν_Ck (38), with the truth parameters", logged=True),
    Row("nu_joint", "nu_joint", "output", 1, 0.0, "J", "ν_k (39), with the truth parameters", logged=True),
    Row("nu_m", "nu_m", "output", 1, 0.0, "J", "ν_mk = ν_Ak + ν_Ck + ν_k (36)", logged=True),
    ]
