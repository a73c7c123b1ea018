"""Regenerate the simulator and preprocessing figures of docs/simulator.md and docs/preprocessing.md.

Run from the repository root: ``.venv/bin/python docs/figures/make_preprocess_pngs.py``.
"""

from pathlib import Path

from ictus.preprocess import extract_cycles, preprocess
from ictus.render.preprocess_figures import (
    plot_gestures,
    plot_model,
    plot_models,
    plot_normalisation,
    plot_subjects,
)
from ictus.simulate import simulate
from ictus.simulate.models import ALL_MODELS, OTHER_METER_MODELS

HERE = Path(__file__).parent

plot_models(HERE / "simulator-models.png")
plot_models(HERE / "simulator-meters.png", models=sorted(OTHER_METER_MODELS))
plot_subjects(HERE / "simulator-subjects.png", model=1, subjects=[1, 2, 3, 4])
for number in ALL_MODELS:
    plot_model(number, HERE / f"simulator-model-{number}.png")
sim = simulate(model=1, subject=1, random_state=0)
plot_gestures(preprocess(sim.recording), HERE / "preprocess-fig4.png")
cyc = extract_cycles(sim.recording)
plot_normalisation(
    cyc.data,
    t=cyc.t,
    bars=cyc.bars,
    bar_duration=cyc.bar_duration,
    path=HERE / "preprocess-fig3.png",
    title="model 1, subject 1",
)

# the gesture heat-map of docs/preprocessing.md: model 1, 20 bars, warm-up and cool-down kept; the gesture is
# learned from the cycles left after dropping the outliers
from ictus.learn.generaliser import KeypointGeneraliser  # noqa: E402
from ictus.preprocess.outliers import drop_outliers, find_outliers  # noqa: E402
from ictus.render.heatmap import plot_heatmap  # noqa: E402

every = preprocess(
    simulate(model=1, subject=1, n_bars=20, random_state=0).recording, drop_first=0, drop_last=0
)
report = find_outliers(every)
kept, _ = drop_outliers(every, report)
learned = KeypointGeneraliser().fit(kept).gesture_
plot_heatmap(
    every, feature="deviation", gesture=learned, outlier_bars=report.bars, out=HERE / "preprocess-heatmap.png"
)
