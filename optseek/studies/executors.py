"""Where a study's tasks run: in this process, in a process pool, or on a Dask cluster.

Every executor calls :func:`~optseek.studies.tasks.run_task` with the spec's
dict and one task, and hands each result back to the caller as it finishes,
so that only the driving process writes to the store.  Tasks are chunks of
members (the spec's ``chunk``), which keeps the scheduling overhead small
against the batch evaluation inside each task.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from ..checks import is_int
from .spec import StudyError
from .tasks import Task, run_task

__all__ = ["SCHEDULER_TIMEOUT", "Executor", "progress", "results"]

Result = tuple[Task, list[dict[str, Any]], dict[str, Any]]
#: Seconds to wait for a Dask scheduler before saying it cannot be reached.
SCHEDULER_TIMEOUT = 10


class Executor:
    """How to run tasks: ``Executor()`` serial, ``Executor(workers=N)``, ``Executor(local_cluster=N)``,
    ``Executor(scheduler="tcp://host:port")`` or ``Executor(client=dask_client)``.

    Parameters
    ----------
    workers : int, optional
        A pool of this many processes on this machine.
    local_cluster : int, optional
        Start a Dask ``LocalCluster`` of this many workers (the ``[study]`` extra).
    scheduler : str, optional
        The address of a running Dask scheduler, e.g. ``tcp://host:8786``.
    client : dask.distributed.Client, optional
        A client the caller made.

    Raises
    ------
    StudyError
        For more than one of them, a count that is not a positive integer, or an address that is
        not ``host:port``.
    """

    def __init__(
        self,
        *,
        workers: int | None = None,
        local_cluster: int | None = None,
        scheduler: str | None = None,
        client: Any = None,
    ) -> None:
        chosen = [x is not None for x in (workers, local_cluster, scheduler, client)]
        if sum(chosen) > 1:
            raise StudyError("choose one executor: workers, local_cluster, scheduler or client")
        for name, v in (("workers", workers), ("local_cluster", local_cluster)):
            if v is not None and (not is_int(v) or v < 1):
                raise StudyError(f"{name} must be a positive integer, got {v!r}")
        if scheduler is not None and (not isinstance(scheduler, str) or not _address(scheduler)):
            raise StudyError(
                f"scheduler must be a Dask scheduler address like tcp://host:8786, got {scheduler!r}"
                " (leave it out to run serially)"
            )
        self.workers, self.local_cluster, self.scheduler, self.client = workers, local_cluster, scheduler, client

    @property
    def name(self) -> str:
        """``serial``, ``processes(N)`` or ``dask(...)``."""
        if self.workers:
            return f"processes({self.workers})"
        if self.local_cluster:
            return f"dask(local_cluster={self.local_cluster})"
        if self.scheduler:
            return f"dask({self.scheduler})"
        return "dask(client)" if self.client is not None else "serial"


def results(executor: Executor, spec_dict: dict[str, Any], tasks: Sequence[Task]) -> Iterator[Result]:
    """Run ``tasks`` on ``executor`` and yield ``(task, rows, info)`` as each finishes.

    Parameters
    ----------
    executor : Executor
        Where to run.
    spec_dict : dict
        The spec, as workers receive it.
    tasks : sequence of Task
        The tasks.

    Yields
    ------
    tuple
        ``(task, rows, info)``.
    """
    if not tasks:
        return
    if executor.workers:
        with ProcessPoolExecutor(max_workers=min(executor.workers, len(tasks))) as pool:  # no idle processes
            futures = {pool.submit(run_task, spec_dict, t): t for t in tasks}
            for f in as_completed(futures):
                rows, info = f.result()
                yield futures[f], rows, info
        return
    if executor.local_cluster or executor.scheduler or executor.client is not None:
        yield from _dask(executor, spec_dict, tasks)
        return
    for t in tasks:
        rows, info = run_task(spec_dict, t)
        yield t, rows, info


def _dask(executor: Executor, spec_dict: dict[str, Any], tasks: Sequence[Task]) -> Iterator[Result]:
    try:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import as_completed as dask_completed
    except ImportError:
        raise StudyError("Dask is not installed: pip install 'optseek[study]' (or dask[distributed])") from None
    cluster = None
    client = executor.client
    own = client is None
    if own:
        if executor.local_cluster:
            cluster = LocalCluster(
                n_workers=executor.local_cluster,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            )
            client = Client(cluster)
        else:
            try:
                client = Client(executor.scheduler, timeout=SCHEDULER_TIMEOUT)
            except (OSError, ValueError, TypeError) as e:
                raise StudyError(f"cannot reach the Dask scheduler {executor.scheduler!r}: {e}") from None
    try:
        futures = [client.submit(run_task, spec_dict, t, pure=False) for t in tasks]
        where = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        for f in dask_completed(futures):
            rows, info = f.result()
            yield where[f.key], rows, info
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()


def progress(total: int, enabled: bool | None = None) -> Callable[[int], None]:
    """A progress callback (tqdm on a terminal; silent when piped or when tqdm is missing).

    Parameters
    ----------
    total : int
        Tasks.
    enabled : bool, optional
        Force on or off (None: when stderr is a terminal).

    Returns
    -------
    callable
        ``tick(n)``.
    """
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return lambda n: None
    try:
        from tqdm import tqdm
    except ImportError:
        return lambda n: None
    bar = tqdm(total=total, unit="task", file=sys.stderr, leave=False)

    def step(n: int) -> None:
        bar.update(n)
        if bar.n >= total:
            bar.close()

    return step


def _address(text: str) -> bool:
    """A plausible Dask address: ``scheme://host:port`` or ``host:port`` with a numeric port."""
    return re.fullmatch(r"([a-z][a-z0-9+.-]*://)?[^\s:/]+:\d{1,5}", text.strip()) is not None
