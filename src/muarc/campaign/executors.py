"""Where the batches run: in this process, or on Dask (a local cluster or a scheduler).

Dask is optional (``pip install "muarc[dask]"``).  :func:`open_executor`
picks:

* ``scheduler="tcp://HOST:PORT"`` (or ``tls://``, ...) or a Dask scheduler
  file (``*.json``): connect to that cluster, with a connect timeout;
* ``workers=1``: serially in this process (no Dask needed);
* otherwise an embedded ``LocalCluster`` with ``workers`` processes
  (default: one per core) of one thread each; without Dask installed, a
  serial run that says so on stderr.

Every executor maps :func:`muarc.campaign.runner.run_batch` over batches of
run indices and yields each batch's columns as it completes (in completion
order).  On Dask, the plan is scattered once to every worker, each batch is
one task with ``retries`` (for exceptions), and the scheduler reschedules a
killed worker's tasks on the others.
"""

from __future__ import annotations

import logging
import os
import re
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from muarc.campaign.errors import CampaignError, SchedulerError

__all__ = ["DaskExecutor", "SerialExecutor", "default_workers", "open_executor"]

_ADDRESS = re.compile(r"^(tcp|tls|ucx|ws|wss|inproc)://\S+$")

BatchFunction = Callable[[Any, np.ndarray], dict]


