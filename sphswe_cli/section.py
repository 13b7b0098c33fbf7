"""The base of every parameter section: strict, no unknown keys, defaults validated.

Shared by the scenario schema and the presets' parameter tables, so that presets need
nothing from the scenario package (which reads the presets, not the other way round).
"""

from pydantic import BaseModel, ConfigDict


class Section(BaseModel):
    # allow_inf_nan=False: YAML's 1e400 is inf and .nan is NaN; no number of a scenario
    # may be either (the key is named in the error)
    model_config = ConfigDict(
        extra="forbid", strict=True, validate_default=True, allow_inf_nan=False
    )
