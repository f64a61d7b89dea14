"""A robot description read from a URDF: the serial chain of revolute joints between two links,
one module per joint, with the drive data a URDF does not carry from a `drives` section.

The rules (docs/urdf-import.md):
- Bodies. The links a fixed joint joins are one body (masses, centres of mass and inertia tensors
  combined in the body's first link frame); links without an <inertial> weigh nothing. Beyond the
  tip, every joint is locked at 0 and what hangs there is carried by the last body (a gripper is a
  payload); a movable joint off the chain before the tip is a branch, refused.
- Frames. Module k's {B_k} is the frame of the body before joint k, {C_k} the joint's frame turned
  so that z is the joint's axis, {A_k} turns with q_k about it, {T_k} is the frame of the body
  after joint k (B_U_C = the joint's origin, and the fixed joints before it, times the axis' turn;
  A_U_T its inverse turn; T_U_Bnext the identity).
- Links. Link b of module 1 is the base body (fixed: its mass acts on nothing); the body between
  joints k and k + 1 is shared in halves by link a of module k and link b of module k + 1, each half
  with the body's centre of mass and half its inertia (together exactly the body); link a of the
  last module is the whole last body.
- Joints. Limits from <limit> (a continuous joint: ±CONTINUOUS rad), the effort the torque limit,
  <dynamics> damping and friction the viscous and Coulomb friction.
- Drives. Gear ratio, rotor inertia and harmonic drive from `drives` (one entry for every joint or
  one per joint name); with `rated_torque`, the entry's rotor inertia, stiffness, torque thresholds
  and damping are scaled by each joint's effort over it. Joints without an entry get DEFAULT_DRIVE.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .spatial import rotation_from_rpy, rpy_from_rotation, skew
from .yamlio import InputError, Problem

MAX_URDF_BYTES = 16 * 2 ** 20
CONTINUOUS = 1e3  # rad: the position limits given a continuous joint
BASE_MASS = 1.0  # kg: link b of module 1 where the base body has no mass (it is fixed: acts on nothing)
MOVABLE = {"revolute", "continuous"}
REFUSED = {"prismatic": "a prismatic joint (vdcsim's modules turn about their joint)",
           "floating": "a floating joint (vdcsim's arms stand on a fixed base)",
           "planar": "a planar joint (vdcsim's modules turn about one axis)"}
# the paper's module-1 drive (scenarios/robots/paper_3module.yaml): a 200 W frameless motor on a
# Harmonic Drive CSF-17-100, whose catalog rated torque is 31 N m
DEFAULT_DRIVE = {"gear_ratio": 100.0, "rotor_inertia": 3.0e-5, "rated_torque": 31.0,
                 "harmonic_drive": {"K1": 1.3e4, "K2": 1.8e4, "K3": 2.3e4, "T1": 3.9, "T2": 12.0, "damping": 5.0}}
DRIVE_KEYS = {"gear_ratio", "rotor_inertia", "rated_torque", "harmonic_drive", "coulomb_smoothing"}
SCALED = ("K1", "K2", "K3", "T1", "T2", "damping")  # with rotor_inertia: what rated_torque scales


@dataclass
class Body:
    """Rigid mass in one frame: m kg, centre of mass c (m), inertia I about c (kg m²)."""

    m: float = 0.0
    c: np.ndarray = field(default_factory=lambda: np.zeros(3))
    I: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def moved(self, R: np.ndarray, p: np.ndarray) -> Body:
        """The same mass seen from a frame in which this one is at (R, p)."""
        return Body(self.m, R @ self.c + p, R @ self.I @ R.T)

    def __add__(self, other: Body) -> Body:
        m = self.m + other.m
        if m == 0.0:
            return Body()
        c = (self.m * self.c + other.m * other.c) / m
        I = np.zeros((3, 3))
        for b in (self, other):
            d = b.c - c
            I += b.I + b.m * (d @ d * np.eye(3) - np.outer(d, d))  # parallel axes
        return Body(m, c, I)

    def scaled(self, f: float) -> Body:
        return Body(f * self.m, self.c.copy(), f * self.I)


@dataclass
class Joint:
    name: str
    type: str
    parent: str
    child: str
    R: np.ndarray
    p: np.ndarray
    axis: np.ndarray
    limit: dict
    dynamics: dict
    line: int | None


def _floats(text: str | None, n: int, what: str, where: str) -> np.ndarray:
    try:
        v = np.array([float(x) for x in (text or "").split()] or [0.0] * n)
    except ValueError:
        raise ValueError(f"{where}: {what} '{text}' is not {n} numbers") from None
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{where}: {what} '{text}' is not {n} finite numbers")
    return v


def _attributes(el, where: str) -> dict:
    """An element's numeric attributes (<limit>, <dynamics>) as floats."""
    if el is None:
        return {}
    return {key: float(_floats(text, 1, key, where)[0]) for key, text in el.attrib.items()}