def default_workers() -> int:
    """One worker per core available to this process.


    Returns
    -------
    int
        At least 1.

    Examples
    --------
    >>> from muarc.campaign.executors import default_workers
    >>> default_workers() >= 1
    True
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


class SerialExecutor:
    """Runs the batches one after the other in this process."""

    n_workers = 1

    def __init__(self, reason: str = "") -> None:
        self.description = "serially in this process" + (f" ({reason})" if reason else "")

    def map(
        self, fn: BatchFunction, plan: Any, batches: Sequence[np.ndarray]
    ) -> Iterator[tuple[np.ndarray, dict]]:
        for runs in batches:
            yield runs, fn(plan, runs)

    def close(self) -> None:
        pass


class DaskExecutor:
    """Runs the batches as tasks of a Dask ``Client`` (closing what it started)."""

    def __init__(self, client: Any, cluster: Any = None, retries: int = 2, description=""):
        self.client = client
        self.cluster = cluster
        self.retries = int(retries)
        self.description = description
        info = client.scheduler_info()
        self.n_workers = max(1, len(info.get("workers", {})))

    def map(
        self, fn: BatchFunction, plan: Any, batches: Sequence[np.ndarray]
    ) -> Iterator[tuple[np.ndarray, dict]]:
        from distributed import as_completed

        client = self.client
        plan_f = client.scatter(plan, broadcast=True, hash=False)
        futures = {}
        for i, runs in enumerate(batches):
            key = f"muarc-batch-{os.getpid()}-{id(self)}-{i}-{int(runs[0])}"
            f = client.submit(fn, plan_f, runs, key=key, retries=self.retries, pure=False)
            futures[f.key] = (f, runs)
        try:
            for fut in as_completed([f for f, _ in futures.values()], loop=client.loop):
                runs = futures[fut.key][1]
                try:
                    cols = fut.result()
                except CampaignError:
                    raise
                except Exception as exc:  # KilledWorker, CancelledError, lost data
                    raise CampaignError(
                        f"the batch of runs {int(runs[0])}..{int(runs[-1])} failed on Dask: "
                        f"{type(exc).__name__}: {exc}"
                    ) from exc
                fut.release()
                yield runs, cols
        finally:
            pending = [f for f, _ in futures.values() if not f.done()]
            if pending:
                client.cancel(pending, force=True)

    def close(self) -> None:
        try:
            self.client.close(timeout=10)
        finally:
            if self.cluster is not None:
                self.cluster.close(timeout=10)


_TRIM = "MALLOC_TRIM_THRESHOLD_"


@contextmanager
def _adaptive_malloc() -> Iterator[None]:
    """Spawn the local workers with glibc's adaptive malloc (without Dask's trim setting).

    Dask's nanny starts workers with ``MALLOC_TRIM_THRESHOLD_=65536``, which turns off
    glibc's adaptive mmap threshold: every array of a run (a 20 s case allocates about
    15 MB) is then a fresh mmap whose pages fault in again.  Measured on this project's
    2-core machine: a lone worker took 106 ms a run, 54 ms without the setting (62 ms in
    the client's process).  A default cluster started earlier in the same process leaves
    Dask's value in ``os.environ`` (Dask's documented behaviour); that value is taken out
    for the spawn and put back.  Any other value in the environment is the user's: kept.
    """
    import dask

    key = f"distributed.nanny.pre-spawn-environ.{_TRIM}"
    default = dask.config.get(key, None)
    saved = os.environ.get(_TRIM)
    dropped = default is not None and saved == str(default)
    if dropped:
        del os.environ[_TRIM]
    try:
        with dask.config.set({key: None}):
            yield
    finally:
        if dropped:
            os.environ[_TRIM] = saved  # type: ignore[assignment]


def _import_distributed():
    try:
        import distributed
    except ImportError:
        return None
    return distributed


def _connect(distributed, scheduler: str, timeout: float) -> Any:
    path = Path(scheduler)
    try:
        if _ADDRESS.match(scheduler):
            return distributed.Client(scheduler, timeout=timeout, set_as_default=False)
        if path.suffix == ".json" or path.is_file():
            if not path.is_file():
                raise SchedulerError(f"--scheduler {scheduler}: no such scheduler file")
            return distributed.Client(
                scheduler_file=str(path), timeout=timeout, set_as_default=False
            )
    except SchedulerError:
        raise
    except (OSError, TimeoutError, ValueError) as exc:
        raise SchedulerError(
            f"could not connect to the Dask scheduler {scheduler} within {timeout:g} s "
            f"({type(exc).__name__}: {' '.join(str(exc).split())[:200]})"
        ) from None
    raise SchedulerError(
        f"--scheduler expects tcp://HOST:PORT (or tls://...) or a Dask scheduler file "
        f"(*.json), got {scheduler!r}"
    )


def open_executor(
    workers: int | None = None,
    scheduler: str | None = None,
    *,
    connect_timeout: float = 10.0,
    retries: int = 2,
    stream: TextIO | None = None,
) -> SerialExecutor | DaskExecutor:
    """The executor for ``workers`` / ``scheduler`` (see the module docstring).

    Raises
    ------
    SchedulerError
        Bad address, unreachable scheduler (after ``connect_timeout`` s), a
        cluster without workers, or ``scheduler`` given without Dask installed.
    ValueError
        ``workers < 1``.


    Parameters
    ----------
    workers : int, optional
        Number of local workers (1: serial, in this process).
    scheduler : str, optional
        Address of an existing Dask scheduler.
    connect_timeout : float
        Seconds to wait for the scheduler.
    retries : int
        Connection attempts.
    stream : text stream, optional
        Where progress and notes go.

    Returns
    -------
    SerialExecutor or DaskExecutor

    Examples
    --------
    >>> from muarc.campaign.executors import open_executor
    >>> type(open_executor(workers=1)).__name__
    'SerialExecutor'
    """
    stream = sys.stderr if stream is None else stream
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        from muarc.errors import MuarcInputError

        raise MuarcInputError(f"workers must be an integer >= 1, got {workers!r}")
    distributed = _import_distributed()
    if scheduler is not None:
        if workers is not None:
            from muarc.errors import MuarcInputError

            raise MuarcInputError("give either --workers or --scheduler, not both")
        if distributed is None:
            raise SchedulerError(
                "--scheduler needs dask.distributed, which is not installed: "
                "pip install 'muarc[dask]'"
            )
        client = _connect(distributed, str(scheduler), float(connect_timeout))
        try:
            client.wait_for_workers(1, timeout=connect_timeout)
        except (TimeoutError, OSError):
            client.close()
            raise SchedulerError(
                f"the Dask scheduler {scheduler} has no workers (waited {connect_timeout:g} s)"
            ) from None
        return DaskExecutor(client, None, retries, f"on the Dask scheduler {scheduler}")
    n = default_workers() if workers is None else workers
    if n == 1:
        return SerialExecutor("1 worker")
    if distributed is None:
        print(
            "muarc campaign: dask.distributed is not installed (pip install 'muarc[dask]'): "
            "running serially in this process",
            file=stream,
        )
        return SerialExecutor("dask.distributed not installed")
    try:
        with _adaptive_malloc():
            cluster = distributed.LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",  # a free port: no clash with another cluster
                # warnings of the workers' shutdown ("still alive after 4 s, killing") are noise
                silence_logs=logging.ERROR,
            )
    except Exception as exc:  # any start-up failure becomes one clear error
        raise SchedulerError(f"could not start a local Dask cluster: {exc}") from exc
    client = distributed.Client(cluster, set_as_default=False)
    from muarc.campaign.dask_worker import IgnoreSigint

    client.register_plugin(IgnoreSigint(), name="muarc-ignore-sigint")
    return DaskExecutor(
        client, cluster, retries, f"on a local Dask cluster of {n} worker processes"
    )
