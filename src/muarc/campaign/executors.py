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

import json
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

__all__ = ["DaskExecutor", "SerialExecutor", "default_workers", "open_executor", "tune_malloc"]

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
#: glibc malloc settings of the local cluster's workers (bytes): the ceilings that
#: glibc's own adaptive heuristic can reach (mmap threshold 32 MiB, trim threshold
#: twice that), fixed from the start
WORKER_MALLOC = {"MALLOC_MMAP_THRESHOLD_": str(32 << 20), _TRIM: str(64 << 20)}
#: any of these in the environment is the user's malloc tuning: then muarc sets none
_MALLOC_TUNABLES = (*WORKER_MALLOC, "MALLOC_TOP_PAD_", "MALLOC_MMAP_MAX_", "MALLOC_ARENA_MAX")


def _users_malloc() -> set[str]:
    """The glibc malloc variables of this environment that the user set.

    Not the user's: muarc's own values (a restarted worker's spawn writes them into
    ``os.environ``) and Dask's ``MALLOC_TRIM_THRESHOLD_`` default (its nanny writes
    it there when a default cluster starts).
    """

    def dask_trim() -> str | None:
        # Dask is imported only when a trim threshold not muarc's is set
        try:
            import dask
        except ImportError:
            return None
        value = dask.config.get(f"distributed.nanny.pre-spawn-environ.{_TRIM}", None)
        return None if value is None else str(value)

    return {
        k
        for k in _MALLOC_TUNABLES
        if (v := os.environ.get(k)) is not None
        and v != WORKER_MALLOC.get(k)
        and not (k == _TRIM and v == dask_trim())
    }


def tune_malloc() -> bool:
    """Fix this process's glibc malloc thresholds at :data:`WORKER_MALLOC`, as the workers'.

    For a process that runs many simulations one after the other (a serial
    campaign): with glibc's adaptive thresholds the pages of a run's arrays go
    back to the kernel after the run and fault in again on the next one; fixed
    thresholds keep them on the heap (``benchmarks/bench_campaign.py`` measures
    the difference).
    The call changes the whole process (``mallopt``, irreversibly; at most
    64 MiB more memory held): ``muarc campaign`` and ``muarc montecarlo`` make
    it, the library does not.  Nothing is changed when the C library is not
    glibc or the user exported a ``MALLOC_*`` variable.

    Returns
    -------
    bool
        Whether the thresholds were set.

    Examples
    --------
    The thresholds (bytes) that a call sets, as the local cluster's workers get them:

    >>> from muarc.campaign.executors import WORKER_MALLOC
    >>> WORKER_MALLOC
    {'MALLOC_MMAP_THRESHOLD_': '33554432', 'MALLOC_TRIM_THRESHOLD_': '67108864'}
    """
    import ctypes
    import platform

    if platform.libc_ver()[0] != "glibc" or _users_malloc():
        return False
    libc = ctypes.CDLL(None)  # the C library this process runs on
    m_trim_threshold, m_mmap_threshold = -1, -3  # glibc's <malloc.h>
    return bool(
        libc.mallopt(m_mmap_threshold, int(WORKER_MALLOC["MALLOC_MMAP_THRESHOLD_"]))
        and libc.mallopt(m_trim_threshold, int(WORKER_MALLOC[_TRIM]))
    )


@contextmanager
def _worker_malloc() -> Iterator[None]:
    """Spawn the local workers with :data:`WORKER_MALLOC` (instead of Dask's trim setting).

    A run allocates and frees a working set of megabytes, and the pages of memory
    that glibc hands back to the kernel fault in again on the next run.  Two of
    glibc's rules would make that happen on every run in a Dask worker:

    * Dask's nanny sets ``MALLOC_TRIM_THRESHOLD_=65536``, which also fixes the mmap
      threshold at 128 KiB: every array of a run is a fresh mmap;
    * without it, glibc's adaptive trim threshold (twice the largest mmapped block
      freed so far) stays below a run's working set, so the free top of the heap
      goes back to the kernel after every run (tasks run in a thread of the worker,
      whose arena does it with ``madvise(MADV_DONTNEED)``).

    Fixed thresholds keep blocks below 32 MiB on the heap and up to 64 MiB free
    at its top, so a worker reuses the same pages run after run
    (``benchmarks/bench_campaign.py`` measures it).  The cost is at most that much
    memory held per worker.  A Dask
    value left in ``os.environ`` by a default cluster started earlier in the same
    process is taken out for the spawn; every variable of this process's
    environment is put back as it was afterwards.  If the user exported any of
    glibc's malloc variables, muarc sets none and the workers inherit the user's.

    The workers (and multiprocessing's resource tracker) also get
    ``PYTHONSAFEPATH=1``: they start as ``python -c ...``, which would put the
    current folder first on ``sys.path``, so a ``multiprocessing.py`` there would
    run in every worker before anything is checked.
    """
    import dask

    prefix = "distributed.nanny.pre-spawn-environ."
    saved = {k: os.environ.get(k) for k in (*_MALLOC_TUNABLES, "PYTHONSAFEPATH")}
    theirs = _users_malloc()
    for k in set(_MALLOC_TUNABLES) - theirs:
        os.environ.pop(k, None)  # not the user's; Dask lets os.environ override its config
    values = dict.fromkeys(WORKER_MALLOC) if theirs else dict(WORKER_MALLOC)
    values["PYTHONSAFEPATH"] = "1"
    os.environ["PYTHONSAFEPATH"] = "1"  # for what starts before the nannies' own spawn
    try:
        with dask.config.set({prefix + k: v for k, v in values.items()}):
            yield
    finally:
        for k, v in saved.items():  # the spawn wrote the values into os.environ
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _malloc_settings() -> tuple[str, dict[str, str]]:
    """This process's C library and the malloc variables of its environment."""
    import platform

    return platform.libc_ver()[0], {k: os.environ[k] for k in _MALLOC_TUNABLES if k in os.environ}


