"""The real GOLA-HRC station with a fake robot link and a recorded video.

Nothing here touches hardware: the robot is a :class:`FakeTransport`, the webcam a short
lossless (FFV1) video of a synthetic worker drawn as 17 coloured discs, the "keypoint
model" a TorchScript module that finds each disc's colour, and the lifter a small random
:class:`TemporalModel` saved with ``save_checkpoint``. Nothing is downloaded.

:func:`fake_lab_station` is also the factory for the apparatus contract suite.
"""

from __future__ import annotations

import atexit
import functools
import itertools
import shutil
import sys
import tempfile
import warnings
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from torch import nn
from torch.nn import functional as F

from apparatus.gola.board_ik import BoardIK
from apparatus.gola.conditions import GolaConditionSettings
from apparatus.gola.procedure import CAP_PARTS
from apparatus.gola.real import GolaRealError, GolaRealStation, OperatorRequest
from apparatus.gola.real_spec import GolaRealSpec
from apparatus.gola.sawyer_description import LOWER_RAD, UPPER_RAD
from apparatus.gola.transport import FakeTransport, RosbridgeTransport, TransportError
from apparatus.interface import Apparatus, NullRecorder, Subject, TrialSpec
from apparatus.perception.camera import CameraParams
from apparatus.perception.detector_noise_params import DetectorNoiseParams
from apparatus.perception.checkpoint import save_checkpoint
from apparatus.perception.lifter import load_lifter
from apparatus.perception.temporal_model import TemporalModel
from apparatus.perception.synthetic import generate, held_out_params
from apparatus.perception.keypoint_model import KeypointModelParams

FPS = 30.0
WIDTH, HEIGHT = 640, 360
FOCAL_PX = 1145.0 / 3.0  # the default camera's field of view at a third of its resolution
PALETTE_RGB = np.array([c for c in itertools.product((0.0, 0.5, 1.0), repeat=3) if max(c) == 1.0][:17], dtype=np.float32)
SHARPNESS = 50.0
PLACEMENTS = ("fixed", "elbow_height", "worker_selected", "learnt")
SELECTED = (1.2, 10.0)  # where the fake worker hand-guides the board to (P [m], O [deg])
SUBJECT = Subject("R01", 0, "male", 1.78, 80.0, 0.56)


class ColourHeatmaps(nn.Module):
    """Heatmaps (1, 17, H, W): closeness of each pixel to its joint's colour, smoothed over 5 x 5 px."""

    def __init__(self):
        super().__init__()
        palette = torch.from_numpy(PALETTE_RGB)
        self.register_buffer("weight", palette[:, :, None, None])  # (17, 3, 1, 1)
        self.register_buffer("norm", (palette**2).sum(dim=1)[None, :, None, None])

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        # |x - c|^2 = |x|^2 - 2 x.c + |c|^2, as 1 x 1 convolutions (cheaper than broadcasting 17 copies)
        distance = (image**2).sum(dim=1, keepdim=True) - 2.0 * F.conv2d(image, self.weight) + self.norm
        return F.avg_pool2d(torch.exp(-SHARPNESS * distance), 5, stride=1, padding=2)


