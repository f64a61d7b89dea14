"""The model bases of every YAML model (the robot, the scenario, the plant's settings, sweeps): a
key the model does not declare is an error, numbers are finite, nothing is coerced, nothing
changes after validation; a key is known by its YAML name alone."""
from __future__ import annotations

import re
from typing import Annotated, Union

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
PerJoint = Union[Finite, list[Finite]]  # a scalar for every joint, or one value per joint


def _file_name(value: str) -> str:
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]{0,127}", value) or ".." in value:
        raise ValueError(f"'{value}' is not a plain name (letters, digits, '.', '_', '-'; up to 128): it names "
                         "the run's files, which stay in the folder they are written to")
    return value


FileName = Annotated[str, AfterValidator(_file_name)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


def per_joint(value, n: int) -> np.ndarray:
    """A PerJoint value as n numbers."""
    return np.full(n, float(value)) if not isinstance(value, list) else np.array(value, dtype=float)
