"""Plant settings, as a scenario's ``plant`` section gives them."""
from __future__ import annotations

from typing import Annotated, Literal, Optional

from pydantic import Field

from controllers.description.schema import Positive, Strict


class Encoder(Strict):
    """What a module's controller measures of its joint."""

    side: Literal["link", "motor"] = Field(
        "link", description="link: an output encoder; motor: θ_m/N from the motor encoder (no output encoder)")
    counts_per_rev: Optional[Annotated[int, Field(gt=0)]] = Field(
        None, description="encoder counts per revolution of the shaft it sits on; none = exact angle")
    velocity: Literal["exact", "difference"] = Field(
        "exact", description="exact rate, or a backward difference of the (quantised) angle over velocity_window")
    velocity_window: Positive = Field(1e-3, description="difference window, s")
    link_counts_per_rev: Optional[Annotated[int, Field(gt=0)]] = Field(
        None, description="side motor: counts per revolution of the output encoder beside it (the link angle that "
                          "controller.compliance dual reads); none = exact angle")


class PlantSettings(Strict):
    variant: Literal["rigid", "compliant"] = Field("rigid", description="rigid joints, or harmonic-drive compliance")
    solver: Literal["RK44", "RK67"] = Field("RK44", description="Exudyn explicit Runge–Kutta solver")
    step: Positive = Field(1e-4, description="integration step, s; every exchange interval is a multiple of it")
    friction: bool = Field(True, description="joint friction and drive damping (off: a conservative arm)")
    disturbance: bool = Field(True, description="the constant joint disturbance d_k")
    encoder: Encoder = Field(Encoder(), description="what the controllers measure (motor or link side, resolution)")
