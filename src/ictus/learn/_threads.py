"""One BLAS/OpenMP thread for the learner's tiny matrices, through one cached threadpoolctl controller.

``threadpoolctl.threadpool_limits`` scans every loaded shared library each time it is entered (reads
``/proc/self/maps``-like listings and each library's version): three entries per fit cost ~10 ms of a
~100 ms fit here (cProfile of ``KeypointGeneraliser.fit`` on 38 cycles). The controller is built once per process,
after the libraries the learner uses (NumPy's BLAS, scikit-learn's OpenMP) are loaded, and reused.
"""

from __future__ import annotations

import functools
from typing import Any

__all__ = ["one_thread"]


@functools.cache
def _controller() -> Any:
    import scipy.linalg  # noqa: F401 - load the libraries first, so the controller sees them
    import sklearn.mixture  # noqa: F401
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def one_thread(user_api: str | None = None) -> Any:
    """Context manager limiting ``user_api`` (``"blas"``, ``"openmp"`` or ``None`` = both) to one thread."""
    return _controller().limit(limits=1, user_api=user_api)
