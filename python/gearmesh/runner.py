"""The one runner of cached cases on dask.distributed, for `sweep` and `ident`.

A caller hands over the cases still to compute (key -> task: what is cached is the caller's
business, a file per key), the function that computes one case on a worker and a `store`
that writes one result. The runner sends the FMU to the workers as bytes (a remote cluster,
`--scheduler ADDRESS`, needs no shared file system, only the gearmesh package installed on
its workers), runs the cases on a local cluster of single-threaded processes, on the given
scheduler or here (`serial`), stores every result as it completes and shows a tqdm bar.

On a worker, `worker_fmu` keeps one unpacked GearMesh FMU per content hash.
"""

from __future__ import annotations

import hashlib
import logging
import tempfile
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from .config import ParameterError
from .fmu import GearMeshFMU

__all__ = ["FmuBytes", "dask_client", "run_cached", "worker_fmu"]

#: One case on a worker: (task, SHA-256 of the FMU, the FMU's bytes or their dask future) -> result.
Work = Callable[[Any, str, Any], Mapping[str, Any]]


@dataclass(frozen=True)
class FmuBytes:
    """An FMU file's content and its SHA-256 (hex), the cache's and the workers' key to it."""

    data: bytes
    sha: str

    @classmethod
    def read(cls, path: str | Path) -> FmuBytes:
        """The bytes of the FMU at `path` and their hash."""
        data = Path(path).read_bytes()
        return cls(data, hashlib.sha256(data).hexdigest())


#: Longest wait for an existing scheduler (`--scheduler ADDRESS`) to answer, s.
CONNECT_TIMEOUT_S = 10.0


def _reach(scheduler: str, timeout: float) -> None:
    """ParameterError naming the address unless something listens at a tcp:// (or bare
    host:port) scheduler address; other protocols are left to dask."""
    import socket
    from urllib.parse import urlsplit

    addr = scheduler if "://" in scheduler else f"tcp://{scheduler}"
    u = urlsplit(addr)
    if u.scheme != "tcp":
        return
    try:
        host, port = u.hostname, u.port
    except ValueError:
        host, port = None, None
    if not host or not port:
        raise ParameterError(f"--scheduler {scheduler}: not an address of the form tcp://HOST:PORT")
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as e:
        why = "no answer" if isinstance(e, TimeoutError) else (e.strerror or str(e) or type(e).__name__)
        raise ParameterError(f"--scheduler {scheduler}: no dask scheduler reached ({why}; the tools wait at most "
                             f"{timeout:g} s)") from None


@contextmanager
def dask_client(scheduler: str | None, workers: int) -> Iterator[Any]:
    """A dask.distributed client: of the scheduler at ADDRESS if given (ParameterError naming
    the address when it does not answer within CONNECT_TIMEOUT_S), else of a local cluster
    of `workers` single-threaded processes whose scratch space is a temporary folder removed
    on exit; closed (with its cluster) on exit."""
    from dask.distributed import Client, LocalCluster

    cluster = None
    scratch = None
    if scheduler:
        _reach(scheduler, CONNECT_TIMEOUT_S)
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S:g}s")
        except (OSError, ValueError, TypeError) as e:
            text = " ".join(str(e).split()) or type(e).__name__
            raise ParameterError(f"--scheduler {scheduler}: no dask scheduler reached ({text})") from None
    else:
        scratch = tempfile.TemporaryDirectory(prefix="gearmesh-dask-")
        try:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR,
                                   local_directory=scratch.name)
            client = Client(cluster)
        except BaseException:
            if cluster is not None:
                cluster.close()
            scratch.cleanup()
            raise
    try:
        yield client
    finally:
        try:
            client.close()
            if cluster is not None:
                cluster.close()
        finally:
            if scratch is not None:
                scratch.cleanup()


# Workers keep one unpacked FMU per content hash.
_FMUS: dict[str, GearMeshFMU] = {}


def worker_fmu(sha: str, data: bytes | None = None, path: str | None = None) -> GearMeshFMU:
    """The unpacked FMU of content hash `sha` on this process: written from `data` (or opened
    at `path`) the first time, the same object afterwards."""
    if sha not in _FMUS:
        if data is not None:
            d = Path(tempfile.mkdtemp(prefix="gearmesh-sweep-"))
            (d / "GearMesh.fmu").write_bytes(data)
            path = str(d / "GearMesh.fmu")
        _FMUS[sha] = GearMeshFMU(path)
    return _FMUS[sha]


def run_cached(work: Work, todo: Mapping[str, Any], fmu: FmuBytes,
               store: Callable[[str, Mapping[str, Any]], None], *, scheduler: str | None = None,
               workers: int = 2, serial: bool = False, progress: bool = True, desc: str = "cases",
               key_prefix: str = "gearmesh") -> None:
    """Computes every case of `todo` (cache key -> task) by `work(task, fmu.sha, fmu bytes)`
    and hands each result to `store(key, result)` as it completes: here one after the other
    with `serial`, else on dask.distributed (`dask_client(scheduler, workers)`) with the FMU
    scattered to every worker once and the task keys "<key_prefix>-<cache key>"."""
    bar = tqdm(total=len(todo), desc=desc, unit="case", disable=not progress or not todo, leave=False)
    try:
        if todo and serial:
            for k, task in todo.items():
                store(k, work(task, fmu.sha, fmu.data))
                bar.update()
        elif todo:
            from dask.distributed import as_completed

            with dask_client(scheduler, workers) as client:
                blob = client.scatter(fmu.data, broadcast=True)
                futures = {client.submit(work, task, fmu.sha, blob, key=f"{key_prefix}-{k}", pure=False): k
                           for k, task in todo.items()}
                for fut in as_completed(futures):
                    store(futures[fut], fut.result())
                    bar.update()
    finally:
        bar.close()
