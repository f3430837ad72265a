"""Running sweep chunks on a Dask cluster (``dask[distributed]``, an optional extra).

``dask`` may be ``"local"`` (a LocalCluster of ``workers`` single-threaded
worker processes, started and closed here), a scheduler address, or a
``distributed.Client`` the caller owns.  Chunks are the same functions and
arguments as in a local run, and the driver merges their results in chunk
order, so the statistics are identical to the local ones for the same seed.

Addresses are checked before any work (:func:`check_address`):
``SCHEME://HOST:PORT`` with scheme tcp, tls, ws or wss, or ``HOST:PORT``
(tcp).  Connecting gives up after :data:`CONNECT_TIMEOUT` seconds, and a
scheduler without workers after as long again.  Every failure to start,
connect or run (a worker Dask gave up on, a lost scheduler) is a one-line
error, never a traceback.
"""

from __future__ import annotations

import contextlib
import re

from .._errors import RpoplanError, ScenarioError
from ._stop import WorkerFailure

__all__ = ["CONNECT_TIMEOUT", "DaskExecutor", "check_address"]

_INSTALL = "pip install 'rpoplan[dask]' (or pip install 'dask[distributed]')"

#: Seconds to reach a scheduler, and then to see at least one worker.
CONNECT_TIMEOUT = 10.0

_SCHEMES = ("tcp", "tls", "ws", "wss")
_FORMS = ("'local', or a scheduler address SCHEME://HOST:PORT with SCHEME tcp, tls, ws or wss (e.g."
          " tcp://scheduler:8786; HOST:PORT alone means tcp)")
_ADDRESS = re.compile(r"^(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[^\s:/\[\]]+)"
                      r":(?P<port>[0-9]+)$")


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise RpoplanError(f"a sweep on Dask needs dask.distributed, which is not installed: {_INSTALL}") from None
    return distributed


def check_address(address) -> str:
    """``address`` if it is ``"local"`` or a scheduler address Dask can dial, else ScenarioError (field ``dask``)."""
    if not isinstance(address, str):
        raise ScenarioError(f"expected {_FORMS} or a distributed.Client, got {address!r}", field="dask")
    a = address.strip()
    if a == "local":
        return a
    scheme = a.split("://", 1)[0].lower() if "://" in a else "tcp"
    if scheme == "inproc":
        raise ScenarioError(f"cannot use {address!r}: an inproc:// address exists only inside the Python process"
                            " that made it; pass that process's distributed.Client (sweep(..., dask=client)),"
                            f" or give {_FORMS}", field="dask")
    if scheme not in _SCHEMES:
        raise ScenarioError(f"cannot use {address!r}: unknown address scheme {scheme!r}; expected {_FORMS}",
                            field="dask")
    m = _ADDRESS.match(a)
    if m is None:
        raise ScenarioError(f"cannot use {address!r}: expected {_FORMS}", field="dask")
    port = int(m["port"])
    if not 1 <= port <= 65535:
        raise ScenarioError(f"cannot use {address!r}: port {port} is not in 1–65535; expected {_FORMS}",
                            field="dask")
    return a


class DaskExecutor:
    """submit/result/abort/close over a Dask client (see :mod:`rpoplan.sweep._runner`)."""

    backend = "dask"

    def __init__(self, dask, workers: int):
        self._cluster = None
        self._own_client = False
        self.client = None
        if hasattr(dask, "submit") and hasattr(dask, "scheduler_info"):
            self.client = dask
        else:
            address = check_address(dask)
            distributed = _import_distributed()
            self._own_client = True
            try:
                self._connect(distributed, address, workers)
            except BaseException:
                self.close()
                raise
        info = self.client.scheduler_info()
        self.workers = max(len(info.get("workers", {})), 1)

    def _connect(self, distributed, address: str, workers: int) -> None:
        if address == "local":
            try:
                self._cluster = distributed.LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
                )
                self.client = distributed.Client(self._cluster, timeout=f"{CONNECT_TIMEOUT}s")
            except Exception as exc:  # noqa: BLE001 - any failure to start is this one-line error
                raise RpoplanError(f"cannot start a local Dask cluster: {type(exc).__name__}: {exc}") from None
            return
        try:
            self.client = distributed.Client(address, timeout=f"{CONNECT_TIMEOUT}s")
        except Exception as exc:  # noqa: BLE001 - distributed raises OSError, TimeoutError, ValueError, TypeError, …
            hint = (" (tls:// needs dask's TLS settings, distributed.comm.tls.*)"
                    if address.lower().startswith(("tls://", "wss://")) else "")
            raise RpoplanError(
                f"cannot connect to the Dask scheduler at {address!r}: {type(exc).__name__}: {str(exc)[:200]}{hint};"
                " check that a scheduler listens there (`dask scheduler`, then `dask worker ADDRESS`), or use"
                " a local cluster (dask=\"local\", --dask local)"
            ) from None
        try:
            self.client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
        except Exception:  # noqa: BLE001
            raise RpoplanError(
                f"the Dask scheduler at {address!r} has no workers after {CONNECT_TIMEOUT:g} s; start some with"
                f" `dask worker {address}`"
            ) from None

    def submit(self, fn, spec, lo: int, hi: int):
        return self.client.submit(fn, spec, lo, hi, pure=False)

    def result(self, fut, timeout=None):
        try:
            return fut.result(timeout=timeout)
        except TimeoutError:
            raise
        except Exception as exc:  # noqa: BLE001 - KilledWorker, a lost scheduler, an error in the chunk
            if type(exc).__name__ == "TimeoutError":  # distributed's own, on older Pythons
                raise TimeoutError from None
            raise WorkerFailure(f"Dask could not run a chunk: {type(exc).__name__}: {exc}") from exc

    def abort(self, futs) -> None:
        with contextlib.suppress(Exception):
            self.client.cancel(list(futs) if futs else [], force=True)

    def close(self) -> None:
        if self._own_client:
            if self.client is not None:
                with contextlib.suppress(Exception):
                    self.client.close(timeout=CONNECT_TIMEOUT)
            if self._cluster is not None:
                with contextlib.suppress(Exception):
                    self._cluster.close(timeout=CONNECT_TIMEOUT)
            self._own_client = False
