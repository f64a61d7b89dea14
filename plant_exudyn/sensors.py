"""Joint encoders: optional quantisation and a velocity estimate from the angle's history."""
from __future__ import annotations

from collections import deque

import numpy as np

from .settings import Encoder


class Encoders:
    """Turns the true angles and rates of n joints into what the modules measure."""

    def __init__(self, settings: Encoder, gear_ratios: np.ndarray):
        self.settings = settings
        # counts on the motor shaft divide the reflected angle θ_m/N N times finer
        shaft_ratio = gear_ratios if settings.side == "motor" else np.ones_like(gear_ratios)
        self.resolution = (2 * np.pi / (settings.counts_per_rev * shaft_ratio)
                           if settings.counts_per_rev else None)
        # the output encoder: the primary one (side link), or the one beside the motor encoder
        link_counts = settings.counts_per_rev if settings.side == "link" else settings.link_counts_per_rev
        self.link_resolution = 2 * np.pi / link_counts if link_counts else None
        self._history: deque[tuple[float, np.ndarray]] = deque()

    def quantise(self, angle: np.ndarray) -> np.ndarray:
        return angle if self.resolution is None else np.round(angle / self.resolution) * self.resolution

    def link(self, q: np.ndarray) -> np.ndarray:
        """The output encoder's angle of the link angles q."""
        r = self.link_resolution
        return q if r is None else np.round(q / r) * r

    def read(self, t: float, angle: np.ndarray, rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = self.quantise(angle)
        if self.settings.velocity == "exact":
            return q, rate  # the plant's read-only state: nothing to copy
        h = self._history
        h.append((t, q))
        window = self.settings.velocity_window
        while len(h) > 2 and h[1][0] <= t - window * (1 - 1e-9):
            h.popleft()
        t0, q0 = h[0]
        return q, (q - q0) / (t - t0) if t > t0 else np.zeros_like(q)
