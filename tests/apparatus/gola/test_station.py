"""The simulated GOLA-HRC station: conditions, measures, determinism, and a short study."""

from pathlib import Path

import numpy as np
import pytest

from apparatus.gola.conditions import GolaConditionSettings
from apparatus.gola.procedure import CAP_PARTS
from apparatus.gola.station import GolaStation
from apparatus.gola.station_spec import GolaSimSpec
from apparatus.interface import NullRecorder, Subject, TrialSpec
from apparatus.perception.lifter import Lifter
from apparatus.perception.temporal_model import TemporalModel

PLACEMENTS = ("fixed", "elbow_height", "worker_selected", "learnt")


def _lifter() -> Lifter:
    import torch

    torch.manual_seed(0)
    model = TemporalModel(filter_widths=(3, 3, 3), channels=32)
    model.eval()
    return Lifter(model)


def _station(**kw) -> GolaStation:
    spec = GolaSimSpec(kind="gola_sim", pictures="none", frames_per_cycle=9, **kw)
    return GolaStation(spec, lifter=_lifter())


def _run_all(station: GolaStation, subject: Subject, tmp: Path) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    station.enrol(subject, np.random.default_rng(1), tmp)
    for i, placement in enumerate(PLACEMENTS):
        settings = GolaConditionSettings(placement=placement)
        prep = station.prepare(subject, placement, settings, np.random.default_rng(10 + i), tmp)
        trial = station.run_trial(TrialSpec(subject, placement, settings, 1, i + 1), np.random.default_rng(20 + i), NullRecorder(), tmp)
        out[placement] = {m.name: m.value for m in prep.measures + trial.measures}
    return out


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    station = _station(learner_input="true")
    subject = Subject("P01", 0, "male", 1.85, 85.0, None)
    result = _run_all(station, subject, tmp_path_factory.mktemp("gola"))
    station.close()
    return result


def test_every_placement_gives_finite_measures_within_the_workspace(measured):
    ws = GolaSimSpec(kind="gola_sim").workspace
    for placement, values in measured.items():
        for part in CAP_PARTS:
            assert np.isfinite(values[f"cap_{part}_true"]), (placement, part)
            assert np.isfinite(values[f"cap_{part}"]), (placement, part)
        assert ws.height_min_m - 1e-6 <= values["board_height_m"] <= ws.height_max_m + 1e-6
        assert ws.pitch_min_deg - 1e-6 <= values["board_pitch_deg"] <= ws.pitch_max_deg + 1e-6
        assert 0.0 <= values["experience_discomfort"] <= 1.0
        assert values["posture_feasible"] == 1.0
    # the CAP total is the (equally weighted, linear) sum of its parts
    for values in measured.values():
        assert values["cap_true"] == pytest.approx(sum(values[f"cap_{p}_true"] for p in CAP_PARTS), abs=1e-9)


def test_fixed_is_the_papers_pose_and_learnt_logs_iterations(measured):
    assert measured["fixed"]["board_height_m"] == pytest.approx(1.055, abs=1e-3)
    assert measured["fixed"]["board_pitch_deg"] == pytest.approx(0.0, abs=0.5)
    assert measured["learnt"]["gola_iterations"] >= 1
    assert measured["learnt"]["gola_cycles"] == 3 * measured["learnt"]["gola_iterations"]


def test_worker_selected_beats_fixed_on_the_workers_own_discomfort(measured):
    assert measured["worker_selected"]["worker_discomfort"] < measured["fixed"]["worker_discomfort"]


def test_same_seed_same_outcomes_bit_for_bit(measured, tmp_path):
    station = _station(learner_input="true")
    again = _run_all(station, Subject("P01", 0, "male", 1.85, 85.0, None), tmp_path)
    station.close()
    assert again == measured


