"""Which variable of an FMU carries each of our ports, checked before a run: it must exist, have
the right causality, and a unit compatible with ours where the FMU declares one."""
from __future__ import annotations

import os
import re
import zipfile
from functools import lru_cache
from pathlib import Path

from controllers.description.yamlio import file_problem
from fmus import variables

from orchestrator.fmi import ports as P


MAX_FMU_BYTES = 1 << 30  # of an FMU file
MAX_UNPACKED_BYTES = 1 << 30  # what an FMU may unpack to (every run unpacks each of its FMUs)
MAX_MEMBERS = 100_000  # files in an FMU
MAX_DESCRIPTION_BYTES = 64 << 20  # of a modelDescription.xml: tens of thousands of variables
MAX_VARIABLES = 200_000  # of one FMU (vdcsim's module FMU has ~150); a parse costs ~0.3 ms each


def archive_problem(path) -> str | None:
    """Why a file cannot be unpacked as an FMU (None: it can): not a regular file, too large, not a
    zip archive, unpacking to too much, no modelDescription.xml."""
    if (why := file_problem(path, "an FMU file", MAX_FMU_BYTES)) is not None:
        return why
    try:
        with zipfile.ZipFile(path) as z:
            members = z.infolist()
    except (zipfile.BadZipFile, OSError) as exc:
        return f"is not an FMU: not a zip archive ({exc})"
    unpacked = sum(m.file_size for m in members)
    if len(members) > MAX_MEMBERS or unpacked > MAX_UNPACKED_BYTES:
        return (f"unpacks to {len(members)} files, {unpacked} bytes; an FMU may unpack to at most {MAX_MEMBERS} "
                f"files, {MAX_UNPACKED_BYTES} bytes")
    description = next((m for m in members if m.filename == "modelDescription.xml"), None)
    if description is None:
        return "is not an FMU: it has no modelDescription.xml"
    if description.file_size > MAX_DESCRIPTION_BYTES:
        return (f"its modelDescription.xml has {description.file_size} bytes; at most {MAX_DESCRIPTION_BYTES} are "
                "read")
    if (count := _variables_in(path)) > MAX_VARIABLES:
        return f"declares {count} variables; at most {MAX_VARIABLES} are read"
    if (identifier := model_identifier(path)) is not None and not PLAIN_NAME.fullmatch(identifier):
        return (f"its modelIdentifier '{identifier}' is not a plain file name: the library it names must lie "
                "inside the FMU's binaries folder")
    return None


PLAIN_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]*")  # no folder, no "..": a file in binaries/<platform>/


def _head(path, size: int = 1 << 16) -> str:
    """The start of an FMU's modelDescription.xml (its root element and co-simulation entry)."""
    with zipfile.ZipFile(path) as z, z.open("modelDescription.xml") as f:
        return f.read(size).decode("utf-8", errors="replace")


def _variables_in(path) -> int:
    """The variables an FMU declares, counted in its description's bytes (a valueReference each),
    read in pieces before any parse: bounded in memory whatever the file says."""
    key, count, carry = b"valueReference=", 0, b""
    with zipfile.ZipFile(path) as z, z.open("modelDescription.xml") as f:
        while piece := f.read(1 << 20):
            text = carry + piece  # one that spans two pieces is whole here, and was not before
            count += text.count(key)
            carry = text[1 - len(key):]
    return count


def fmi_version(path) -> str:
    """An FMU's fmiVersion, from the root element alone (no parse of its variables)."""
    m = re.search(r'fmiVersion\s*=\s*"([^"]*)"', _head(path, 4096))
    return m.group(1) if m else ""


def model_identifier(path) -> str | None:
    """The co-simulation modelIdentifier: the name of the FMU's library."""
    m = re.search(r'<CoSimulation[^>]*?modelIdentifier\s*=\s*"([^"]*)"', _head(path))
    return m.group(1) if m else None


@lru_cache(maxsize=64)
def _description(path: str, identity: tuple):
    from fmpy import read_model_description  # on first use: a scenario of vdcsim's own FMUs reads none (44 ms)

    return read_model_description(path)


