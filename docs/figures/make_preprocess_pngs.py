"""Regenerate the simulator and preprocessing figures of docs/simulator.md and docs/preprocessing.md.

Run from the repository root: ``.venv/bin/python docs/figures/make_preprocess_pngs.py``.
"""

from pathlib import Path

from ictus.preprocess import extract_cycles, preprocess
from ictus.render.preprocess_figures import plot_gestures, plot_model, plot_models, plot_normalisation
from ictus.simulate import MODELS, simulate

HERE = Path(__file__).parent

plot_models(HERE / "simulator-models.png")
for number in MODELS:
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
