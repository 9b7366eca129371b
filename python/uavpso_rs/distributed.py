"""Independent tasks on this machine or a cluster: this process, a local process pool, Dask or Ray.

Every study of the package (algorithm comparisons, encounter-model risk ratios) is a list of pure
tasks whose results do not depend on where or in which order they run; :func:`completed` runs them
on a backend and yields each result with its task's index as it finishes, so callers keep their rows
in task order and their results identical whatever the backend. Dask and Ray are optional extras,
imported only when asked for.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Literal, TypeVar

from .errors import InvalidConfigError

Backend = Literal["local", "dask", "ray"]
BACKENDS: tuple[str, ...] = ("local", "dask", "ray")

T = TypeVar("T")
R = TypeVar("R")


def check_backend(backend: str, workers: int | None, address: str | None) -> None:
    """Refuses an unknown backend, a worker count under 1 or an address without a cluster backend,
    naming the argument."""
    if backend not in BACKENDS:
        raise InvalidConfigError(f"backend = {backend!r}: must be one of {', '.join(BACKENDS)}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InvalidConfigError(f"workers = {workers!r}: must be an integer >= 1 or None")
    if address is not None and backend == "local":
        raise InvalidConfigError(f"address = {address!r}: only the 'dask' and 'ray' backends connect to one")


def completed(
    call: Callable[[T], R],
    tasks: Sequence[T],
    backend: Backend = "local",
    workers: int = 1,
    address: str | None = None,
    pure: bool = False,
) -> Iterator[tuple[int, R]]:
    """``(index, call(tasks[index]))`` for every task, in the order they finish.

    ``local``: this process with one worker, else a pool of ``workers`` forked processes; ``dask``: a
    local cluster of ``workers`` single-threaded processes, or the scheduler at ``address``; ``ray``:
    a local Ray with ``workers`` CPUs, or the cluster at ``address``. ``pure`` lets Dask key a task
    by its content (a resubmitted task reuses its result). ``call`` and the tasks must pickle.
    """
    check_backend(backend, workers, address)
    if backend == "dask":
        yield from _dask(call, tasks, workers, address, pure)
    elif backend == "ray":
        yield from _ray(call, tasks, workers, address)
    elif workers <= 1:
        for k, task in enumerate(tasks):
            yield k, call(task)
    else:
        yield from _pool(call, tasks, workers)


def _pool(call: Callable[[T], R], tasks: Sequence[T], workers: int) -> Iterator[tuple[int, R]]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # Fork where there is one: spawn would re-run the caller's script (or fail from a notebook or stdin).
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context(method)) as pool:
        futures = {pool.submit(call, task): k for k, task in enumerate(tasks)}
        for f in as_completed(futures):
            yield futures[f], f.result()


def _dask(
    call: Callable[[T], R], tasks: Sequence[T], workers: int, address: str | None, pure: bool
) -> Iterator[tuple[int, R]]:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InvalidConfigError(
            "backend = 'dask': needs dask.distributed (pip install 'uavpso_rs[dask]')"
        ) from None
    cluster = None
    if address is None:
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
    try:
        with Client(cluster if cluster is not None else address) as client:
            futures = client.map(call, list(tasks), pure=pure)
            index = {f.key: k for k, f in enumerate(futures)}
            for f in as_completed(futures):
                yield index[f.key], f.result()
    finally:
        if cluster is not None:
            cluster.close()


def _apply(call: Callable[[Any], Any], task: Any) -> Any:
    return call(task)


def _ray(
    call: Callable[[T], R], tasks: Sequence[T], workers: int, address: str | None
) -> Iterator[tuple[int, R]]:
    try:
        import ray
    except ImportError:
        raise InvalidConfigError("backend = 'ray': needs ray (pip install 'uavpso_rs[ray]')") from None
    started = not ray.is_initialized()
    if started:
        if address is None:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1)(_apply)
        shared = ray.put(call)
        pending = {remote.remote(shared, task): k for k, task in enumerate(tasks)}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                yield pending.pop(ref), ray.get(ref)
    finally:
        if started:
            ray.shutdown()


def progress(enabled: bool, done: int, total: int, unit: str = "") -> None:
    """A one-line progress bar on stderr."""
    if not enabled:
        return
    width = 30
    filled = int(width * done / max(total, 1))
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total}{unit}")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()
