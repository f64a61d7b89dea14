"""The arm as a kinematic tree in minimal coordinates: per joint its frame at q = 0 in the parent
joint's, and one rigid body (link a of module k with link b of module k+1) turning about its z axis.
The Exudyn plant's ObjectKinematicTree and the exported plant FMU's CasADi dynamics both read it."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .robot import Robot, Transform


def _pose(tf: Transform) -> tuple[np.ndarray, np.ndarray]:
    return tf.rotation.R, np.array(tf.translation, dtype=float)


def _compose(a, b):
    return a[0] @ b[0], a[1] + a[0] @ b[1]


def _combine(parts):
    """One rigid body from (mass, com, inertia about com) parts, all in the same frame."""
    m = sum(p[0] for p in parts)
    c = sum(p[0] * p[1] for p in parts) / m
    I = sum(p[2] + p[0] * ((p[1] - c) @ (p[1] - c) * np.eye(3) - np.outer(p[1] - c, p[1] - c)) for p in parts)
    return m, c, I


@dataclass(frozen=True)
class TreeData:
    """ObjectKinematicTree's parameters: joint k's body is link a of module k and link b of k+1."""

    rotations: list  # parent-joint R this-joint at q = 0: {A_k-1} → {C_k}
    offsets: list  # this joint's origin in the parent joint's frame
    masses: list
    coms: list
    inertias: list


def tree_data(robot: Robot) -> TreeData:
    rotations, offsets, masses, coms, inertias = [], [], [], [], []
    to_B = _pose(robot.base)
    mods = robot.modules
    for k, mod in enumerate(mods):
        R, p = _compose(to_B, _pose(mod.B_U_C))
        rotations.append(R)
        offsets.append(p)
        parts = [(mod.link_a.mass, np.array(mod.link_a.com, dtype=float), mod.link_a.inertia.matrix)]
        to_B = _compose(_pose(mod.A_U_T), _pose(mod.T_U_Bnext))
        if k + 1 < len(mods):  # link b of module 1 sits on the fixed base and never moves
            nxt = mods[k + 1]
            Rb, pb = _compose(to_B, _pose(nxt.B_U_C))
            parts.append((nxt.link_b.mass, pb + Rb @ np.array(nxt.link_b.com, dtype=float),
                          Rb @ nxt.link_b.inertia.matrix @ Rb.T))
        m, c, I = _combine(parts)
        masses.append(m)
        coms.append(c)
        inertias.append(I)
    return TreeData(rotations, offsets, masses, coms, inertias)
