"""The base of every settings record in cad_train: unknown keys are an error (a typo in a YAML file
must not pass silently), and a record never changes once made."""

from pydantic import BaseModel, ConfigDict


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
