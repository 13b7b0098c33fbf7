"""The base of every parameter section: strict, no unknown keys, defaults validated.

Shared by the scenario schema and the presets' parameter tables, so that presets need
nothing from the scenario package (which reads the presets, not the other way round).
"""

from pydantic import BaseModel, ConfigDict


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, validate_default=True)