def _origin(el, where: str) -> tuple[np.ndarray, np.ndarray]:
    o = el.find("origin") if el is not None else None
    if o is None:
        return np.eye(3), np.zeros(3)
    return rotation_from_rpy(_floats(o.get("rpy"), 3, "rpy", where)), _floats(o.get("xyz"), 3, "xyz", where)


def _inertial(link, where: str) -> Body:
    el = link.find("inertial")
    if el is None:
        return Body()
    R, p = _origin(el, where)
    m = _attributes(el.find("mass"), where).get("value", 0.0)
    g = {**dict.fromkeys(("ixx", "ixy", "ixz", "iyy", "iyz", "izz"), 0.0), **_attributes(el.find("inertia"), where)}
    I = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]], [g["ixz"], g["iyz"], g["izz"]]])
    if m < 0:
        raise ValueError(f"{where}: its <inertial> mass {m:g} kg is negative")
    return Body(m, p, R @ I @ R.T)


def _read(path: Path):
    """The URDF's links (name → body in the link's frame) and joints, each with its line."""
    if not path.is_file():
        raise InputError([Problem(str(path), None, "urdf", "not found" if not path.exists() else "not a file")])
    if path.stat().st_size > MAX_URDF_BYTES:
        raise InputError([Problem(str(path), None, "urdf", f"larger than {MAX_URDF_BYTES // 2 ** 20} MiB")])
    try:
        root = ET.fromstring(path.read_bytes())
    except ET.ParseError as exc:
        raise InputError([Problem(str(path), exc.position[0], "urdf", f"not well-formed XML: {exc}")]) from None
    if root.tag != "robot":
        raise InputError([Problem(str(path), None, "urdf", f"the root element is <{root.tag}>, not <robot>")])
    lines = _lines(path)
    problems, links, joints = [], {}, []
    for link in root.findall("link"):
        try:
            links[link.get("name")] = _inertial(link, f"link '{link.get('name')}'")
        except ValueError as exc:
            problems.append(Problem(str(path), None, "urdf", str(exc)))
    for j in root.findall("joint"):
        name, where = j.get("name"), f"joint '{j.get('name')}'"
        parent, child = j.find("parent"), j.find("child")
        try:
            R, p = _origin(j, where)
            axis = _floats((j.find("axis").get("xyz") if j.find("axis") is not None else "1 0 0"), 3, "axis", where)
            if not np.linalg.norm(axis) > 0:
                raise ValueError(f"{where}: axis '{j.find('axis').get('xyz')}' is not a direction")
            limit, dynamics = _attributes(j.find("limit"), where), _attributes(j.find("dynamics"), where)
        except ValueError as exc:
            problems.append(Problem(str(path), lines.get(name), "urdf", str(exc)))
            continue
        joints.append(Joint(name, j.get("type"), parent.get("link") if parent is not None else None,
                            child.get("link") if child is not None else None, R, p, axis, limit, dynamics,
                            lines.get(name)))
    if problems:
        raise InputError(problems)
    return root.get("name", path.stem), links, joints


def _lines(path: Path) -> dict[str, int]:
    """The line of every <joint> by its name (the first: a <transmission> names its joint again)."""
    out = {}
    for n, text in enumerate(path.read_text(errors="replace").splitlines(), 1):
        if "<joint" in text and 'name="' in text:
            out.setdefault(text.split('name="', 1)[1].split('"', 1)[0], n)
    return out


def _align(axis: np.ndarray) -> np.ndarray:
    """A rotation that takes z onto the unit axis (Rodrigues; a half turn about x for −z)."""
    a = axis / np.linalg.norm(axis)
    z = np.array([0.0, 0.0, 1.0])
    c, v = float(z @ a), np.cross(z, a)
    s = np.linalg.norm(v)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    K = skew(v / s)
    return np.eye(3) + s * K + (1 - c) * K @ K


