"""The JSON Schema of robot files, generated from the pydantic models."""

from __future__ import annotations

from typing import Any

from pkmcli.schema import RobotSpec


def robot_schema() -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of a robot file."""
    schema = RobotSpec.model_json_schema(mode="validation")
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "pkmcli robot file"
    return schema
