"""The node's parameters: every one read once, with its default, in this one place (and documented
again in launch/cad_costmap.launch)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator


class NodeParams(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    model_path: str = Field("", description="exported model (.pt); empty: the shipped models/cad_cpu_sim.pt")
    device: Literal["cpu", "cuda"] = "cpu"
    backend: Literal["auto", "torchscript", "onnxruntime", "openvino"] = Field(
        "auto", description="inference backend; auto: the fastest installed one, timed at start"
    )
    threads: int = Field(0, ge=0, le=64, description="inference threads; 0: half the cores, at least 1, at most 4")
    num_history: int = Field(-1, ge=-1, description="history clouds fused; -1: the model's f")
    odom_frame: str = Field("odom", min_length=1, description="fixed frame that places history clouds")
    base_frame: str = Field("base_link", description="frame of cad/grid; empty: the cloud's frame")
    ground_frame: str = Field(
        "base_footprint",
        description="frame on the ground below the robot; tf ground_frame <- cloud frame gives "
        "the LiDAR's height and tilt (the model works in the ground frame)",
    )
    sensor_height: float = Field(
        0.0, ge=0, le=5.0, description="m of the LiDAR above the ground, used when that tf is missing; 0: none"
    )
    ego_box: list[float] = Field(
        default_factory=list,
        description="front, back, left, right (m around the LiDAR's axis): the robot's "
        "own returns below the sensor inside it are cropped; empty: none",
    )
    sensor_frame: str = Field("", description="accept clouds only in this frame; empty: any frame")
    transform_tolerance: float = Field(0.1, ge=0, description="s to wait for tf at a cloud's stamp")
    max_speed: float = Field(20.0, gt=0, description="m/s; odom moving faster between clouds is a jump")
    max_yaw_rate: float = Field(3.0, gt=0, description="rad/s; odom turning faster between clouds is a jump")
    use_inf: bool = Field(True, description="free-to-R directions as +inf (REP 117), else range_max")
    min_confidence: float = Field(0.0, ge=0, le=1, description="below: the direction is published unknown")
    grid_size: float = Field(30.0, gt=0, description="m, side of the rolling cad/grid window")
    grid_resolution: float = Field(0.1, gt=0, description="m per cell of cad/grid")
    publish_grid: bool = True
    publish_border: bool = True
    input_timeout: float = Field(1.0, gt=0, description="s without a cloud before the node says outputs stopped")
    diagnostics_period: float = Field(1.0, gt=0, description="s between /diagnostics summaries")

    @field_validator("ego_box")
    @classmethod
    def _box(cls, box: list[float]) -> list[float]:
        if box and (len(box) != 4 or min(box) < 0):
            raise ValueError(f"ego_box needs 4 metres >= 0 (front, back, left, right) or nothing, got {box}")
        return box

    @classmethod
    def read(cls, get_param: Callable[[str, object], object]) -> NodeParams:
        """From a `rospy.get_param`-like function of (private name, default)."""
        defaults = cls().model_dump()
        values = {name: get_param(f"~{name}", default) for name, default in defaults.items()}
        try:
            return cls(**values)
        except ValidationError as error:  # one line per parameter, without pydantic's URL
            raise ValueError("; ".join(
                f"~{'.'.join(map(str, e['loc']))}: {e['msg']} (got {e.get('input')!r}); "
                "a private parameter set by rosrun stays on the master: rosparam delete it or set it again"
                for e in error.errors()
            )) from None  # fmt: skip
