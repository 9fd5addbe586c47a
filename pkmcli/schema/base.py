"""The strict, frozen base model and the shared field types."""

from __future__ import annotations

from typing import Annotated, TypeVar

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, StringConstraints
from pydantic import Strict as StrictFlag

from pkmcli.schema.units import Dim, Quantity, expression, number_schema


class Strict(BaseModel):
    """Base of every file-format model: unknown keys are errors, values are
    never coerced from strings, NaN and infinity are refused, and validated
    objects are immutable."""

    model_config = ConfigDict(
        extra="forbid",
        frozen=True,
        strict=True,
        allow_inf_nan=False,
        populate_by_name=False,
    )


Name = Annotated[
    str,
    StrictFlag(),
    StringConstraints(pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$", max_length=100),
]
"""A name of a material, section, body, point, joint, template or instance."""

PointRef = Annotated[
    str,
    StrictFlag(),
    StringConstraints(
        pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*(\.[A-Za-z_][A-Za-z0-9_\-]*)+$", max_length=400
    ),
    Field(description="A body point, written BODY.POINT"),
]


def _nonzero(v: tuple[float, float, float]) -> tuple[float, float, float]:
    if sum(c * c for c in v) == 0.0:
        raise ValueError("direction must not be the zero vector")
    return v


Number = Annotated[float, StrictFlag(), BeforeValidator(expression), number_schema(None)]


_T = TypeVar("_T")
#: A 3-vector, and two items, written as YAML lists: as a field's type,
#: annotated with ``Field(strict=False, description=...)`` (lists are
#: accepted for tuples).
Vector = tuple[_T, _T, _T]
Pair = tuple[_T, _T]

Direction = Annotated[
    Vector[Number],
    Field(strict=False, description="A direction (any non-zero length)"),
    AfterValidator(_nonzero),
]

Length = Annotated[float, Quantity(Dim.LENGTH)]
Position = Annotated[Vector[Length], Field(strict=False, description="Coordinates (file length unit)")]
Force = Annotated[float, Quantity(Dim.FORCE)]
Moment = Annotated[float, Quantity(Dim.MOMENT)]
Angle = Annotated[float, Quantity(Dim.ANGLE)]