def write_lab_files(directory: Path) -> tuple[Path, Path, Path, np.ndarray]:
    """Video, TorchScript keypoint model, lifter checkpoint; and the true keypoints (T, 17, 2) [px]."""
    quiet = DetectorNoiseParams(white_sigma_px=0.0, drift_sigma_px=0.0, swap_start_probability=0.0, dropout_start_probability=0.0)
    camera = CameraParams(width_px=WIDTH, height_px=HEIGHT, focal_length_px=FOCAL_PX)
    data = generate(held_out_params(seed=22, sequences=1).model_copy(update={"camera": camera, "noise": quiet, "frames": 16}))
    pixels = np.rint(data.true_keypoints_px[0]).astype(int)
    video = directory / "worker.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"FFV1"), FPS, (WIDTH, HEIGHT))
    for frame_px in pixels:
        image = np.zeros((HEIGHT, WIDTH, 3), dtype=np.uint8)
        for j, (u, v) in enumerate(frame_px):
            cv2.circle(image, (int(u), int(v)), 3, tuple(int(round(255 * c)) for c in PALETTE_RGB[j][::-1]), thickness=-1)
        writer.write(image)
    writer.release()
    model = directory / "colour_heatmaps.pt"
    with torch.no_grad(), warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning)  # TorchScript is deprecated, and still how models ship
        torch.jit.trace(ColourHeatmaps(), (torch.zeros(1, 3, HEIGHT, WIDTH),)).save(str(model))
    torch.manual_seed(0)
    lifter = directory / "lifter.bin"
    save_checkpoint(lifter, TemporalModel(filter_widths=(3, 3), channels=16).eval(), epoch=0, lr=0.0)
    return video, model, lifter, pixels.astype(float)


def lab_spec(video: Path, model: Path, lifter: Path, **overrides) -> GolaRealSpec:
    keypoints = KeypointModelParams(path=model, input_width_px=WIDTH, input_height_px=HEIGHT, mean=(0.0, 0.0, 0.0), std=(1.0, 1.0, 1.0))
    fields = dict(kind="gola_real", camera_source=video, keypoint_model=keypoints, lifter_model=lifter,
                  camera=CameraParams(width_px=WIDTH, height_px=HEIGHT, focal_length_px=FOCAL_PX),
                  frames_per_cycle=5, warmup_frames=1, capture_delay_s=0.0, move_timeout_s=2.0)
    return GolaRealSpec(**(fields | overrides))


@functools.cache
def selected_q() -> tuple[float, ...]:
    """Joint angles of the board at :data:`SELECTED` (the pose the fake worker chooses)."""
    return BoardIK().solve(*SELECTED).q


def hand_guiding_operator(transport: FakeTransport):
    """An operator whose worker moves the arm to :data:`SELECTED` by hand, then says so (None)."""

    def operator(request: OperatorRequest) -> None:
        if request.step == "select_board":
            transport.hand_guide(np.array(selected_q()))
        return None

    return operator


@functools.cache
def _lab_directory() -> tuple[Path, Path, Path]:
    # the contract suite builds this station outside any fixture, so no tmp_path: removed when pytest exits
    directory = Path(tempfile.mkdtemp(prefix="gola_real_"))
    atexit.register(shutil.rmtree, directory, ignore_errors=True)
    video, model, lifter, _ = write_lab_files(directory)
    return video, model, lifter


def fake_lab_station(**overrides) -> tuple[Apparatus, list[tuple[str, GolaConditionSettings]]]:
    """A real station on fakes only (FakeTransport, video file, test models): the contract factory."""
    transport = FakeTransport()
    station = GolaRealStation(lab_spec(*_lab_directory(), **overrides), transport=transport, operator=hand_guiding_operator(transport))
    return station, [(p, GolaConditionSettings(placement=p)) for p in PLACEMENTS]


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    return write_lab_files(tmp_path_factory.mktemp("lab"))


def station_for(lab, transport: FakeTransport | None = None, **overrides) -> tuple[GolaRealStation, FakeTransport]:
    video, model, lifter, _ = lab
    transport = transport or FakeTransport()
    return GolaRealStation(lab_spec(video, model, lifter, **overrides), transport=transport, operator=hand_guiding_operator(transport)), transport


def run_all(station: GolaRealStation, tmp: Path) -> dict[str, dict[str, float]]:
    out = {}
    station.enrol(SUBJECT, np.random.default_rng(1), tmp)
    for i, placement in enumerate(PLACEMENTS):
        settings = GolaConditionSettings(placement=placement)
        prep = station.prepare(SUBJECT, placement, settings, np.random.default_rng(10 + i), tmp)
        trial = station.run_trial(TrialSpec(SUBJECT, placement, settings, 1, i + 1), np.random.default_rng(20 + i), NullRecorder(), tmp)
        out[placement] = {m.name: m.value for m in prep.measures + trial.measures} | {"logs": len(prep.logs)}
    return out


