"""Run bench episodes on a Dask distributed cluster (the only module that imports dask).

``--scheduler tcp://HOST:PORT`` connects to an existing scheduler (``distributed.Client``);
``--scheduler local`` starts a ``LocalCluster`` of worker processes bound to the loopback
interface, without a dashboard. Results do not depend on the cluster: each episode carries its
own seed (see :mod:`teamsearch.experiments.bench`). On a SLURM or PBS cluster, start workers
with ``dask-jobqueue`` and pass the scheduler's address.

Every worker warms up when it joins (:func:`warm_up_plugin`): it compiles, or loads from numba's
cache, every kernel before it is sent an episode, so no episode's plan times include compiling.

Workers of a remote cluster need teamsearch installed (same version) and must see any scenario
or map FILE at the same path as the client (a shared file system); registered scenario ids and
built-in worlds need nothing else.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from teamsearch.errors import InputError

T = TypeVar("T")
R = TypeVar("R")

LOCAL = "local"
"""The ``--scheduler`` value that starts a private ``LocalCluster``."""


def _worker_init() -> None:
    # Ctrl-C goes to the client process, which closes the cluster; workers do not print tracebacks.
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():  # not for in-process workers
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def warm_up_plugin() -> Any:
    """A ``distributed.WorkerPlugin`` whose ``setup`` runs
    :func:`teamsearch.experiments.warmup.warm_up` on each worker (present and joining later)."""
    distributed: Any = importlib.import_module("distributed")

    class WarmUpPlugin(distributed.WorkerPlugin):  # type: ignore[misc]
        name = "teamsearch-warm-up"

        def setup(self, worker: Any) -> None:
            from teamsearch.experiments.warmup import warm_up

            warm_up()

    return WarmUpPlugin()


class DaskBackend:
    """A :class:`~teamsearch.experiments.bench.Backend` over a Dask ``Client``.

    Args:
        scheduler: ``"local"`` for a new ``LocalCluster``, else a scheduler address such as
            ``tcp://10.0.0.5:8786``.
        workers: number of local worker processes (``"local"`` only), each single-threaded.
        timeout_s: how long to wait for the scheduler to answer.

    Raises:
        InputError: the address is malformed or the scheduler does not answer (source
            ``--scheduler``).
    """

    def __init__(self, scheduler: str, *, workers: int = 1, timeout_s: float = 10.0) -> None:
        try:
            distributed: Any = importlib.import_module("distributed")
        except ImportError:  # pragma: no cover - the extra is missing
            raise InputError(
                "--scheduler", "needs dask: pip install 'teamsearch[distributed]'"
            ) from None
        if workers <= 0:
            raise InputError("--workers", f"must be > 0, got {workers}")
        self._cluster: Any = None
        if scheduler == LOCAL:
            self._cluster = distributed.LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
                silence_logs=50,
            )
            self._client: Any = distributed.Client(self._cluster)
        else:
            if "://" not in scheduler:
                raise InputError(
                    "--scheduler",
                    f"expected 'local' or an address tcp://HOST:PORT, got {scheduler!r}",
                )
            try:
                self._client = distributed.Client(scheduler, timeout=timeout_s)
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(
                    "--scheduler", f"cannot reach the Dask scheduler at {scheduler} ({exc})"
                ) from None
        self._client.run(_worker_init)
        self._client.register_plugin(warm_up_plugin())

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        """Submit every item as a task (``pure=False``); yield results as they complete."""
        distributed: Any = importlib.import_module("distributed")
        if not items:
            return
        futures = self._client.map(fn, list(items), pure=False)
        for _, result in distributed.as_completed(futures, with_results=True):
            yield result

    def close(self) -> None:
        """Close the client and, for ``"local"``, the cluster it started."""
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()
