"""ictus's plain CSV take: directives, inferred rate, delimiters, rigid bodies, round trip, bad files."""

from __future__ import annotations

import numpy as np
import pytest

from ictus.errors import FormatError
from ictus.io.plain_csv import read_plain_csv, write_plain_csv
from ictus.io.take import Take


def _write(tmp_path, text, name="take.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


BASIC = """# a comment
# rate: 50
# unit: mm
# rigid_body: Hand = H1, H2
time,H1_x,H1_y,H1_z,H2_x,H2_y,H2_z
0.00,1,2,3,4,5,6
0.02,1,2,3,,,
0.04,1,2,3,nan,NaN,nan
"""


def test_directives_rigid_bodies_and_gaps(tmp_path):
    take = read_plain_csv(_write(tmp_path, BASIC))
    assert take.marker_names == ("H1", "H2") and take.rigid_bodies == {"Hand": ("H1", "H2")}
    assert take.sample_rate == 50 and take.unit == "mm" and take.n_frames == 3
    np.testing.assert_allclose(take.positions[0], [[0.001, 0.002, 0.003], [0.004, 0.005, 0.006]])
    assert take.missing()[:, 1].tolist() == [False, True, True]


@pytest.mark.parametrize("delimiter", [";", "\t"])
def test_rate_from_time_column_and_other_delimiters(tmp_path, delimiter):
    text = "time,Wand.x,Wand.y,Wand.z\n" + "".join(f"{i / 120:.6f},{i},0,1\n" for i in range(5))
    take = read_plain_csv(_write(tmp_path, text.replace(",", delimiter)))
    assert take.sample_rate == pytest.approx(120, rel=1e-4) and take.unit == "m"
    assert take.marker_names == ("Wand",)
    np.testing.assert_allclose(take.positions[4, 0], [4, 0, 1])


def test_frame_column_without_time(tmp_path):
    text = "# rate: 10\nframe,a_X,a_Y,a_Z\n7,1,1,1\n8,1,1,1\n"
    take = read_plain_csv(_write(tmp_path, text))
    assert take.first_frame == 7 and take.sample_rate == 10


def test_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    pos = rng.normal(size=(20, 3, 3))
    pos[2:4, 0] = np.nan
    take = Take(
        marker_names=("New 0000", "b", "c"),
        positions=pos,
        sample_rate=100.0,
        rigid_bodies={"Body": ("New 0000", "b")},
        first_frame=4,
    )
    back = read_plain_csv(write_plain_csv(take, tmp_path / "out.csv"))
    assert back.marker_names == take.marker_names and back.rigid_bodies == take.rigid_bodies
    assert back.first_frame == 4 and back.sample_rate == 100.0
    np.testing.assert_allclose(back.positions, pos, rtol=1e-6, atol=1e-9, equal_nan=True)


HEAD = "time,a_x,a_y,a_z\n"
BAD = {
    "no triple": ("time,a_x,a_y\n0,1,2\n", r"line 1: columns a_x, a_y are not a"),
    "mixed triple": ("time,a_x,b_y,a_z\n0,1,2,3\n", r"line 1: columns a_x, b_y, a_z are not"),
    "only comments": ("# rate: 100\n", r"no column row"),
    "no rate": ("a_x,a_y,a_z\n1,2,3\n", r"no '# rate: HZ' line and no time column"),
    "rate not number": ("# rate: fast\n" + HEAD + "0,1,2,3\n", r"'# rate: fast' is not a number"),
    "uneven time": (
        HEAD + "0,1,2,3\n0.01,1,2,3\n0.05,1,2,3\n0.06,1,2,3\n",
        r"line 4: time step 0.04 s differs",
    ),
    "repeated time": (HEAD + "0,1,2,3\n0,1,2,3\n", r"line 3: the time 0 repeats"),
    "rate mismatch": ("# rate: 50\n" + HEAD + "0,1,2,3\n0.01,1,2,3\n", r"line 4: time 0.01 s does not match"),
    "short row": (HEAD + "0,1,2,3\n0.01,1,2\n", r"line 3: 3 values where the header has 4"),
    "text": (HEAD + "0,1,2,x3\n", r"line 2: a_z holds 'x3'"),
    "infinite": (HEAD + "0,1,-inf,3\n", r"line 2: a_y is infinite"),
    "header only": (HEAD, r"no frames follow"),
    "bad unit": ("# unit: feet\n# rate: 10\n" + HEAD + "0,1,2,3\n", r"unknown length unit 'feet'"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files(tmp_path, case):
    text, message = BAD[case]
    path = _write(tmp_path, text)
    with pytest.raises(FormatError, match=message) as info:
        read_plain_csv(path)
    assert str(info.value).startswith(str(path))