def test_outcome_does_not_depend_on_what_ran_before(tmp_path):
    """A resumed study prepares only unfinished conditions: each call must stand alone."""
    subject = Subject("P02", 1, "female", 1.62, 60.0, None)
    settings = GolaConditionSettings(placement="fixed")

    def fixed_trial(warm_up: bool) -> list:
        st = _station()
        st.enrol(subject, np.random.default_rng(3), tmp_path)
        if warm_up:
            st.prepare(subject, "learnt", GolaConditionSettings(placement="learnt"), np.random.default_rng(4), tmp_path)
        st.prepare(subject, "Fixed", settings, np.random.default_rng(5), tmp_path)
        out = st.run_trial(TrialSpec(subject, "Fixed", settings, 1, 1), np.random.default_rng(6), NullRecorder(), tmp_path)
        st.close()
        return [(m.name, m.value) for m in out.measures]

    assert fixed_trial(False) == fixed_trial(True)


class DescribingRecorder(NullRecorder):
    """Keeps the scene description a trial gives a :class:`~apparatus.described_recording.DescribedRecorder`."""

    def __init__(self) -> None:
        self.calls: dict[str, list[tuple]] = {}

    def _keep(self, name, *args):
        self.calls.setdefault(name, []).append(args)

    def transform(self, parent, child, t, translation, quaternion_wxyz):
        self._keep("transform", parent, child, t, np.array(translation), np.array(quaternion_wxyz))

    def image(self, name, t, jpeg_bytes, frame_id):
        self._keep("image", name, t, jpeg_bytes, frame_id)

    def robot_model(self, name, t, model):
        self._keep("robot_model", name, t, model)

    def robot_qpos_chunk(self, name, t, qpos):
        self._keep("robot_qpos_chunk", name, np.array(t), np.array(qpos))

    def scalar_units(self, units):
        self._keep("scalar_units", dict(units))

    def camera_calibration(self, name, t, intrinsics, width_px, height_px, frame_id):
        self._keep("camera_calibration", name, t, np.array(intrinsics), width_px, height_px, frame_id)


def test_a_described_recording_holds_the_sawyer_its_pose_and_the_cameras_view(tmp_path):
    import cv2

    from apparatus.described_recording import DescribedRecorder

    subject = Subject("P03", 2, "female", 1.70, 64.0, None)
    settings = GolaConditionSettings(placement="fixed")
    station = _station(camera_view_px=(320, 180))
    try:
        station.enrol(subject, np.random.default_rng(3), tmp_path)
        station.prepare(subject, "Fixed", settings, np.random.default_rng(5), tmp_path)
        trial = TrialSpec(subject, "Fixed", settings, 1, 1)
        plain = station.run_trial(trial, np.random.default_rng(6), NullRecorder(), tmp_path)
        recorder = DescribingRecorder()
        assert isinstance(recorder, DescribedRecorder)
        described = station.run_trial(trial, np.random.default_rng(6), recorder, tmp_path)
        model = station.ik.robot.model
    finally:
        station.close()
    assert described.measures == plain.measures  # describing the scene draws nothing from the trial's generator
    ((name, t, drawn),) = recorder.calls["robot_model"]
    assert (name, t, drawn) == ("sawyer", 0.0, model)
    ((name, t, qpos),) = recorder.calls["robot_qpos_chunk"]
    assert name == "sawyer" and t.tolist() == [0.0] and qpos.shape == (1, model.nq) and np.isfinite(qpos).all()
    ((units,),) = recorder.calls["scalar_units"]
    assert units["cap"] == "1" and all(u == "1" for u in units.values())
    ((camera, t, jpeg, frame),) = recorder.calls["image"]
    assert (camera, t, frame) == ("camera", 0.0, "camera")
    assert cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR).shape == (180, 320, 3)
    ((camera, _, intrinsics, width, height, frame),) = recorder.calls["camera_calibration"]
    assert (camera, width, height, frame) == ("camera", 320, 180, "camera") and intrinsics[0, 2] == 160.0
    assert ("world", "camera") in {(c[0], c[1]) for c in recorder.calls["transform"]}


