"""The arm drawn headless from what a log carries for viewers: the URDF attachment's visuals, posed
by the /tf records (nothing of the robot's own data), as Foxglove's 3D panel or RViz draw it."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from controllers.description.spatial import rotation_from_rpy


def visuals(description: str) -> list[tuple[str, np.ndarray, np.ndarray, float, float, tuple]]:
    """(link, R, p, radius, length, rgba) of each cylinder of a URDF, in its link's frame."""
    out = []
    for link in ET.fromstring(description).iter("link"):
        for vis in link.iter("visual"):
            cyl = vis.find("geometry/cylinder")
            if cyl is None:
                continue
            origin = vis.find("origin")
            xyz = np.fromstring(origin.get("xyz", "0 0 0"), sep=" ") if origin is not None else np.zeros(3)
            rpy = np.fromstring(origin.get("rpy", "0 0 0"), sep=" ") if origin is not None else np.zeros(3)
            colour = vis.find("material/color")
            rgba = tuple(np.fromstring(colour.get("rgba"), sep=" ")) if colour is not None else (0.6, 0.6, 0.6, 1.0)
            out.append((link.get("name"), rotation_from_rpy(rpy), xyz, float(cyl.get("radius")),
                        float(cyl.get("length")), rgba))
    return out


def _quaternion_matrix(q) -> np.ndarray:
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def world_poses(transforms) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each frame's pose in "world", composing one /tf record's parent → child transforms."""
    edges = {tf.child_frame_id: tf for tf in transforms}
    poses = {"world": (np.eye(3), np.zeros(3))}
    while len(poses) <= len(edges):
        grown = False
        for child, tf in edges.items():
            if child not in poses and tf.parent_frame_id in poses:
                R0, p0 = poses[tf.parent_frame_id]
                t = tf.translation
                poses[child] = (R0 @ _quaternion_matrix(tf.rotation), p0 + R0 @ np.array([t.x, t.y, t.z]))
                grown = True
        if not grown:
            break  # frames not connected to world are not drawn
    return poses


def read_view(path: Path) -> tuple[str | None, list]:
    """The log's URDF and its /tf records as (t, poses)."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        description = next((a.data.decode() for a in reader.iter_attachments() if a.name == "robot.urdf"), None)
        records = [(m.log_time / 1e9, world_poses(d.transforms))
                   for _, _, m, d in reader.iter_decoded_messages(topics=["/tf"])]
    return description, records


def draw(ax, shapes, poses, alpha: float = 1.0) -> None:
    """Each cylinder as a surface, posed by its link's frame."""
    u, h = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.array([-0.5, 0.5]))
    for link, R, p, radius, length, rgba in shapes:
        if link not in poses:
            continue
        Rw, pw = poses[link]
        local = np.stack([radius * np.cos(u), radius * np.sin(u), length * h], axis=-1) @ R.T + p
        world = local @ Rw.T + pw
        ax.plot_surface(world[..., 0], world[..., 1], world[..., 2], color=rgba[:3], alpha=alpha * rgba[3],
                        linewidth=0, shade=True)
