"""Let a subpackage named after its main function be called as that function.

``ictus.simulate`` is both the package ``ictus/simulate/`` and, for the reader of ``help(ictus)``, the function
``simulate``: Python's import system binds the package to ``ictus.simulate`` whenever anything imports from it,
so the package itself is made callable (``ictus.simulate(...)`` is ``ictus.simulate.simulate(...)``).
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any


class _CallableModule(types.ModuleType):
    _call_target: tuple[str, str]

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        module, name = self._call_target
        return getattr(importlib.import_module(module), name)(*args, **kwargs)


def make_callable(package: str, module: str, name: str) -> None:
    """Calling the package ``package`` calls ``module.name``."""
    mod = sys.modules[package]
    mod.__class__ = _CallableModule
    mod._call_target = (module, name)
