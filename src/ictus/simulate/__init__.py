"""The demonstration simulator: five 4/4 conducting models, human variability and the ground truth.

>>> from ictus.simulate import simulate
>>> sim = simulate(model=1, subject=1, n_bars=40, random_state=0)
"""

from ictus.simulate.models import MODELS, ConductingModel, get_model
from ictus.simulate.simulator import DEFAULTS, NO_VARIABILITY, GroundTruth, Simulation, simulate

__all__ = [
    "DEFAULTS",
    "MODELS",
    "NO_VARIABILITY",
    "ConductingModel",
    "GroundTruth",
    "Simulation",
    "get_model",
    "simulate",
]

from ictus._callable import make_callable

make_callable(
    __name__, "ictus.simulate.simulator", "simulate"
)  # ictus.simulate(...) is ictus.simulate.simulate(...)
