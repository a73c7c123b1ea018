"""`ictus live --robot NAME`: the joint targets of the arm stream with the hand (OSC) and land in a ROS 2 bag."""

from __future__ import annotations

import socket
import threading

import numpy as np
import pytest
import soundfile as sf
from test_conduct_cli import _gesture

from click_audio import SR, clicks
from ictus.cli.main import main


@pytest.fixture(scope="module")
def song(tmp_path_factory):
    folder = tmp_path_factory.mktemp("live_robot")
    y, _ = clicks(100.0, 5.0)
    sf.write(folder / "song.wav", y, SR)
    return {"song": folder / "song.wav", "gesture": _gesture(folder / "g.json")}


@pytest.mark.slow
def test_live_robot_streams_joints_over_osc_and_writes_the_bag(song, tmp_path, capsys):
    from pythonosc.osc_packet import OscPacket

    from ictus.robot.rosbag import JOINT_TOPIC, read_bag

    server = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    server.bind(("127.0.0.1", 0))
    server.settimeout(0.2)
    port = server.getsockname()[1]
    datagrams, done = [], threading.Event()

    def drain():  # a replay sends faster than a socket buffer holds: read while it runs
        while not done.is_set():
            try:
                datagrams.append(server.recv(65536))
            except TimeoutError:
                continue

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    out = tmp_path / "run"
    argv = ["live", song["song"], "-g", song["gesture"], "--replay", "--robot", "panda", "--osc", f"127.0.0.1:{port}",
            "--out", out]  # fmt: skip
    try:
        assert main([str(a) for a in argv]) == 0
    finally:
        done.set()
        reader.join()
        server.setblocking(False)
        while True:  # what arrived after the reader's last look
            try:
                datagrams.append(server.recv(65536))
            except BlockingIOError:
                break
        server.close()
    joints = [
        m.message.params
        for d in datagrams
        for m in OscPacket(d).messages
        if m.message.address == "/ictus/joints"
    ]
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    msgs = read_bag(out / "robot_bag")[JOINT_TOPIC]
    assert len(msgs) == rows.shape[0]  # one joint-target point per control tick
    assert len(joints) > 0.5 * rows.shape[0]  # UDP on the loopback: (almost) all of them arrive
    assert all(len(p) == 1 + 7 + 7 for p in joints)
    # UDP may drop any datagram under load: match what arrived to the bag by its time stamp (float32 on the wire)
    stamps = np.array([ns for ns, _ in msgs]) * 1e-9
    for p in (joints[0], joints[len(joints) // 2], joints[-1]):
        k = int(np.argmin(np.abs(stamps - p[0])))
        assert abs(stamps[k] - p[0]) < 1e-4
        np.testing.assert_allclose(p[1:8], msgs[k][1].points[0].positions, atol=1e-5)
    assert "robot panda:" in capsys.readouterr().out


def test_live_unknown_robot_is_one_line(song, tmp_path, capsys):
    assert main(["live", str(song["song"]), "-g", str(song["gesture"]), "--replay", "--robot", "nao",
                 "--out", str(tmp_path / "x")]) == 2  # fmt: skip
    assert "unknown robot 'nao'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
