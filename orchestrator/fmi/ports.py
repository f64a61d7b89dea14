"""The fields each communication carries, and the FMU variable names they travel in: read off the
module FMU's variable table (fmus/variables.py), which also makes config.h and both model
descriptions.

Master FMU: ``A[k].f`` and ``C[k].f`` are inputs, ``B[k].f`` and ``D[k].f`` outputs. Module FMU:
``A.f`` and ``C.f`` are outputs, ``B.f`` and ``D.f`` inputs; its sensors are ``q`` and ``qdot``
(its encoder) and ``q_link`` (an output encoder's angle) and its torque command is ``tau``. The wiring between them is this table, not code.
"""
from __future__ import annotations

from fmus import variables

_MODULE = variables.module()


def _fields(message: str) -> list[str]:
    """The module FMU's variables of one message ('B.seq', 'B.C_V[1]', …), in table order, unprefixed."""
    return [s.name[len(message) + 1:] for s in _MODULE.scalars if s.name.startswith(message + ".")]


FIELDS = {message: _fields(message) for message in "ABCD"}
SENSORS = [s.name for s in _MODULE.scalars if s.causality == "input" and "." not in s.name]  # q, q̇, q_link
TORQUE = "tau"
# logged from every module controller once per period
DIAGNOSTICS = [s.name for s in _MODULE.scalars if s.logged]


def master_names(message: str, k: int) -> list[str]:
    """Master FMU variables of message A–D for module k (1-based)."""
    return [f"{message}[{k}].{f}" for f in FIELDS[message]]


def module_names(message: str) -> list[str]:
    return [f"{message}.{f}" for f in FIELDS[message]]


GIVE = "give"  # A's field that a module without the drive damping leaves out of its frame


def words(message: str, give: bool = True) -> int:
    """Numbers one module's part of the message carries: its payload on the bus (A's give only where
    the modules damp their drives)."""
    return len([f for f in FIELDS[message] if give or f != GIVE])