def test_no_camera_view_by_default(tmp_path):
    subject = Subject("P03", 2, "female", 1.70, 64.0, None)
    settings = GolaConditionSettings(placement="fixed")
    station = _station()
    try:
        station.enrol(subject, np.random.default_rng(3), tmp_path)
        station.prepare(subject, "Fixed", settings, np.random.default_rng(5), tmp_path)
        recorder = DescribingRecorder()
        station.run_trial(TrialSpec(subject, "Fixed", settings, 1, 1), np.random.default_rng(6), recorder, tmp_path)
    finally:
        station.close()
    assert "image" not in recorder.calls and "camera_calibration" not in recorder.calls and len(recorder.calls["robot_model"]) == 1


def test_a_task_cycle_is_a_clip_of_the_worker_doing_the_task(tmp_path):
    station = _station()
    subject = Subject("P03", 2, "male", 1.75, 75.0, None)
    station.enrol(subject, np.random.default_rng(1), tmp_path)
    cycle = station.task_cycle(subject, 1.1, 20.0, np.random.default_rng(2))
    true, estimated = cycle.skeletons["true"], cycle.skeletons["estimated"]
    assert true.shape == estimated.shape == (9, 17, 3) and len(cycle.t_s) == 9
    # every frame differs from the last: the lifter's window is motion, not a repeated posture
    assert (np.abs(np.diff(true, axis=0)).max(axis=(1, 2)) > 1e-5).all()
    # CAP of the clip's middle frame, where the lifter's window is centred
    from apparatus.ergonomics.cap import cap_score

    assert cycle.references["true"].total == pytest.approx(float(cap_score(true[4], station.spec.cap).total))
    station.close()


def test_camera_placement_replaces_the_cameras_position():
    from apparatus.perception.camera import CameraPlacement

    spec = GolaSimSpec(kind="gola_sim", camera_placement=CameraPlacement(distance_m=3.0, azimuth_deg=45.0, elevation_deg=0.0))
    position = np.asarray(spec.placed_camera().position_m)
    np.testing.assert_allclose(position[:2] - np.asarray(spec.camera_placement.target_m[:2]), 3.0 * np.array([np.cos(np.pi / 4), np.sin(np.pi / 4)]))
    assert GolaSimSpec(kind="gola_sim").placed_camera() == GolaSimSpec(kind="gola_sim").camera


def test_a_task_cycle_does_not_depend_on_the_callers_blas_threads(tmp_path):
    # The same seed gave other logs in a process whose BLAS ran on one thread (a test run after
    # Dask's workers) than in `hrcstudy run` with one thread per core: the station pins one.
    from threadpoolctl import threadpool_limits

    station = _station()
    subject = Subject("P03", 2, "male", 1.75, 75.0, None)
    station.enrol(subject, np.random.default_rng(1), tmp_path)
    cycles = []
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            cycle = station.task_cycle(subject, 1.1, 20.0, np.random.default_rng(2))
        cycles.append((cycle.skeletons["estimated"].tobytes(), cycle.learner_cap))
    station.close()
    assert cycles[0] == cycles[1]


def test_an_unquoted_yaml_true_for_learner_input_means_the_true_cap():
    """YAML 1.2 reads ``learner_input: true`` as a boolean; it must not fail as "should be 'estimated' or 'true'"."""
    from study.loading import load_protocol_text

    root = Path(__file__).resolve().parents[3]
    text = (root / "protocols" / "gola_hrc.yaml").read_text().replace("  kind: gola_sim\n", "  kind: gola_sim\n  learner_input: true\n", 1)
    assert "learner_input: true" in text
    assert load_protocol_text(text, root / "protocols" / "gola_hrc.yaml").protocol.apparatus.learner_input == "true"
    assert GolaSimSpec(kind="gola_sim", learner_input=False).learner_input == "estimated"
    with pytest.raises(ValueError, match="'estimated' or 'true'"):
        GolaSimSpec(kind="gola_sim", learner_input="yes")