def test_all_four_placements_run_on_the_fake_lab(lab, tmp_path):
    station, transport = station_for(lab)
    assert isinstance(station, Apparatus)
    results = run_all(station, tmp_path)
    station.close()
    assert transport.connected and transport.closed
    # Every command went to the fake arm, inside the joint limits, with the configured timeout.
    assert len(transport.commands) >= 4 + 4 + 1  # a move per prepare and per trial, plus the nominal pose before worker_selected
    for q in transport.commands:
        assert q.shape == (7,) and np.all(q >= LOWER_RAD) and np.all(q <= UPPER_RAD)
    assert set(transport.timeouts) == {2.0}
    for placement, m in results.items():
        assert all(np.isfinite(v) for v in m.values()), placement
        assert {"cap", "board_height_m", "board_pitch_deg"} | {f"cap_{p}" for p in CAP_PARTS} <= m.keys()
        assert not any(name.endswith("_true") for name in m), "ground truth is simulation-only"
        # The fake arm arrives exactly, so the measured board pose is the IK's (within its 1 mm / 0.5 deg tolerance).
        assert m["board_position_error_m"] <= 1e-3 and m["board_orientation_error_deg"] <= 0.5
    assert results["fixed"]["board_height_m"] == pytest.approx(1.055, abs=1e-3)
    assert results["fixed"]["board_pitch_deg"] == pytest.approx(0.0, abs=0.5)
    # Worker-selected: read back from the joint state the fake worker left by hand.
    assert results["worker_selected"]["selected_height_m"] == pytest.approx(SELECTED[0], abs=1e-3)
    assert results["worker_selected"]["selected_pitch_deg"] == pytest.approx(SELECTED[1], abs=0.5)
    assert results["worker_selected"]["selected_board_offset_m"] < 1e-3
    assert results["worker_selected"]["board_height_m"] == pytest.approx(SELECTED[0], abs=1e-3)
    # Elbow height: the board goes to the perceived elbow (clipped into the workspace), pitch 0.
    ws = station.spec.workspace
    assert results["elbow_height"]["board_height_m"] == pytest.approx(ws.clip(results["elbow_height"]["elbow_height_m"], 0.0)[0], abs=1e-3)
    # Learnt: the clip replays the same frames at every pose, so CAP differences are 0 and eq. 9 stops at once.
    assert results["learnt"]["gola_iterations"] == 1.0 and results["learnt"]["gola_converged"] == 1.0
    assert results["learnt"]["gola_cycles"] == 3.0 and results["learnt"]["logs"] == 1
    assert results["learnt"]["board_height_m"] == pytest.approx(1.055, abs=1e-3)
    # Trials measure CAP from the camera; with one replayed clip it is the same everywhere.
    assert len({m["cap"] for m in results.values()}) == 1


def test_capture_runs_the_detector_and_lifter_on_the_file(lab):
    station, _ = station_for(lab)
    clip = station.capture()
    _, _, lifter_path, truth_px = lab
    assert clip.keypoints_px.shape == (5, 17, 2) and clip.joints_world.shape == (5, 17, 3)
    # The colour model finds every disc centre exactly; the warm-up frames are read but not kept.
    np.testing.assert_array_equal(clip.keypoints_px, truth_px[1:6])
    np.testing.assert_allclose(clip.t_s, np.arange(5) / FPS)
    # The kept frames are lifted with the warm-up frames as temporal context.
    expected = load_lifter(lifter_path).lift(truth_px[:6], WIDTH, HEIGHT)[1:]
    np.testing.assert_allclose(clip.joints_relative, expected, atol=1e-6)


