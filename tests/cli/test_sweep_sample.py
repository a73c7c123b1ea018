"""A small, fast sample of the bad-input sweep (``python -m benchmarks.bad_input_sweep`` runs thousands)."""

import pytest
from benchmarks import bad_input_sweep as sweep


@pytest.mark.slow
def test_a_sample_of_generated_bad_input_finds_nothing(tmp_path):
    result = sweep.sweep(39, 21, seed=7, timeout=60.0, root=tmp_path / "sweep")
    assert set(result["per_command"]) == set(sweep._commands({k: [tmp_path] * 2 for k in (
        "recording", "gestures", "gesture", "audio", "beats", "json", "performance", "player", "plan")}))  # fmt: skip
    problems = {k: result[k] for k in sweep.BAD}  # tracebacks … crashes, the sweep's own errors
    assert problems == dict.fromkeys(problems, 0), result["findings"]
    assert result["inputs_changed"] == []


def test_the_sweep_tells_a_long_run_from_a_hang(tmp_path):
    # a case past the first limit runs again alone with a longer one: finishing then is a long run (judged like
    # any case), not finishing is a hang; a blocked read and a busy loop are both caught, and their CPU told apart
    import os
    import time

    os.mkfifo(tmp_path / "fifo")

    def quick(case):
        return None

    def long(case):
        time.sleep(2.0)
        return {"kind": "traceback", "argv": ["long"], "error": "judged after its long run"}

    def blocked(case):
        (tmp_path / "fifo").read_bytes()  # nobody ever writes: blocks for ever

    def busy(case):
        while True:
            pass

    records, long_runs = sweep.run_with_rerun(
        [quick, long, blocked, busy], ["quick", "long", "blocked", "busy"], tmp_path / "work",
        timeout=1.0, rerun_timeout=5.0, parallel=2,  # margins for a loaded 2-core CI machine
    )  # fmt: skip
    assert [r["status"] for r in records] == ["done", "done", "killed", "killed"]
    assert records[0]["finding"] is None
    assert records[1]["finding"]["kind"] == "traceback"  # a long run is still judged
    assert [r["case"] for r in long_runs] == ["long"] and long_runs[0]["wall"] >= 2.0
    hangs = [r["finding"] for r in records[2:]]
    assert [h["kind"] for h in hangs] == ["hang", "hang"] and [h["case"] for h in hangs] == [
        "blocked",
        "busy",
    ]
    assert hangs[0]["cpu_in_first_limit"] < hangs[1]["cpu_in_first_limit"]  # blocked: ~0 s; busy: its share