def _malloc_note(client: Any) -> str | None:
    """A note when the workers of a cluster muarc did not start run glibc's untuned malloc.

    Runs on such workers fault their arrays in again (1.4-1.8x slower in this
    project's measurements, see :func:`_worker_malloc`); a worker with any malloc
    variable set is taken as tuned by its owner.
    """
    try:
        seen = client.run(_malloc_settings, wait=True, on_error="return")
    except Exception:  # an old or restricted cluster: no note rather than no campaign
        return None
    untuned = [
        addr
        for addr, got in seen.items()
        if isinstance(got, tuple)
        and got[0] == "glibc"
        and got[1] in ({}, {_TRIM: "65536"})  # untuned, or only Dask's default
    ]
    if not untuned:
        return None
    env = " ".join(f"{k}={v}" for k, v in WORKER_MALLOC.items())
    return (
        f"muarc campaign: note: {len(untuned)} of {len(seen)} workers run glibc's default "
        f"malloc settings (or Dask's MALLOC_TRIM_THRESHOLD_=65536), with which every run's "
        f"arrays fault in again (a clear slow-down); start the workers with "
        f"{env} in their environment, as muarc's local cluster does"
    )


def _import_distributed():
    try:
        import distributed
    except ImportError:
        return None
    return distributed


_MAX_SCHEDULER_FILE = 1 << 20  # a scheduler file is a few hundred bytes of JSON


def scheduler_file_address(path: str | Path) -> str:
    """The scheduler address in a Dask scheduler file (JSON with ``"address"``).

    Parameters
    ----------
    path : str or Path
        The file written by ``dask scheduler --scheduler-file PATH``.

    Returns
    -------
    str
        E.g. ``"tcp://10.0.0.5:8786"``.

    Raises
    ------
    SchedulerError
        The file cannot be read, is not JSON, or has no ``tcp://``-like address
        (the message quotes at most 60 characters of it).

    Examples
    --------
    >>> import json, tempfile
    >>> f = tempfile.NamedTemporaryFile("w", suffix=".json", delete=False)
    >>> _ = f.write(json.dumps({"type": "Scheduler", "address": "tcp://127.0.0.1:8786"}))
    >>> f.close()
    >>> scheduler_file_address(f.name)
    'tcp://127.0.0.1:8786'
    """
    what = 'expected a Dask scheduler file (JSON with "address": "tcp://HOST:PORT")'
    try:
        with open(path, "rb") as fh:
            raw = fh.read(_MAX_SCHEDULER_FILE + 1)
    except OSError as exc:
        raise SchedulerError(f"--scheduler {path}: cannot read it ({exc.strerror})") from None
    if len(raw) > _MAX_SCHEDULER_FILE:
        raise SchedulerError(f"--scheduler {path}: {what}, found a file of more than 1 MiB")
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        shown = raw[:60].decode("utf-8", "replace")
        raise SchedulerError(
            f"--scheduler {path}: {what}, found {shown!r}{'...' if len(raw) > 60 else ''}"
        ) from None
    address = data.get("address") if isinstance(data, dict) else None
    if not isinstance(address, str) or not _ADDRESS.match(address):
        found = f"address {address!r}" if isinstance(data, dict) else repr(data)
        raise SchedulerError(f"--scheduler {path}: {what}, found {found[:80]}")
    return address


def _connect(distributed, scheduler: str, timeout: float) -> Any:
    path = Path(scheduler)
    try:
        if _ADDRESS.match(scheduler):
            return distributed.Client(scheduler, timeout=timeout, set_as_default=False)
        if path.suffix == ".json" or path.is_file():
            if not path.is_file():
                raise SchedulerError(f"--scheduler {scheduler}: no such scheduler file")
            # read here, not by Dask: a bad file is one line at once (Dask waits for a valid
            # file until the timeout, then fails inside its own code)
            address = scheduler_file_address(path)
            return distributed.Client(address, timeout=timeout, set_as_default=False)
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
    if scheduler is not None:
        if workers is not None:
            from muarc.errors import MuarcInputError

            raise MuarcInputError("give either --workers or --scheduler, not both")
        distributed = _import_distributed()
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
        note = _malloc_note(client)
        if note:
            print(note, file=stream)
        return DaskExecutor(client, None, retries, f"on the Dask scheduler {scheduler}")
    n = default_workers() if workers is None else workers
    if n == 1:
        return SerialExecutor("1 worker")
    distributed = _import_distributed()  # here: a serial campaign need not import Dask
    if distributed is None:
        print(
            "muarc campaign: dask.distributed is not installed (pip install 'muarc[dask]'): "
            "running serially in this process",
            file=stream,
        )
        return SerialExecutor("dask.distributed not installed")
    try:
        with _worker_malloc():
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
