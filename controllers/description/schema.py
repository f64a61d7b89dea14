"""The model bases of every YAML model (the robot, the scenario, the plant's settings, sweeps): a
key the model does not declare is an error, numbers are finite, nothing is coerced, nothing
changes after validation; a key is known by its YAML name alone."""
from __future__ import annotations

from typing import Annotated, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
PerJoint = Union[Finite, list[Finite]]  # a scalar for every joint, or one value per joint


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


def per_joint(value, n: int) -> np.ndarray:
    """A PerJoint value as n numbers."""
    return np.full(n, float(value)) if not isinstance(value, list) else np.array(value, dtype=float)
