"""Worker-side pieces for muarc's local Dask cluster (imports ``distributed``)."""

from __future__ import annotations

import signal
import threading

from distributed import WorkerPlugin

__all__ = ["IgnoreSigint"]


class IgnoreSigint(WorkerPlugin):
    """Leave Ctrl-C to the client in every worker process (restarted ones included).

    A terminal sends SIGINT to the whole process group; the client then cancels
    the batches and closes the cluster, so the workers need not react (they would
    only print tracebacks).  Registered only on the local cluster muarc starts.
    """

    def setup(self, worker) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
