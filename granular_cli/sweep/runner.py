"""Run a sweep's missing cases on Dask (a local cluster of worker processes, or any scheduler).

``workers=0`` runs serially in this process (the reference the tests compare against).
"""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Callable

from ..errors import InputError
from .cases import Case
from .engines import run_case
from .results import ResultsFile

__all__ = ["run_sweep", "check_scheduler", "connect_scheduler"]

#: the Dask protocols a ``--scheduler`` address may name (none given: tcp)
SCHEDULER_PROTOCOLS = ("tcp", "tls", "ws", "wss", "ucx")


def check_scheduler(address: str) -> str:
    """``address`` if it reads as a Dask scheduler address ``[PROTOCOL://]HOST:PORT``, else InputError
    naming it (checked before any case runs, without importing Dask)."""
    valid = f"valid: [PROTOCOL://]HOST:PORT with PROTOCOL one of {', '.join(SCHEDULER_PROTOCOLS)}, e.g. tcp://127.0.0.1:8786"
    proto, sep, rest = address.partition("://")
    if not sep:
        proto, rest = "tcp", address
    host, colon, port = rest.rpartition(":")
    ok = (proto in SCHEDULER_PROTOCOLS and colon and host.strip("[]") and "/" not in rest
          and port.isdigit() and 0 < int(port) < 65536)
    if not ok:
        raise InputError(f"--scheduler {address!r} is not a scheduler address; {valid}")
    return address


def connect_scheduler(address: str):
    """A Dask ``Client`` of the running scheduler at ``address``; InputError naming it when the
    address is malformed or nothing answers there (after Dask's connect timeout)."""
    check_scheduler(address)
    from dask.distributed import Client

    try:
        return Client(address)
    except (OSError, TimeoutError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        raise InputError(f"--scheduler {address!r}: cannot connect ({reason}); "
                         "give the address of a running Dask scheduler") from None


def run_sweep(cases: list[Case], results: Path, *, workers: int = 2, scheduler: str | None = None,
              db: str | None = None, on_done: Callable[[dict, int, int], None] | None = None,
              client=None) -> dict:
    """Run the cases not yet in ``results``; append each row as it finishes.

    Returns {"total", "skipped", "ran", "failed"}.  ``on_done(row, done, todo)`` reports progress.
    ``client``: a Dask client to run on (from ``connect_scheduler``; the caller closes it),
    instead of connecting to ``scheduler`` or starting a local cluster here.
    """
    store = ResultsFile(results)
    done = store.done_ids()
    todo = [c for c in cases if c.case_id not in done]
    stats = {"total": len(cases), "skipped": len(cases) - len(todo), "ran": 0, "failed": 0}
    task = partial(run_case, db=db)

    def record(row):
        store.append(row)
        stats["ran"] += 1
        stats["failed"] += bool(row.get("error"))
        if on_done:
            on_done(row, stats["ran"], len(todo))

    if not todo:
        return stats
    if workers == 0 and scheduler is None and client is None:
        for c in todo:
            record(task(c.to_dict()))
        return stats
    from dask.distributed import Client, LocalCluster, as_completed

    cluster, own = None, client is None
    if client is not None:
        pass
    elif scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, host="127.0.0.1")
        client = Client(cluster)
    else:
        client = connect_scheduler(scheduler)
    try:
        futures = [client.submit(task, c.to_dict(), key=f"case-{i}-{c.case_id}", pure=False)
                   for i, c in enumerate(todo)]
        for fut in as_completed(futures):
            record(fut.result())
    finally:
        if own:
            client.close()
        if cluster is not None:
            cluster.close()
    return stats
