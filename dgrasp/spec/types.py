"""Shared pieces of the spec schema: strict number types, the error type, and the base of every section."""

from __future__ import annotations

import math
import re
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, Strict

Num = Annotated[float, Strict(), Field(allow_inf_nan=False)]
Pos = Annotated[Num, Field(gt=0)]
NonNeg = Annotated[Num, Field(ge=0)]
Int = Annotated[int, Strict()]
Pair = tuple[Num, Num]
Point = tuple[  # a camera's eye or target (m): the table lies within ±5 m of the robot
    Annotated[Num, Field(ge=-100, le=100)],
    Annotated[Num, Field(ge=-100, le=100)],
    Annotated[Num, Field(ge=-100, le=100)],
]


# A number of 16 or more digits in a message (a value echoed, or computed from one, such as 1e300 printed with
# :.3f, or typed in a --set or --grid source), not part of a word or a file name: shown to 6 significant digits,
# so that a refusal stays one short line.
LONG_NUMBER = re.compile(r"(?<![\w./\\-])[-+]?\d{16,}(?:\.\d+)?(?:[eE][-+]?\d+)?(?!\w|\.\w)")


def _short_number(match: re.Match) -> str:
    text = match.group()
    value = float(text)
    if math.isinf(value):  # beyond a float (more than 308 digits)
        whole = re.split(r"[.eE]", text.lstrip("+-"))[0]
        return f"≈{'-' if text.startswith('-') else ''}{whole[0]}e+{len(whole) - 1}"
    return f"{value:.6g}"


class SpecError(ValueError):
    """A spec that cannot be used: `source` is the file (or option), `key` the dotted key at fault."""

    def __init__(self, source: str, key: str, message: str):
        source, message = LONG_NUMBER.sub(_short_number, source), LONG_NUMBER.sub(_short_number, message)
        self.source, self.key, self.message = source, key, message
        super().__init__(f"{source}: {key}: {message}" if key else f"{source}: {message}")


class Section(BaseModel):
    """A spec section: unknown keys are errors, values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)
