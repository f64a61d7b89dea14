"""Which variable of an FMU carries each of our ports, checked before a run: it must exist, have
the right causality, and a unit compatible with ours where the FMU declares one."""
from __future__ import annotations

from functools import lru_cache

from fmpy import read_model_description

from fmus import variables

from . import ports as P


def _normalise(unit: str) -> str:
    u = unit.replace(" ", "").replace("*", ".").replace("·", ".")
    return {"Nm": "N.m", "Nm/rad": "N.m/rad", "rad/s^2": "rad/s2", "m/s^2": "m/s2"}.get(u, u)


@lru_cache(maxsize=None)
def port_table(role: str, n: int) -> dict[str, tuple[str, str | None]]:
    """Our ports: name → (causality seen from the FMU, unit), from vdcsim's own variable tables."""
    table = variables.master(n) if role == "master" else variables.module()
    return {s.name: (s.causality, s.unit) for s in table.scalars if s.causality in ("input", "output")}


# a module controller needs its sensor and torque; a master every port of A–D and the cycle
REQUIRED = {"module": {"q", P.TORQUE}}


def resolve(path: str, role: str, n: int, mapping: dict[str, str]) -> tuple[dict[str, str | None], list[str]]:
    """port → the FMU's variable name (None: the FMU lacks it) and the problems found, each naming
    the variable."""
    md = read_model_description(path)
    fmu_vars = {v.name: v for v in md.modelVariables}
    ours = port_table(role, n)
    problems, resolved = [], {}
    for port in mapping:
        if port not in ours:
            problems.append(f"'{port}' is not a port of a {role} node (ports are e.g. {', '.join(list(ours)[:6])}, …)")
    for port, (causality, unit) in ours.items():
        name = mapping.get(port, port)
        var = fmu_vars.get(name)
        if var is None:
            if port in mapping:
                problems.append(f"port '{port}': the FMU has no variable '{name}'")
            resolved[port] = None
            continue
        if var.causality != causality:
            problems.append(f"port '{port}': variable '{name}' has causality '{var.causality}', expected '{causality}'")
            continue
        declared = var.unit or (var.declaredType.unit if getattr(var, "declaredType", None) else None)
        if unit and declared and _normalise(declared) != _normalise(unit):
            problems.append(f"port '{port}': variable '{name}' has unit '{declared}', expected '{unit}'")
            continue
        resolved[port] = name
    for port in sorted(REQUIRED.get(role, ours)):
        if resolved.get(port) is None and not any(p.startswith(f"port '{port}'") for p in problems):
            problems.append(f"port '{port}' is required but the FMU has no variable for it (map it in 'mapping')")
    return resolved, problems
