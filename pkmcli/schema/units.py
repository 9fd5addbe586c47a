"""Units of a robot file and their conversion to SI at load time.

A quantity field is annotated with its dimension (powers of length, force
and angle); its value is multiplied by the file's unit factors while the
model is validated. The file's units reach the validators as pydantic
validation context ``{"units": Units}``.
"""

from __future__ import annotations

import enum
import math
import sys
from collections.abc import Iterator
from typing import Any

from annotated_types import Ge, GroupedMetadata, Gt, Le, Lt
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
    ValidationInfo,
    WithJsonSchema,
)

from pkmcli.schema.expressions import evaluate


class LengthUnit(str, enum.Enum):
    m = "m"
    cm = "cm"
    mm = "mm"
    inch = "in"


class ForceUnit(str, enum.Enum):
    N = "N"
    kN = "kN"
    lbf = "lbf"
    kip = "kip"


class AngleUnit(str, enum.Enum):
    rad = "rad"
    deg = "deg"


_LENGTH = {LengthUnit.m: 1.0, LengthUnit.cm: 1e-2, LengthUnit.mm: 1e-3, LengthUnit.inch: 0.0254}
_POUND_FORCE = 4.4482216152605  # N, exact by definition (0.45359237 kg × 9.80665 m/s²)
_FORCE = {ForceUnit.N: 1.0, ForceUnit.kN: 1e3, ForceUnit.lbf: _POUND_FORCE, ForceUnit.kip: 1e3 * _POUND_FORCE}
_ANGLE = {AngleUnit.rad: 1.0, AngleUnit.deg: math.pi / 180.0}


class Units(BaseModel):
    """``units:`` block of a file; SI when absent."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    length: LengthUnit = LengthUnit.m
    force: ForceUnit = ForceUnit.N
    angle: AngleUnit = AngleUnit.rad

    def factor(self, dim: "Dim") -> float:
        """Multiplier taking a value of dimension ``dim`` in these units to SI."""
        l, f, a = dim.value
        return _LENGTH[self.length] ** l * _FORCE[self.force] ** f * _ANGLE[self.angle] ** a


class Dim(enum.Enum):
    """Dimensions as exponents of (length, force, angle)."""

    NONE = (0, 0, 0)
    LENGTH = (1, 0, 0)
    AREA = (2, 0, 0)
    INERTIA = (4, 0, 0)
    MODULUS = (-2, 1, 0)
    FORCE = (0, 1, 0)
    MOMENT = (1, 1, 0)
    ANGLE = (0, 0, 1)
    TRANSLATIONAL_STIFFNESS = (-1, 1, 0)
    ROTATIONAL_STIFFNESS = (1, 1, -1)


_DESCRIPTION = {
    Dim.LENGTH: "length (file length unit, default m)",
    Dim.AREA: "area (length unit squared, default m^2)",
    Dim.INERTIA: "second moment of area (length unit^4, default m^4)",
    Dim.MODULUS: "modulus (force unit per length unit squared, default Pa)",
    Dim.FORCE: "force (file force unit, default N)",
    Dim.MOMENT: "moment (force unit times length unit, default N·m)",
    Dim.ANGLE: "angle (file angle unit, default rad)",
}


def units_of(info: ValidationInfo) -> Units:
    """The units in the validation context, SI when there are none."""
    ctx: Any = info.context
    if isinstance(ctx, dict) and isinstance(ctx.get("units"), Units):
        return ctx["units"]
    return Units()


def parameters_of(info: ValidationInfo) -> dict[str, float]:
    """The evaluated ``parameters`` in the validation context."""
    ctx: Any = info.context
    return ctx.get("parameters", {}) if isinstance(ctx, dict) else {}


def expression(value: Any, info: ValidationInfo) -> Any:
    """A string in a number field is an expression over the parameters;
    an integer beyond the range of doubles is refused (not an overflow)."""
    if isinstance(value, str):
        return evaluate(value, parameters_of(info))
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > sys.float_info.max:
        raise ValueError("number too large (beyond 1.8e308)")
    return value


def to_si(value: float, dim: Dim, info: ValidationInfo) -> float:
    si = value * units_of(info).factor(dim)
    if not math.isfinite(si):
        raise ValueError(f"{value!r} is beyond the range of numbers in SI units")
    return si


class Quantity(GroupedMetadata):
    """The metadata of a float field of dimension ``dim``, converted to SI
    when validated: ``Annotated[float, Quantity(Dim.LENGTH, gt=0)]``.

    ``constraints`` (``gt``, ``ge``, ``lt``, ``le``) apply to the value as
    written. Pydantic expands the group into its items, in this order:
    strict, the expression, the bounds, the conversion, the JSON Schema.
    """

    def __init__(self, dim: Dim, **constraints: Any):
        if not set(constraints) <= set(_BOUNDS):
            raise TypeError(f"unknown bounds {sorted(set(constraints) - set(_BOUNDS))}")
        self.dim = dim
        self.constraints = constraints

    def __iter__(self) -> Iterator[object]:
        dim = self.dim
        yield Strict()
        yield BeforeValidator(expression)
        yield Field(**self.constraints)
        yield AfterValidator(lambda v, info: to_si(v, dim, info))
        yield number_schema(_DESCRIPTION.get(dim), self.constraints)


#: The bounds a quantity may have, as annotated-types metadata.
_BOUNDS: dict[str, Any] = {"gt": Gt, "ge": Ge, "lt": Lt, "le": Le}


_JSON_BOUNDS = {"gt": "exclusiveMinimum", "ge": "minimum", "lt": "exclusiveMaximum", "le": "maximum"}


def number_schema(description: str | None, constraints: dict[str, Any] | None = None) -> WithJsonSchema:
    """JSON Schema of a number field that also takes an expression string."""
    number: dict[str, Any] = {"type": "number"}
    number.update({_JSON_BOUNDS[k]: v for k, v in (constraints or {}).items() if k in _JSON_BOUNDS})
    schema: dict[str, Any] = {
        "anyOf": [number, {"type": "string", "description": "an expression over the parameters"}]
    }
    if description:
        schema["description"] = description
    return WithJsonSchema(schema)