@dataclass
class Conversion:
    data: dict  # the robot's data, as a robot file's `robot` holds it
    notes: list[str]  # what was merged, locked, defaulted: the output names it


def convert(path: str | Path, base: str | None = None, tip: str | None = None, drives: dict | None = None,
            gravity=(0.0, 0.0, 9.81), name: str | None = None, drives_at: tuple = (None, None)) -> Conversion:
    """The robot of a URDF's chain from base (default: its root link) to tip (default: where the
    chain of revolute joints ends); drives: as a robot file's `drives`, given at drives_at (its file
    and line, for the messages)."""
    path = Path(path)
    robot_name, links, joints = _read(path)

    def fail(text: str, line: int | None = None) -> InputError:
        return InputError([Problem(str(path), line, "urdf", text)])

    by_child, children = {}, {}
    for j in joints:
        if j.parent not in links or j.child not in links:
            raise fail(f"joint '{j.name}' joins '{j.parent}' and '{j.child}': the URDF has no such link", j.line)
        if j.child in by_child:
            raise fail(f"link '{j.child}' is the child of joints '{by_child[j.child].name}' and '{j.name}': a closed "
                       "chain (vdcsim's arms are serial)", j.line)
        by_child[j.child] = j
        children.setdefault(j.parent, []).append(j)
    roots = [k for k in links if k not in by_child]
    if len(roots) != 1:
        raise fail(f"expected one root link, found {len(roots)} ({', '.join(roots[:5])})")
    base = base or roots[0]
    if base not in links:
        raise fail(f"--base '{base}': no such link (links: {', '.join(list(links)[:12])})")
    chain = _chain(base, tip, links, by_child, children, fail)
    def wrong_drive(text: str) -> InputError:
        return InputError([Problem(str(drives_at[0] or path), drives_at[1], "drives", text)])

    notes = []
    bodies = _bodies(base, chain, links, children, notes)
    drive_of = _drives(drives or {}, [j.name for j in chain if j.type in MOVABLE], notes, wrong_drive)
    return Conversion(_robot(name or robot_name, gravity, chain, bodies, drive_of, notes, fail), notes)


def _chain(base, tip, links, by_child, children, fail) -> list[Joint]:
    """The movable joints from base to tip, each the first movable joint below the one before."""
    if tip is not None:
        if tip not in links:
            raise fail(f"--tip '{tip}': no such link")
        path, link = [], tip
        while link != base:
            if link not in by_child:
                raise fail(f"--tip '{tip}' is not below --base '{base}'")
            path.append(by_child[link])
            link = path[-1].parent
        path.reverse()
    else:
        path, link = [], base
        while True:
            nxt = [j for j in _reachable(link, children) if j.type in MOVABLE]
            if len(nxt) > 1:
                raise fail(f"link '{link}' branches into joints {', '.join(j.name for j in nxt)}: name the arm's "
                           "end with --tip (a branch off the chain is refused)", nxt[1].line)
            if not nxt:
                for j in _reachable(link, children):  # the arm's end, unless it goes on past another joint
                    if j.type in REFUSED and any(o.type in MOVABLE for o in _reachable(j.child, children, False)):
                        raise fail(f"joint '{j.name}' is {REFUSED[j.type]}", j.line)
                break
            path += _fixed_path(link, nxt[0], by_child) + [nxt[0]]
            link = nxt[0].child
    for j in path:
        if j.type in REFUSED:
            raise fail(f"joint '{j.name}' is {REFUSED[j.type]}", j.line)
        if j.type not in MOVABLE | {"fixed"}:
            raise fail(f"joint '{j.name}' has type '{j.type}' (expected revolute, continuous or fixed)", j.line)
    on_path = {j.name for j in path}
    movable = [j for j in path if j.type in MOVABLE]
    if not movable:
        raise fail(f"no revolute joint between '{base}' and '{tip or 'the tip'}'")
    for j in path:  # before the tip, every movable joint is on the chain
        for other in _reachable(j.parent, children):
            if other.type != "fixed" and other.name not in on_path:
                raise fail(f"joint '{other.name}' ({other.type}) leaves the chain at link '{other.parent}': a branch "
                           f"(--tip names where the arm ends; what hangs beyond it is carried locked)", other.line)
    return path


