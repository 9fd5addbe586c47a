"""``bodies:`` -- ground, rigid and flexible bodies with named points.

Point coordinates are in world axes of the file's configuration (inside a
template: in the template's own frame).
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Field

from pkmcli.limits import MAX_ELEMENTS_PER_BEAM
from pkmcli.schema.base import Direction, Name, Pair, Position, Strict


class BeamSpec(Strict):
    """A straight beam between two points of a flexible body."""

    between: Annotated[Pair[Name], Field(strict=False, description="The two end points")]
    section: Name
    material: Name
    z_axis: Direction | None = Field(
        default=None,
        description="Direction of the section's local z axis (projected normal "
        "to the beam); required when Iy differs from Iz",
    )
    elements: Annotated[int, Field(ge=1, le=MAX_ELEMENTS_PER_BEAM)] = Field(
        default=1, description="Number of equal elements the beam is split into"
    )


Points = Annotated[dict[Name, Position], Field(description="Named points")]


class GroundBody(Strict):
    """The fixed frame: its points do not move."""

    type: Literal["ground"]
    points: Points = {}


class RigidBody(Strict):
    """A body that does not deform (the paper's eq. 9–12)."""

    type: Literal["rigid"]
    points: Points


class FlexibleBody(Strict):
    """A body made of Euler–Bernoulli beams between its points."""

    type: Literal["flexible"]
    points: Points
    beams: Annotated[list[BeamSpec], Field(min_length=1)]


Body = Annotated[
    Union[GroundBody, RigidBody, FlexibleBody], Field(discriminator="type")
]