def file_version(path) -> tuple:
    """What tells a file's versions apart without reading it: its inode, size and modification time
    (a rebuilt file, replaced atomically, differs); OSError where there is none."""
    st = os.stat(path)
    return st.st_ino, st.st_size, st.st_mtime_ns


def read_description(path) -> object:
    """fmpy's model description of an FMU file, parsed once per version of the file (file_version).
    A run reads each file's several times, a sweep's runs the same files again; callers only read it."""
    return _description(str(Path(path).resolve()), file_version(path))


def fmu_problem(path) -> str | None:
    """Why a file cannot be a co-simulation FMU (None: it can): archive_problem's, or its
    modelDescription.xml malformed or without co-simulation."""
    if (why := archive_problem(path)) is not None:
        return why
    try:
        md = read_description(path)
    except Exception as exc:  # noqa: BLE001 - lxml's, fmpy's own, a missing attribute: all the file's fault
        return f"its modelDescription.xml cannot be read: {str(exc).strip() or type(exc).__name__}"
    if md.coSimulation is None:
        return "is not a co-simulation FMU (no <CoSimulation> in its modelDescription.xml)"
    return None


def parameter_problems(path, parameters) -> list[str]:
    """The given parameters the FMU does not have as parameters."""
    variables = {v.name: v for v in read_description(path).modelVariables}
    out = []
    for name in parameters:
        var = variables.get(name)
        if var is None:
            out.append(f"parameter '{name}': the FMU has no such variable")
        elif var.causality != "parameter" or var.variability == "constant":
            out.append(f"parameter '{name}': its causality is '{var.causality}' ({var.variability}), not a "
                       "tunable or fixed parameter")
    return out


def modules_of_master(path) -> int:
    """How many modules a master FMU with vdcsim's variable names serves (its A[k].q inputs)."""
    names = {v.name for v in read_description(path).modelVariables}
    n = 0
    while f"A[{n + 1}].q" in names:
        n += 1
    return n


def _normalise(unit: str) -> str:
    u = unit.replace(" ", "").replace("*", ".").replace("·", ".")
    return {"Nm": "N.m", "Nm/rad": "N.m/rad", "rad/s^2": "rad/s2", "m/s^2": "m/s2"}.get(u, u)


PLANT_ROLES = {"rigid plant": False, "compliant plant": True}  # a plant FMU's role by the scenario's variant


def _table(role: str, n: int) -> variables.Table:
    if role in PLANT_ROLES:
        return variables.plant_ports(n, PLANT_ROLES[role])
    return variables.master(n) if role == "master" else variables.module()


@lru_cache(maxsize=None)
def port_table(role: str, n: int) -> dict[str, tuple[str, str | None]]:
    """Our ports: name → (causality seen from the FMU, unit), from vdcsim's own variable tables."""
    return {s.name: (s.causality, s.unit) for s in _table(role, n).scalars if s.causality in ("input", "output")}


def _required(role: str, n: int) -> set[str]:
    """A module controller needs its sensor and torque; a plant its torques, angles and rates (θ where
    compliant; the drive's torque and slider are optional); a master every port of A–D and the cycle."""
    if role == "module":
        return {"q", P.TORQUE}
    if role in PLANT_ROLES:
        return {p for p in port_table(role, n) if not p.startswith(PLANT_OPTIONAL)}
    return set(port_table(role, n))


PLANT_OPTIONAL = ("tau_s[", "slider[")


def resolve(path: str, role: str, n: int, mapping: dict[str, str]) -> tuple[dict[str, str | None], list[str]]:
    """port → the FMU's variable name (None: the FMU lacks it) and the problems found, each naming
    the variable."""
    md = read_description(path)
    fmu_vars = {v.name: v for v in md.modelVariables}
    ours = port_table(role, n)
    problems, resolved = [], {}
    for port in mapping:
        if port not in ours:
            problems.append(f"'{port}' is not a port of a {role}{'' if role in PLANT_ROLES else ' node'} (ports are e.g. {', '.join(list(ours)[:6])}, …)")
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
    for port in sorted(_required(role, n)):
        if resolved.get(port) is None and not any(p.startswith(f"port '{port}'") for p in problems):
            problems.append(f"port '{port}' is required but the FMU has no variable for it (map it in 'mapping')")
    return resolved, problems
