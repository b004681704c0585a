"""Parameters of the simulated GOLA-HRC station (the protocol's ``apparatus: {kind: gola_sim}``).

Pure parameter models, composed from the parameter models of the station's parts; the
station itself is :class:`apparatus.gola.station.GolaStation`. Importing this module
loads no simulator, network or camera library.
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field, field_validator

from apparatus.ergonomics.cap import CapConfig
from apparatus.gola.board_frame import BoardWorkspace
from apparatus.gola.board_ik_params import BoardIKParams
from apparatus.gola.conditions import GolaConditionSettings
from apparatus.gola.learners.choice import LearnerParams
from apparatus.gola.learners.gola import GolaParams
from apparatus.gola.measures import GOLA_SIM_MEASURES
from apparatus.gola.sawyer_description import SawyerParams
from apparatus.gola.worker_motion import TaskMotionParams
from apparatus.gola.worker_traits import WorkerPopulationParams, WorkerTaskParams
from apparatus.input_files import input_field
from apparatus.interface import ApparatusSpec, ConditionSettings, MeasureInfo
from apparatus.perception.camera import CameraParams, CameraPlacement
from apparatus.perception.detector_noise_params import (
    DetectorNoiseParams,
    published_joint_scales,
)


class GolaSimSpec(ApparatusSpec):
    """Protocol section ``apparatus: {kind: gola_sim, ...}``: the simulated station's parameters."""

    kind: Literal["gola_sim"]
    learner: LearnerParams = GolaParams()
    cap: CapConfig = CapConfig()
    robot: SawyerParams = SawyerParams()
    workspace: BoardWorkspace = BoardWorkspace()
    ik: BoardIKParams = BoardIKParams()
    workers: WorkerPopulationParams = WorkerPopulationParams()
    task: WorkerTaskParams = WorkerTaskParams()
    motion: TaskMotionParams = TaskMotionParams()
    camera: CameraParams = CameraParams()
    camera_placement: CameraPlacement | None = Field(
        None, description="where the camera stands around the worker; replaces camera.position_m and target_m when given")
    detector_noise: DetectorNoiseParams = Field(
        default_factory=lambda: DetectorNoiseParams(joint_sigma_scale=published_joint_scales()),
        description="2D-detector error model; default with a published detector's per-joint accuracy")
    lifter_model: str | None = input_field("torch_checkpoint", description="lifter checkpoint file, relative to the protocol's folder; None = the shipped 27-frame model")
    frames_per_cycle: int = Field(27, ge=1, le=2000, description="camera frames per task cycle [frames]")
    frame_rate_hz: float = Field(30.0, gt=0.0, le=240.0, description="camera frame rate [Hz]")
    learner_input: Literal["estimated", "true"] = Field(
        "estimated", description="CAP the learner sees: from the lifted skeleton (as in the paper) or ground truth (an ablation); "
        "an unquoted YAML true means 'true', false 'estimated'")
    pictures: Literal["first_participant", "all", "none"] = Field("first_participant", description="whose GOLA iterations are rendered")
    picture_size_px: tuple[int, int] = Field((320, 240), description="rendered picture width, height [px]")
    camera_view_px: tuple[int, int] | None = Field(
        None,
        description="width, height [px] of the camera's view rendered into each trial's recording (one frame: the worker holds one posture; "
        "~25 ms a frame on a CPU renderer, a sixth of a trial); None: no image",
    )

    condition_settings: ClassVar[type[ConditionSettings]] = GolaConditionSettings
    measures: ClassVar[tuple[MeasureInfo, ...]] = GOLA_SIM_MEASURES
    shipped_files: ClassVar[dict[str, str]] = {"lifter_model": "apparatus/perception/models/lifter_27f.pt"}
    """Every measure the station returns (:mod:`apparatus.gola.measures`)."""

    @field_validator("learner_input", mode="before")
    @classmethod
    def _yes_no(cls, value: object) -> object:
        # YAML 1.2 reads an unquoted `learner_input: true` as a boolean; it can only mean the true CAP
        if isinstance(value, bool):
            return "true" if value else "estimated"
        return value

    def placed_camera(self) -> CameraParams:
        """The camera the station uses: ``camera`` at ``camera_placement`` if that is given."""
        return self.camera if self.camera_placement is None else self.camera_placement.camera(self.camera)


__all__ = ["GolaSimSpec"]