def test_operator_may_name_the_pose_itself(lab, tmp_path):
    transport = FakeTransport()
    video, model, lifter, _ = lab
    station = GolaRealStation(lab_spec(video, model, lifter), transport=transport, operator=lambda request: (1.3, -10.0))
    out = station.prepare(SUBJECT, "ws", GolaConditionSettings(placement="worker_selected"), np.random.default_rng(0), tmp_path)
    m = {x.name: x.value for x in out.measures}
    assert m["selected_height_m"] == 1.3 and m["selected_pitch_deg"] == -10.0
    assert m["board_height_m"] == pytest.approx(1.3, abs=1e-3) and m["board_pitch_deg"] == pytest.approx(-10.0, abs=0.5)


def test_fresh_stations_agree_bit_for_bit(lab, tmp_path):
    a, _ = station_for(lab)
    b, _ = station_for(lab)
    settings = GolaConditionSettings(placement="fixed")
    for station in (a, b):
        station.prepare(SUBJECT, "fixed", settings, np.random.default_rng(0), tmp_path)
    trial = TrialSpec(SUBJECT, "fixed", settings, 1, 1)
    assert a.run_trial(trial, np.random.default_rng(1), NullRecorder(), tmp_path) == b.run_trial(trial, np.random.default_rng(2), NullRecorder(), tmp_path)


