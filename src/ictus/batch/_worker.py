"""What every worker of an ictus local cluster runs at start-up (imports distributed: load it only with Dask)."""

from __future__ import annotations

import signal
import threading

from distributed import WorkerPlugin


class IgnoreCtrlC(WorkerPlugin):
    """A terminal's Ctrl+C reaches the whole process group, local workers included: they ignore it, so that the
    jobs already running can finish while ``ictus batch`` stops submitting (a second Ctrl+C cancels them)."""

    name = "ictus-ignore-ctrl-c"

    def setup(self, worker) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
