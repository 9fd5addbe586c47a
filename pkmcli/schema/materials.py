"""``materials:`` -- isotropic linear-elastic materials."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from pkmcli.schema.base import Number, Strict
from pkmcli.schema.units import Dim, Quantity, number_schema

Modulus = Annotated[float, Quantity(Dim.MODULUS, gt=0)]


class Material(Strict):
    """Young's modulus ``E`` and either the shear modulus ``G`` or
    Poisson's ratio ``nu`` (then G = E / (2 (1 + nu)))."""

    E: Modulus
    G: Modulus | None = None
    nu: Annotated[Number, Field(gt=-1.0, lt=0.5), number_schema("Poisson's ratio", {"gt": -1.0, "lt": 0.5})] | None = None

    @model_validator(mode="after")
    def _one_of_g_nu(self) -> "Material":
        if (self.G is None) == (self.nu is None):
            raise ValueError("give exactly one of G and nu")
        return self

    @property
    def shear_modulus(self) -> float:
        """G in Pa."""
        if self.G is not None:
            return self.G
        assert self.nu is not None  # exactly one of G and nu (validated)
        return self.E / (2.0 * (1.0 + self.nu))
