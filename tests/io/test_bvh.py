"""BVH reader: hierarchy, forward kinematics against scipy's rotations, the two real files, bad files."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ictus.errors import FormatError
from ictus.io.bvh import joint_positions, parse_bvh, read_bvh, write_bvh
from ictus.io.readers import detect_format, read_take

SMALL = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 {order}
    JOINT Arm
    {
      OFFSET 20 0 0
      CHANNELS 3 Xrotation Yrotation Zrotation
      End Site
      {
        OFFSET 0 -30 0
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.01
{rows}
"""
ROWS = ["1 2 3 10 20 30 40 50 60 -15 25 35", "0 100 0 0 0 0 0 0 0 0 0 0"]


def _small(tmp_path, order="Yrotation Xrotation Zrotation", rows=ROWS, name="small.bvh"):
    path = tmp_path / name
    path.write_text(SMALL.replace("{order}", order).replace("{rows}", "\n".join(rows)))
    return path


def test_forward_kinematics_matches_scipy_intrinsic_rotations(tmp_path):
    bvh = parse_bvh(_small(tmp_path))
    pos = joint_positions(bvh)
    row = np.array(ROWS[0].split(), dtype=float)
    r_root = Rotation.from_euler("ZXY", row[3:6], degrees=True)  # upper case = intrinsic, in listed order
    r_chest = r_root * Rotation.from_euler("YXZ", row[6:9], degrees=True)
    r_arm = r_chest * Rotation.from_euler("XYZ", row[9:12], degrees=True)
    hips = row[:3]
    chest = hips + r_root.apply([0, 10, 0])
    arm = chest + r_chest.apply([20, 0, 0])
    end = arm + r_arm.apply([0, -30, 0])
    np.testing.assert_allclose(pos[0], [hips, chest, arm, end], atol=1e-9)
    np.testing.assert_allclose(pos[1], [[0, 100, 0], [0, 110, 0], [20, 110, 0], [20, 80, 0]], atol=1e-9)


def test_each_joint_uses_its_own_rotation_order(tmp_path):
    a = joint_positions(parse_bvh(_small(tmp_path, "Yrotation Xrotation Zrotation", name="a.bvh")))
    b = joint_positions(parse_bvh(_small(tmp_path, "Zrotation Xrotation Yrotation", name="b.bvh")))
    assert np.abs(a[0, 2:] - b[0, 2:]).max() > 1.0  # same numbers, another order: another pose
    np.testing.assert_allclose(a[:, :2], b[:, :2])  # the joints above the reordered one do not move


@pytest.mark.parametrize(
    ("name", "hand", "n_frames"),
    [("test_mocapbank.bvh", "RightWrist", 455), ("test_freebvh.bvh", "RightHand", 69)],
)
def test_real_files(shared_data, name, hand, n_frames):
    path = shared_data / "mocap_bvh" / name
    assert detect_format(path) == "bvh"
    take = read_take(path)
    assert take.n_frames == n_frames and take.sample_rate == pytest.approx(30.0, rel=1e-4)
    assert hand in take.marker_names and take.unit == "cm" and "unit_guess" in take.metadata
    assert np.isfinite(take.positions).all()
    # forward kinematics keeps every bone's length in every frame
    bvh = parse_bvh(path)
    parents = np.array([j.parent for j in bvh.joints])
    child = np.flatnonzero(parents >= 0)
    bones = np.linalg.norm(take.positions[:, child] - take.positions[:, parents[child]], axis=-1)
    np.testing.assert_allclose(bones, np.broadcast_to(bones[0], bones.shape), atol=1e-9)
    # a standing body: the head is 1.2–2 m above the lowest joint, along +y (BVH's convention)
    height = take.positions[:, :, 1].max(axis=1) - take.positions[:, :, 1].min(axis=1)
    assert 1.2 < np.median(height) < 2.0


def test_unit_flag_and_namespace(shared_data):
    path = shared_data / "mocap_bvh" / "test_freebvh.bvh"
    cm = read_bvh(path)
    m = read_bvh(path, unit="inch")
    np.testing.assert_allclose(m.positions, cm.positions * 2.54)
    assert cm.metadata["joint_namespace"] == "mixamorig" and cm.marker_names[0] == "Hips"


def test_write_parse_round_trip(tmp_path, shared_data):
    bvh = parse_bvh(shared_data / "mocap_bvh" / "test_mocapbank.bvh")
    back = parse_bvh(write_bvh(bvh, tmp_path / "copy.bvh"))
    assert [j.name for j in back.joints] == [j.name for j in bvh.joints]
    assert [j.channels for j in back.joints] == [j.channels for j in bvh.joints]
    np.testing.assert_allclose(joint_positions(back), joint_positions(bvh), atol=1e-5)


@pytest.mark.parametrize(
    ("order", "rows", "message"),
    [
        ("Yrotation Yrotation Zrotation", ROWS, r"line 9: joint 'Chest' repeats a channel"),
        ("Yrotation Wrotation Zrotation", ROWS, r"line 9: joint 'Chest' has channel 'Wrotation'"),
        ("Yrotation Xrotation Zrotation", ROWS[:1], r"Frames: 2 but only 1 frame lines follow; .* truncated"),
        (
            "Yrotation Xrotation Zrotation",
            [ROWS[0], ROWS[1][:9]],
            r"line 25: 4 values where the skeleton has 12",
        ),
        ("Yrotation Xrotation Zrotation", [ROWS[0], ROWS[1].replace("100", "abc")], r"line 25: value 'abc'"),
        (
            "Yrotation Xrotation Zrotation",
            [ROWS[0], ROWS[1].replace("100", "nan")],
            r"line 25: .* not finite",
        ),
    ],
)
def test_bad_files(tmp_path, order, rows, message):
    with pytest.raises(FormatError, match=message):
        read_take(_small(tmp_path, order, rows))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n", "HIERARCHY ends early|no MOTION"),
        (SMALL.split("MOTION")[0], "no MOTION section"),
        (SMALL.replace("Frame Time: 0.01", "Frame Time: 0").replace("{rows}", "\n".join(ROWS)), "Frame Time"),
        (
            SMALL.replace("OFFSET 20 0 0", "OFFSET 20 x 0").replace("{rows}", "\n".join(ROWS)),
            "line 12: the OFFSET",
        ),
    ],
)
def test_bad_hierarchies(tmp_path, text, message):
    path = tmp_path / "bad.bvh"
    path.write_text(text.replace("{order}", "Yrotation Xrotation Zrotation"))
    with pytest.raises(FormatError, match=message):
        read_take(path)