def _reachable(link, children, through_fixed_only: bool = True) -> list[Joint]:
    """The joints below link and the links fixed to it (or, through_fixed_only false: its whole subtree)."""
    out, todo = [], [link]
    while todo:
        for j in children.get(todo.pop(), []):
            out.append(j)
            if j.type == "fixed" or not through_fixed_only:
                todo.append(j.child)
    return out


def _fixed_path(link, joint, by_child) -> list[Joint]:
    path, at = [], joint.parent
    while at != link:
        path.append(by_child[at])
        at = path[-1].parent
    return path[::-1]


def _bodies(base, path, links, children, notes) -> list[Body]:
    """Per movable joint k the body after it (k = 1…n), and the base body first, each in its first
    link's frame; fixed subtrees merged, what lies beyond the tip locked at 0 and carried."""
    movable = [j for j in path if j.type in MOVABLE]
    starts = [base] + [j.child for j in movable]
    on_path = {j.name for j in path}
    out = []
    for k, start in enumerate(starts):
        last = k == len(starts) - 1
        body, todo, merged, locked = links[start], [(start, np.eye(3), np.zeros(3))], [], []
        while todo:
            link, R, p = todo.pop()
            for j in children.get(link, []):
                if j.type in MOVABLE and j.name in on_path or (j.type != "fixed" and not last):
                    continue  # the next module's joint (or a branch, refused before)
                if j.type != "fixed":
                    locked.append(j.name)
                Rj, pj = R @ j.R, R @ j.p + p
                body = body + links[j.child].moved(Rj, pj)
                merged.append(j.child)
                todo.append((j.child, Rj, pj))
        if merged:
            notes.append(f"body of '{start}': {', '.join(merged)} merged into it")
        if locked:
            notes.append(f"beyond the tip, locked at 0 and carried as a payload: {', '.join(locked)}")
        out.append(body)
    return out


def _robot(name, gravity, path, bodies, drive_of, notes, fail) -> dict:
    movable = [j for j in path if j.type in MOVABLE]
    halves = [bodies[0]] + [b.scaled(0.5) for b in bodies[1:-1]]
    if bodies[0].m == 0.0:
        halves[0] = Body(BASE_MASS, np.zeros(3), BASE_MASS * 1e-3 * np.eye(3))
        notes.append(f"link b of module 1 (the fixed base) has no mass in the URDF: given {BASE_MASS:g} kg, which "
                     "acts on nothing")
    modules, R_up, p_up = [], np.eye(3), np.zeros(3)  # the fixed joints since the body's first link
    for j in path:
        if j.type == "fixed":
            R_up, p_up = R_up @ j.R, R_up @ j.p + p_up
            continue
        k = len(modules)
        R_BJ, p_BJ = R_up @ j.R, R_up @ j.p + p_up
        R_al = _align(j.axis)
        R_BC = R_BJ @ R_al
        b = halves[k].moved(R_BC.T, -R_BC.T @ p_BJ)  # the body before joint k, from {C_k}
        a = (bodies[k + 1] if k == len(movable) - 1 else halves[k + 1]).moved(R_al.T, np.zeros(3))  # after, in {A_k}
        for what, body in (("before", b), ("after", a)):
            if body.m <= 0.0:
                raise fail(f"the body {what} joint '{j.name}' has no mass: every vdcsim link has one (give its links "
                           "an <inertial>)", j.line)
        joint, harmonic_drive = _joint(j, drive_of[j.name])
        modules.append({"name": j.name, "B_U_C": _transform(R_BC, p_BJ), "A_U_T": _transform(R_al.T, np.zeros(3)),
                        "link_a": _link(a), "link_b": _link(b), "joint": joint})
        if harmonic_drive is not None:
            modules[-1]["harmonic_drive"] = harmonic_drive
        R_up, p_up = np.eye(3), np.zeros(3)
    return {"name": name, "gravity": list(gravity) if isinstance(gravity, (list, tuple)) else gravity,
            "modules": modules}


def _transform(R, p) -> dict:
    return {"rotation": {"rpy": [float(x) for x in rpy_from_rotation(R)]}, "translation": [float(x) for x in p]}


