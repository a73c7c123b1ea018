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