def test_a_move_that_times_out_is_a_one_line_error(lab, tmp_path):
    station, transport = station_for(lab, transport=FakeTransport(stall_from=0))
    with pytest.raises(GolaRealError) as info:
        station.prepare(SUBJECT, "fixed", GolaConditionSettings(placement="fixed"), np.random.default_rng(0), tmp_path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("the robot did not reach the board pose (P 1.055 m, O 0.0 deg) within move_timeout_s = 2.0 s: right_j")
    assert message.endswith("rad from its command")
    assert len(transport.commands) == 1


def test_rosbridge_without_roslibpy_names_the_package(monkeypatch):
    monkeypatch.setitem(sys.modules, "roslibpy", None)  # makes `import roslibpy` fail even where it is installed
    with pytest.raises(TransportError) as info:
        RosbridgeTransport().connect()
    assert str(info.value) == "the rosbridge transport needs the Python package roslibpy, which is not installed: pip install roslibpy"


def test_frames_of_another_size_than_the_camera_are_an_error(lab):
    station, _ = station_for(lab, camera=CameraParams(width_px=1280, height_px=720, focal_length_px=2 * FOCAL_PX))
    with pytest.raises(GolaRealError, match=r"gives 640x360 px frames but camera.width_px/height_px say 1280x720"):
        station.capture()


def test_a_short_video_is_an_error(lab):
    station, _ = station_for(lab, frames_per_cycle=30)
    with pytest.raises(GolaRealError, match=r"gave 16 frames; a capture needs warmup_frames \+ frames_per_cycle = 31"):
        station.capture()


def test_spec_rejects_a_camera_that_disagrees_with_the_calibration(lab):
    video, model, lifter, _ = lab
    moved = CameraParams(width_px=WIDTH, height_px=HEIGHT, focal_length_px=FOCAL_PX, position_m=(3.0, 0.5, 1.3))
    with pytest.raises(ValueError, match=r"elbow_height.camera_to_robot disagrees with camera.position_m/target_m and the robot placement by 0.500 m"):
        lab_spec(video, model, lifter, camera=moved)
    with pytest.raises(ValueError, match="camera_source device index must be >= 0"):
        lab_spec(video, model, lifter, camera_source=-1)
    assert GolaRealSpec.simulated is False
    assert lab_spec(video, model, lifter, camera_source=0).camera_source == 0


def test_fake_transport_refuses_use_before_connect():
    with pytest.raises(TransportError, match="before connect"):
        FakeTransport().move_board(np.zeros(7), 1.0)
    with pytest.raises(TransportError, match="7 finite angles"):
        t = FakeTransport()
        t.connect()
        t.move_board(np.zeros(6), 1.0)


def test_a_real_trial_records_its_camera_frames_as_compressed_images(tmp_path):
    import time

    from apparatus.interface import Subject, TrialSpec
    from study.recording import McapTrialRecorder, RecordingError, read_images, read_skeletons

    subject = Subject("S01", 0, "female", 1.65, 60.0, None)

    def record(path, **overrides):
        station, conditions = fake_lab_station(**overrides)
        name, settings = conditions[0]  # fixed
        station.enrol(subject, np.random.default_rng(0), tmp_path)
        station.prepare(subject, name, settings, np.random.default_rng(1), tmp_path)
        meta = {"study_id": "lab", "participant_id": "S01", "condition": name, "repetition": "1", "attempt": "1", "seed": "0"}
        with McapTrialRecorder(path, time.time_ns(), meta) as recorder:
            station.run_trial(TrialSpec(subject, name, settings, 1, 1), np.random.default_rng(2), recorder, tmp_path)
        station.close()
        return station

    record(tmp_path / "default.mcap")
    with pytest.raises(RecordingError, match="camera"):  # images of a person: recorded only when the protocol opts in
        read_images(tmp_path / "default.mcap", "camera")
    path = tmp_path / "trial.mcap"
    station = record(path, record_camera_frames=True)
    images = read_images(path, "camera")
    skeletons = read_skeletons(path, "estimated")
    assert len(images) == station.spec.frames_per_cycle == len(skeletons.t)
    assert all(im.data[:3] == b"\xff\xd8\xff" and im.format == "jpeg" for im in images)


@pytest.mark.parametrize("learner", [{"kind": "bayesian", "max_cycles": 4, "initial_cycles": 3, "optimizer_restarts": 0, "candidate_step_m": 0.1,
                                      "candidate_step_deg": 10.0},
                                     {"kind": "bayesian", "acquisition": "knowledge_gradient", "max_cycles": 4, "initial_cycles": 3,
                                      "optimizer_restarts": 0, "candidate_step_m": 0.1, "candidate_step_deg": 10.0, "kg_step_m": 0.1, "kg_step_deg": 10.0},
                                     {"kind": "cmaes", "max_cycles": 3, "population": 3}, {"kind": "grid", "heights": 2, "pitches": 1, "max_cycles": 2}],
                         ids=lambda learner: learner.get("acquisition", learner["kind"]))
def test_every_learner_runs_through_the_real_stations_procedure(lab, tmp_path, learner):
    station, transport = station_for(lab)
    station.enrol(SUBJECT, np.random.default_rng(1), tmp_path)
    settings = GolaConditionSettings(placement="learnt", learner=learner)
    prep = station.prepare(SUBJECT, "learnt", settings, np.random.default_rng(10), tmp_path)
    station.close()
    m = {x.name: x.value for x in prep.measures}
    assert m["gola_cycles"] == learner["max_cycles"] == m["gola_iterations"] == len(prep.logs)
    # every cycle went to the fake arm (and one more move to the learnt pose), inside the joint limits
    assert len(transport.commands) >= learner["max_cycles"] + 1
    for q in transport.commands:
        assert np.all(q >= LOWER_RAD) and np.all(q <= UPPER_RAD)
    ws = station.spec.workspace
    for row in prep.logs:
        assert ws.contains(row.values["height_m"], row.values["pitch_deg"])
        assert row.values["measured_height_m"] == pytest.approx(row.values["height_m"], abs=1e-3)
    # the board pose read back from the arm: inside the workspace within the IK's 1 mm / 0.5 deg
    assert ws.height_min_m - 1e-3 <= m["board_height_m"] <= ws.height_max_m + 1e-3
    assert ws.pitch_min_deg - 0.5 <= m["board_pitch_deg"] <= ws.pitch_max_deg + 0.5
