"""The one runner of cached cases on dask.distributed, for `sweep` and `ident`.

A caller hands over the cases still to compute (key -> task: what is cached is the caller's
business, a file per key), the function that computes one case on a worker and a `store`
that writes one result. The runner sends the FMU to the workers as bytes (a remote cluster,
`--scheduler ADDRESS`, needs no shared file system, only the gearmesh package installed on
its workers), runs the cases on a local cluster of single-threaded processes, on the given
scheduler or here (`serial`), stores every result as it completes and shows a tqdm bar.

On a worker, `worker_fmu` keeps one unpacked GearMesh FMU per content hash, in the worker's
own folder; a local cluster's folders live in one temporary folder removed when the cluster
closes (after success, failure or Ctrl-C), and `serial` removes its unpacked FMUs at the end.

The cache's files: `atomic_write` (a temporary name unique to the writer, then a rename),
`seal`/`unseal` (a completion record with the row count and the SHA-256 as the last line:
a file counts as finished only if it verifies) and `out_lock` (one run per output folder).
"""

from __future__ import annotations

import hashlib
import logging
import os
import re
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import ExitStack, contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from .config import ParameterError
from .fmu import GearMeshFMU

__all__ = ["FmuBytes", "dask_client", "run_cached", "worker_fmu", "release_fmus", "atomic_write", "seal", "unseal",
           "out_lock", "NO_RECORD"]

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
    import dask
    from dask.distributed import Client, LocalCluster

    cluster = None
    scratch = None
    settings = ExitStack()
    if scheduler:
        _reach(scheduler, CONNECT_TIMEOUT_S)
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S:g}s")
        except (OSError, ValueError, TypeError) as e:
            text = " ".join(str(e).split()) or type(e).__name__
            raise ParameterError(f"--scheduler {scheduler}: no dask scheduler reached ({text})") from None
    else:
        scratch = tempfile.TemporaryDirectory(prefix="gearmesh-dask-", ignore_cleanup_errors=True)
        settings.enter_context(dask.config.set({"temporary-directory": scratch.name}))
        try:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.CRITICAL,
                                   local_directory=scratch.name)
            client = Client(cluster)
        except BaseException:
            if cluster is not None:
                cluster.close()
            settings.close()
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
            settings.close()
            if scratch is not None:
                scratch.cleanup()


# Workers keep one unpacked FMU per content hash: the FMU and the folder it lives in.
_FMUS: dict[str, tuple[GearMeshFMU, str]] = {}


def _scratch() -> str | None:
    """The dask worker's own folder (removed by dask with the worker), None off a worker."""
    try:
        from distributed import get_worker

        return str(get_worker().local_directory)
    except (ImportError, ValueError, AttributeError):
        return None


def worker_fmu(sha: str, data: bytes | None = None, path: str | None = None) -> GearMeshFMU:
    """The unpacked FMU of content hash `sha` on this process: written from `data` (or opened
    at `path`) the first time, the same object afterwards. On a dask worker it lives in the
    worker's folder, elsewhere in a temporary folder that `release_fmus` removes."""
    if sha not in _FMUS:
        d = tempfile.mkdtemp(prefix="gearmesh-fmu-", dir=_scratch())
        try:
            if data is not None:
                (Path(d) / "GearMesh.fmu").write_bytes(data)
                path = str(Path(d) / "GearMesh.fmu")
            _FMUS[sha] = (GearMeshFMU(path, workdir=d), d)
        except BaseException:
            shutil.rmtree(d, ignore_errors=True)
            raise
    return _FMUS[sha][0]


def release_fmus() -> None:
    """Closes the FMUs `worker_fmu` unpacked in this process and removes their folders."""
    while _FMUS:
        _, (fmu, d) = _FMUS.popitem()
        fmu.close()
        shutil.rmtree(d, ignore_errors=True)


# --- the cache's files -----------------------------------------------------------------
def atomic_write(path: Path, data: bytes) -> None:
    """Writes `data` to `path` under a temporary name of its own in the same folder (unique
    per writer, so concurrent writers never share one), flushed to disk, then renamed: a
    reader sees the old file or the whole new one. The temporary file is removed on failure."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


#: The last line of a sealed text file: its completion record.
SEAL = "# complete: rows={rows} sha256={sha}\n"
_SEAL = re.compile(r"# complete: rows=(\d+) sha256=([0-9a-f]{64})\n\Z")
#: Why a cached file without a completion record is computed again.
NO_RECORD = "no completion record (written by an older gearmesh-tools, or cut short)"


def seal(text: str, rows: int) -> bytes:
    """`text` (ending in a newline) with its completion record: the number of rows and the
    SHA-256 of the text, as the last line."""
    body = text.encode()
    return body + SEAL.format(rows=rows, sha=hashlib.sha256(body).hexdigest()).encode()


def unseal(path: Path) -> tuple[str | None, int, str]:
    """The text of a file written by `seal` and its row count, or (None, 0, why it does not
    verify): missing, empty, not text, no completion record, a hash that does not match."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return None, 0, "missing"
    except OSError as e:
        return None, 0, f"unreadable ({e.strerror})"
    if not raw:
        return None, 0, "empty file"
    cut = raw.rfind(b"\n", 0, len(raw) - 1) + 1
    m = _SEAL.match(raw[cut:].decode("utf-8", "replace"))
    if m is None:
        return None, 0, NO_RECORD
    body = raw[:cut]
    if hashlib.sha256(body).hexdigest() != m.group(2):
        return None, 0, "its content does not match its completion record (changed after it was written)"
    try:
        return body.decode(), int(m.group(1)), ""
    except UnicodeDecodeError:
        return None, 0, "not text"


@contextmanager
def out_lock(out: Path, what: str) -> Iterator[None]:
    """Holds the lock of the output folder `out` (the file .gearmesh.lock in it) while a
    `what` ("sweep", "ident") writes there; a second run into the same folder is refused at
    once with ParameterError naming the folder and the run that holds it (the lock dies with
    its process, also a killed one)."""
    out.mkdir(parents=True, exist_ok=True)
    f = open(out / ".gearmesh.lock", "a+")
    try:
        _lock(f)
    except OSError:
        f.seek(0)
        holder = f.read().strip() or "run"
        f.close()
        raise ParameterError(f"--out {out} is in use by another {holder}: wait for it to finish or give "
                             f"another --out") from None
    try:
        f.seek(0)
        f.truncate()
        f.write(f"gearmesh-tools {what} (pid {os.getpid()}, since {time.strftime('%H:%M:%S')})\n")
        f.flush()
        yield
    finally:
        with suppress(OSError):
            f.truncate(0)
        f.close()  # releases the lock


def _lock(f: Any) -> None:
    """An exclusive, non-blocking lock on the open file f (OSError if another holds it)."""
    try:
        import fcntl
    except ImportError:  # Windows
        import msvcrt

        f.seek(0)
        msvcrt.locking(f.fileno(), msvcrt.LK_NBLCK, 1)  # type: ignore[attr-defined]
        return
    fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)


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
        release_fmus()  # those of `serial`; a worker's go with the worker
