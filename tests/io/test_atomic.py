"""All outputs of one command committed together or none; a command's folder written as a whole."""

import os
import signal
import subprocess
import sys

import pytest

from ictus.errors import ParameterError
from ictus.io.atomic import MANIFEST, atomic_folder, atomic_outputs, read_manifest


def _tree(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


def test_outputs_commit_together(tmp_path):
    with atomic_outputs() as staged:
        a, b = staged.file(tmp_path / "a.csv"), staged.file(tmp_path / "sub" / "b.npz")
        assert a.suffix == ".csv" and b.suffix == ".npz" and not (tmp_path / "a.csv").exists()
        a.write_text("a")
        b.write_text("b")
    assert _tree(tmp_path) == ["a.csv", "sub", "sub/b.npz"]
    assert (tmp_path / "a.csv").read_text() == "a"


def test_a_failure_discards_every_output_and_the_folders_it_created(tmp_path):
    (tmp_path / "a.csv").write_text("old")
    with pytest.raises(RuntimeError), atomic_outputs() as staged:
        staged.file(tmp_path / "a.csv").write_text("new")
        staged.file(tmp_path / "new" / "deep" / "b.csv").write_text("new")
        (staged.folder(tmp_path / "report", command="t") / "fig.png").write_text("new")
        raise RuntimeError
    assert _tree(tmp_path) == ["a.csv"] and (tmp_path / "a.csv").read_text() == "old"


def test_an_unwritable_output_fails_before_any_work(tmp_path):
    with pytest.raises(ParameterError, match=r"cannot write /proc/self/g.csv"), atomic_outputs() as staged:
        staged.file(tmp_path / "ok.npz")
        staged.file("/proc/self/g.csv")
    assert _tree(tmp_path) == []


def test_inputs_and_duplicates_are_refused(tmp_path):
    src = tmp_path / "in.csv"
    src.write_text("input")
    with pytest.raises(ParameterError, match="also an input"), atomic_outputs(inputs=[src]) as staged:
        staged.file(src)
    with pytest.raises(ParameterError, match="named twice"), atomic_outputs() as staged:
        staged.file(tmp_path / "x.csv")
        staged.file(tmp_path / "x.csv")
    with pytest.raises(ParameterError, match="lies in the output folder"), atomic_outputs() as staged:
        staged.folder(tmp_path / "rep", command="t")
        staged.file(tmp_path / "rep" / "x.csv")
    assert _tree(tmp_path) == ["in.csv"] and src.read_text() == "input"


@pytest.mark.parametrize("where", ["", "."])
def test_the_current_folder_is_not_an_output_folder(where):
    with pytest.raises(ParameterError, match="must be named"), atomic_folder(where, command="t"):
        pass


def test_a_rerun_removes_its_own_earlier_files_and_keeps_others(tmp_path):
    out = tmp_path / "out"
    with atomic_folder(out, command="conduct") as tmp:
        for name in ("trajectory.csv", "conduct.mp4", "index.html", "trajectory-model-1.js"):
            (tmp / name).write_text("first")
    (out / "mine.txt").write_text("user")
    with atomic_folder(out, command="conduct") as tmp:
        (tmp / "trajectory.csv").write_text("second")
    assert _tree(out) == [MANIFEST, "mine.txt", "trajectory.csv"]
    assert (out / "trajectory.csv").read_text() == "second" and (out / "mine.txt").read_text() == "user"
    assert read_manifest(out) == {"command": "conduct", "files": ["trajectory.csv"]}


def test_a_folder_of_only_its_own_files_is_swapped_whole(tmp_path):
    out = tmp_path / "out"
    with atomic_folder(out, command="demo") as tmp:
        (tmp / "model1").mkdir()
        (tmp / "model1" / "a.npz").write_text("1")
    inode = out.stat().st_ino
    with atomic_folder(out, command="demo") as tmp:
        (tmp / "b.json").write_text("2")
    assert _tree(out) == [MANIFEST, "b.json"] and out.stat().st_ino != inode
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no temporary folder left


def test_a_failed_rerun_leaves_the_earlier_result(tmp_path):
    out = tmp_path / "out"
    with atomic_folder(out, command="demo") as tmp:
        (tmp / "a.txt").write_text("first")
    with pytest.raises(KeyboardInterrupt), atomic_folder(out, command="demo") as tmp:
        (tmp / "a.txt").write_text("second")
        raise KeyboardInterrupt
    assert _tree(out) == [MANIFEST, "a.txt"] and (out / "a.txt").read_text() == "first"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_an_input_inside_the_folder_is_never_removed(tmp_path):
    out = tmp_path / "song"
    with atomic_folder(out, command="conduct") as tmp:
        (tmp / "audio.wav").write_text("audio")
        (tmp / "index.html").write_text("page")
    with atomic_folder(out, command="conduct", inputs=[out / "audio.wav"]) as tmp:
        (tmp / "trajectory.csv").write_text("new")
    assert (out / "audio.wav").read_text() == "audio" and not (out / "index.html").exists()


def test_a_manifest_cannot_point_outside_its_folder(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    out = tmp_path / "out"
    out.mkdir()
    (out / "x.txt").write_text("x")
    (out / MANIFEST).write_text(f'{{"command": "t", "files": ["../victim.txt", "{victim}", "x.txt"]}}')
    with atomic_folder(out, command="t") as tmp:
        (tmp / "y.txt").write_text("y")
    assert victim.read_text() == "keep" and _tree(out) == [MANIFEST, "y.txt"]


def test_sigint_during_a_staged_run_leaves_nothing(tmp_path):
    code = (
        "import os, signal, sys, time\n"
        "from ictus.io.atomic import atomic_outputs\n"
        "with atomic_outputs() as staged:\n"
        f"    staged.file({str(tmp_path / 'a.csv')!r}).write_text('half')\n"
        f"    staged.folder({str(tmp_path / 'rep')!r}, command='t')\n"
        "    print('ready', flush=True)\n"
        "    time.sleep(30)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout.readline().strip() == b"ready"
    os.kill(proc.pid, signal.SIGINT)
    proc.communicate(timeout=30)
    assert proc.returncode != 0 and _tree(tmp_path) == []
