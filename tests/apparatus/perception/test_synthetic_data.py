"""Synthetic 2D -> 3D pairs: deterministic, consistent with the camera, task-like."""

from __future__ import annotations

import numpy as np

from apparatus.body.anthropometry import ANKLE_HEIGHT
from apparatus.ergonomics.angles import joint_angles
from apparatus.perception.camera import Camera, CameraParams, project_points
from apparatus.perception.synthetic import SyntheticDataParams, generate, held_out_params


def small(**update) -> SyntheticDataParams:
    return SyntheticDataParams(**{"seed": 3, "sequences": 12, "frames": 20, **update})


def test_same_seed_same_data_bit_for_bit():
    a, b, c = generate(small()), generate(small()), generate(small(seed=4))
    assert np.array_equal(a.keypoints_px, b.keypoints_px) and np.array_equal(a.joints_world, b.joints_world)
    assert not np.array_equal(a.joints_world, c.joints_world)


def test_shapes_and_consistency_with_the_cameras():
    d = generate(small())
    assert d.keypoints_px.shape == (12, 20, 17, 2) and d.joints_camera.shape == (12, 20, 17, 3)
    assert len(d) == 12
    np.testing.assert_allclose(d.targets[..., 0, :], 0.0)
    for s in range(len(d)):
        cam = np.einsum("ij,tkj->tki", d.rotations[s].T, d.joints_world[s] - d.positions[s])
        np.testing.assert_allclose(cam, d.joints_camera[s], atol=1e-12)
        np.testing.assert_allclose(project_points(d.joints_camera[s], d.intrinsics[s]), d.true_keypoints_px[s], atol=1e-9)
    # The detector noise is there, and of a few pixels.
    err = np.linalg.norm(d.keypoints_px - d.true_keypoints_px, axis=-1)
    assert 2.0 < np.median(err) < 15.0


def test_workers_stand_on_the_floor_in_view():
    d = generate(small(sequences=40))
    feet = d.joints_world[..., [3, 6], 2].min(axis=-1)
    # The lower ankle is at ankle height, 0.039 H (Drillis & Contini via Winter).
    np.testing.assert_allclose(feet, np.broadcast_to(ANKLE_HEIGHT * d.heights_m[:, None], feet.shape), atol=1e-9)
    px = d.true_keypoints_px
    inside = (px[..., 0] >= 0) & (px[..., 0] < d.width_px) & (px[..., 1] >= 0) & (px[..., 1] < d.height_px)
    assert inside.mean() > 0.99
    assert (d.joints_camera[..., 2] > 1.0).all()


def test_held_out_set_uses_the_default_camera():
    d = generate(held_out_params(seed=9, sequences=5))
    cam = Camera.from_params(CameraParams())
    for s in range(5):
        np.testing.assert_allclose(d.rotations[s], cam.rotation)
        np.testing.assert_allclose(d.intrinsics[s], cam.intrinsics)


def test_task_postures_bend_more_for_low_boards():
    low = generate(small(sequences=60, task_share=1.0, board_offset_range_m=(-0.45, -0.35), transition_probability=0.0))
    high = generate(small(sequences=60, task_share=1.0, board_offset_range_m=(0.3, 0.4), transition_probability=0.0))
    a_low, a_high = joint_angles(low.joints_world), joint_angles(high.joints_world)
    assert np.nanmean(a_low.trunk_flexion.deg) > np.nanmean(a_high.trunk_flexion.deg) + 15.0
    assert np.nanmean(a_high.right_upper_arm_elevation.deg) > np.nanmean(a_low.right_upper_arm_elevation.deg) + 30.0