def _link(b: Body) -> dict:
    I = (b.I + b.I.T) / 2
    return {"mass": float(b.m), "com": [float(x) for x in b.c],
            "inertia": {"xx": float(I[0, 0]), "yy": float(I[1, 1]), "zz": float(I[2, 2]), "xy": float(I[0, 1]),
                        "xz": float(I[0, 2]), "yz": float(I[1, 2])}}


def _joint(j: Joint, drive: dict) -> tuple[dict, dict | None]:
    """The joint's data (limits, friction, its drive's gear and rotor) and its harmonic drive, the
    drive scaled by effort / rated_torque where both are given."""
    lim, dyn = j.limit, j.dynamics
    lo, hi = (-CONTINUOUS, CONTINUOUS) if j.type == "continuous" else (lim.get("lower", 0.0), lim.get("upper", 0.0))
    effort = lim.get("effort", 0.0)
    rated = drive.get("rated_torque")
    s = effort / rated if rated and 0 < effort < 1e300 else 1.0
    out = {"position_limits": [lo, hi], "viscous": dyn.get("damping", 0.0), "coulomb": dyn.get("friction", 0.0),
           "gear_ratio": drive["gear_ratio"], "rotor_inertia": s * drive["rotor_inertia"]}
    if "coulomb_smoothing" in drive:
        out["coulomb_smoothing"] = drive["coulomb_smoothing"]
    if lim.get("velocity", 0.0) > 0:
        out["velocity_limit"] = lim["velocity"]
    if 0 < effort < 1e300:
        out["torque_limit"] = effort
    hd = drive.get("harmonic_drive")
    return out, None if hd is None else {**hd, **{key: s * hd[key] for key in SCALED if key in hd}}


def _drives(drives: dict, names: list[str], notes, fail) -> dict:
    """Per joint name its drive entry: the one for every joint, or its own; the default where none."""
    if not isinstance(drives, dict):
        raise fail("expected a mapping (one drive for every joint, or one per joint name)")
    if set(drives) <= DRIVE_KEYS:
        entries = {n: drives for n in names} if drives else {}
    else:
        unknown = sorted(set(map(str, drives)) - set(names))
        if unknown:
            raise fail(f"'{unknown[0]}' is neither a drive key ({', '.join(sorted(DRIVE_KEYS))}) nor a joint of the "
                       f"chain ({', '.join(names)})")
        entries = drives
    if defaulted := [n for n in names if n not in entries]:
        hd = DEFAULT_DRIVE["harmonic_drive"]
        notes.append(f"drives of {', '.join(defaulted)}: the default, the paper's module-1 drive (gear ratio "
                     f"{DEFAULT_DRIVE['gear_ratio']:g}, rotor inertia {DEFAULT_DRIVE['rotor_inertia']:g} kg m², "
                     f"K1/K2/K3 {hd['K1']:g}/{hd['K2']:g}/{hd['K3']:g} N m/rad, T1/T2 {hd['T1']:g}/{hd['T2']:g} N m, "
                     f"damping {hd['damping']:g} N m s/rad, for its rated {DEFAULT_DRIVE['rated_torque']:g} N m; "
                     "scaled by each joint's effort)")
    out = {}
    for n in names:
        entry = entries.get(n, {})
        if not isinstance(entry, dict) or set(entry) - DRIVE_KEYS:
            raise fail(f"{n}: expected a mapping of {', '.join(sorted(DRIVE_KEYS))}")
        out[n] = drive = {**DEFAULT_DRIVE, **entry}
        hd = drive.get("harmonic_drive")
        numbers = [(key, drive[key]) for key in ("gear_ratio", "rotor_inertia", "rated_torque") if key in drive]
        numbers += [(f"harmonic_drive.{key}", hd[key]) for key in SCALED if isinstance(hd, dict) and key in hd]
        for key, value in numbers:
            number = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not number or not (value > 0 or key == "harmonic_drive.damping" and value == 0):
                raise fail(f"{n}: {key}: {value!r}: expected a positive number (SI units: kg m², N m, N m/rad)")
        if hd is not None and not isinstance(hd, dict):
            raise fail(f"{n}: harmonic_drive: expected a mapping of K1, K2, K3, T1, T2, damping")
    return out
