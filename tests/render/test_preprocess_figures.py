import pytest

from ictus.errors import DataError
from ictus.io.npz import save_gestures, save_recording
from ictus.preprocess import extract_cycles, preprocess
from ictus.render.preprocess_figures import (
    normalisation_path,
    plot_file,
    plot_gestures,
    plot_model,
    plot_models,
    plot_normalisation,
    plot_subjects,
)
from ictus.simulate import simulate

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def sim():
    return simulate(model=2, n_bars=8, random_state=0)


def _is_png(path):
    return path.is_file() and path.read_bytes()[:8] == PNG and path.stat().st_size > 10_000


def test_fig4_and_fig3(tmp_path, sim):
    g = preprocess(sim.recording)
    assert _is_png(plot_gestures(g, tmp_path / "fig4.png"))
    cyc = extract_cycles(sim.recording)
    out = plot_normalisation(
        cyc.data, t=cyc.t, bars=cyc.bars, bar_duration=cyc.bar_duration, path=tmp_path / "f3.png"
    )
    assert _is_png(out)
    with pytest.raises(DataError, match="do not match"):
        plot_normalisation(
            cyc.data[:, :10], t=cyc.t, bars=cyc.bars, bar_duration=2.0, path=tmp_path / "x.png"
        )
    assert not (tmp_path / "x.png").exists()


def test_plot_file_from_gestures_and_recording(tmp_path, sim):
    save_gestures(preprocess(sim.recording), tmp_path / "g.npz")
    written = plot_file(tmp_path / "g.npz", tmp_path / "fig.png")
    assert written == [tmp_path / "fig.png", tmp_path / "fig-normalisation.png"]
    assert all(_is_png(p) for p in written)
    save_gestures(preprocess(sim.recording, normalisation="detrend_scale"), tmp_path / "d.npz")
    assert plot_file(tmp_path / "d.npz", tmp_path / "d.png") == [
        tmp_path / "d.png"
    ]  # no raw cycles: Fig. 4 only
    save_recording(sim.recording, tmp_path / "r.npz")
    assert len(plot_file(tmp_path / "r.npz", tmp_path / "r.png")) == 2
    assert normalisation_path("a/b.png").as_posix() == "a/b-normalisation.png"


def test_models_figures(tmp_path):
    assert _is_png(plot_models(tmp_path / "m.png"))
    assert _is_png(plot_model(3, tmp_path / "m3.png"))


def test_other_meter_models_and_subjects_figures(tmp_path):
    import matplotlib.pyplot as plt

    assert _is_png(plot_models(tmp_path / "meters.png", models=[6, 7]))
    assert _is_png(plot_model(6, tmp_path / "m6.png"))
    before = plt.get_fignums()
    out = plot_subjects(tmp_path / "subjects.png", model="3/4-1", subjects=[1, 2, 3, 4])
    assert _is_png(out) and plt.get_fignums() == before  # closed after saving
    with pytest.raises(DataError, match="at least one subject"):
        plot_subjects(tmp_path / "none.png", subjects=[])
    assert not (tmp_path / "none.png").exists()
