"""The fields each communication carries, and the FMU variable names they travel in.

Master FMU: ``A[k].f`` and ``C[k].f`` are inputs, ``B[k].f`` and ``D[k].f`` outputs. Module FMU:
``A.f`` and ``C.f`` are outputs, ``B.f`` and ``D.f`` inputs; its sensors are ``q`` and ``qdot``
and its torque command is ``tau``. The wiring between them is this table, not code.
"""
from __future__ import annotations


def _vec(name: str, size: int) -> list[str]:
    return [f"{name}[{i}]" for i in range(1, size + 1)]


FIELDS = {
    "A": ["q", "qdot"],
    "B": ["seq", "t0", "qdot_r", *_vec("C_V", 6), *_vec("C_Vr", 6), *_vec("dC_Vr", 6), *_vec("C_g", 3),
          "qd", "qd_dot", "qd_ddot"],
    "C": [*_vec("A_Fstar_r", 6), *_vec("C_Fstar_r", 6)],
    "D": ["tau_a"],
}
SENSORS = ["q", "qdot"]
TORQUE = "tau"
# logged from every module controller once per period
DIAGNOSTICS = ["tau_star", *_vec("theta_hat_A", 13), *_vec("theta_hat_C", 13), "I_m_hat", "d_hat",
               "nu_A", "nu_C", "nu_joint", "nu_m"]


def master_names(message: str, k: int) -> list[str]:
    """Master FMU variables of message A–D for module k (1-based)."""
    return [f"{message}[{k}].{f}" for f in FIELDS[message]]


def module_names(message: str) -> list[str]:
    return [f"{message}.{f}" for f in FIELDS[message]]


def words(message: str) -> int:
    """Numbers one module's part of the message carries: its payload on the bus."""
    return len(FIELDS[message])
