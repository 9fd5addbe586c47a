"""``sections:`` -- beam cross-sections, explicit or by shape.

Local axes of a section: y and z in the cross-section plane; ``I_y`` and
``I_z`` are the second moments about them. For the rectangle shapes,
``width`` is measured along local y and ``height`` along local z.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import Discriminator, Field, Tag, model_validator

from pkmcli.schema.base import Strict
from pkmcli.schema.units import Dim, Quantity

PositiveLength = Annotated[float, Quantity(Dim.LENGTH, gt=0)]
Area = Annotated[float, Quantity(Dim.AREA, gt=0)]
Inertia = Annotated[float, Quantity(Dim.INERTIA, gt=0)]


class ExplicitSection(Strict):
    """Section given by its properties (``shape`` may be omitted)."""

    shape: Literal["explicit"] = "explicit"
    A: Area
    Iy: Inertia
    Iz: Inertia
    J: Inertia


class CircleSection(Strict):
    """Solid circle of diameter ``diameter``."""

    shape: Literal["circle"]
    diameter: PositiveLength


class CircularTubeSection(Strict):
    """Circular tube: outer diameter and wall thickness."""

    shape: Literal["circular_tube"]
    outer_diameter: PositiveLength
    wall: PositiveLength

    @model_validator(mode="after")
    def _wall(self) -> "CircularTubeSection":
        if 2.0 * self.wall >= self.outer_diameter:
            raise ValueError("wall must be less than half the outer diameter")
        return self


class RectangleSection(Strict):
    """Solid rectangle, ``width`` along local y, ``height`` along local z."""

    shape: Literal["rectangle"]
    width: PositiveLength
    height: PositiveLength


class RectangularTubeSection(Strict):
    """Rectangular tube of uniform wall, outer ``width`` (local y) and
    ``height`` (local z). Torsion by the thin-walled (Bredt) formula."""

    shape: Literal["rectangular_tube"]
    width: PositiveLength
    height: PositiveLength
    wall: PositiveLength

    @model_validator(mode="after")
    def _wall(self) -> "RectangularTubeSection":
        if 2.0 * self.wall >= min(self.width, self.height):
            raise ValueError("wall must be less than half the smaller outer dimension")
        return self


def _shape_tag(v: Any) -> str:
    if isinstance(v, dict):
        return v.get("shape", "explicit")
    return getattr(v, "shape", "explicit")


Section = Annotated[
    Union[
        Annotated[ExplicitSection, Tag("explicit")],
        Annotated[CircleSection, Tag("circle")],
        Annotated[CircularTubeSection, Tag("circular_tube")],
        Annotated[RectangleSection, Tag("rectangle")],
        Annotated[RectangularTubeSection, Tag("rectangular_tube")],
    ],
    Discriminator(_shape_tag),
    Field(description="A cross-section: explicit A, Iy, Iz, J, or a shape"),
]
