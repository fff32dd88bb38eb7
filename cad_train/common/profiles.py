"""Vehicle profiles: what the robot can drive over. Recorded with every dataset and model."""

from __future__ import annotations

from pydantic import Field, model_validator

from cad_train.common.strict import Strict


class VehicleProfile(Strict):
    """A ground vehicle for the CAD semantics (design.md).

    Anything between ``step_height`` above the local ground and ``vehicle_height`` blocks; a step
    up or down larger than ``step_height`` blocks; overhangs above ``vehicle_height`` do not.
    ``sensor_height`` is the LiDAR's height above the ground under the robot.
    """

    name: str
    vehicle_height: float = Field(gt=0.0, description="m; obstacles above this height are passable")
    step_height: float = Field(gt=0.0, description="m; larger steps up or down block")
    sensor_height: float = Field(gt=0.0, description="m; LiDAR origin above the ground")

    @model_validator(mode="after")
    def _step_below_vehicle(self) -> VehicleProfile:
        if self.step_height >= self.vehicle_height:
            raise ValueError("step_height must be below vehicle_height")
        return self

    def with_sensor_height(self, height: float) -> VehicleProfile:
        """The same vehicle with its LiDAR `height` m above the ground (validated, unlike model_copy)."""
        return VehicleProfile(**{**self.model_dump(), "sensor_height": float(height)})

    def with_vehicle_height(self, height: float) -> VehicleProfile:
        """The same vehicle, `height` m tall (validated)."""
        return VehicleProfile(**{**self.model_dump(), "vehicle_height": float(height)})

    def mast_height(self, sensor_height: float) -> float:
        """How tall this vehicle is with its LiDAR on a mast `sensor_height` m up: never lower than
        the LiDAR's housing (MAST_TOP above its origin). A 1 m robot whose LiDAR sits at 2.2 m cannot
        pass under a canopy at 2.25 m, which the profile's own 1 m would call free."""
        return round(max(self.vehicle_height, sensor_height + MAST_TOP), 3)


MAST_TOP = 0.1  # m from a LiDAR's origin to the top of its housing and mount (an OS1's is 0.04 m)


# The paper's UGV carries a VLP-16 at about 0.8 m; the default step sits below a low curb, so that
# curbs block in both directions.
UGV = VehicleProfile(name="ugv", vehicle_height=1.0, step_height=0.08, sensor_height=0.8)
# A KITTI-like car with its HDL-64E at 1.73 m.
CAR = VehicleProfile(name="car", vehicle_height=1.7, step_height=0.08, sensor_height=1.73)
PROFILES = {p.name: p for p in (UGV, CAR)}


def vehicle_profile(name_or_profile: str | VehicleProfile) -> VehicleProfile:
    if isinstance(name_or_profile, VehicleProfile):
        return name_or_profile
    try:
        return PROFILES[name_or_profile]
    except KeyError:
        raise ValueError(f"unknown vehicle profile {name_or_profile!r}; known: {sorted(PROFILES)}") from None
