"""Shared pieces of the spec schema: strict number types, the error type, and the base of every section."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, Strict

Num = Annotated[float, Strict(), Field(allow_inf_nan=False)]
Pos = Annotated[Num, Field(gt=0)]
NonNeg = Annotated[Num, Field(ge=0)]
Int = Annotated[int, Strict()]
Pair = tuple[Num, Num]


class SpecError(ValueError):
    """A spec that cannot be used: `source` is the file (or option), `key` the dotted key at fault."""

    def __init__(self, source: str, key: str, message: str):
        self.source, self.key, self.message = source, key, message
        super().__init__(f"{source}: {key}: {message}" if key else f"{source}: {message}")


class Section(BaseModel):
    """A spec section: unknown keys are errors, values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)
