"""Running sweep chunks on a Dask cluster (``dask[distributed]``, an optional extra).

``dask`` may be ``"local"`` (a LocalCluster of ``workers`` single-threaded
worker processes, started and closed here), a scheduler address
(``"tcp://host:8786"``), or a ``distributed.Client`` the caller owns.
Chunks are the same functions and arguments as in a local run, and the
driver merges their results in chunk order, so the statistics are identical
to the local ones for the same seed.
"""

from __future__ import annotations

from .._errors import RpoplanError

__all__ = ["DaskExecutor"]

_INSTALL = "pip install 'rpoplan[dask]' (or pip install 'dask[distributed]')"


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise RpoplanError(f"--dask needs dask.distributed, which is not installed: {_INSTALL}") from None
    return distributed


class DaskExecutor:
    """submit/result/abort/close over a Dask client (see :mod:`rpoplan.sweep._runner`)."""

    backend = "dask"

    def __init__(self, dask, workers: int):
        self._cluster = None
        self._own_client = False
        if hasattr(dask, "submit") and hasattr(dask, "scheduler_info"):
            self.client = dask
        else:
            distributed = _import_distributed()
            if not isinstance(dask, str) or not dask.strip():
                raise RpoplanError(
                    f"dask must be 'local', a scheduler address such as tcp://host:8786, or a distributed.Client;"
                    f" got {dask!r}"
                )
            if dask == "local":
                self._cluster = distributed.LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
                )
                self.client = distributed.Client(self._cluster)
            else:
                try:
                    self.client = distributed.Client(dask, timeout="10s")
                except (OSError, TimeoutError) as exc:
                    raise RpoplanError(
                        f"cannot reach the Dask scheduler at {dask!r}: {exc}; start one with"
                        " `dask scheduler` and `dask worker ADDRESS`, or use --dask local"
                    ) from None
            self._own_client = True
        info = self.client.scheduler_info()
        self.workers = max(len(info.get("workers", {})), 1)

    def submit(self, fn, spec, lo: int, hi: int):
        return self.client.submit(fn, spec, lo, hi, pure=False)

    def result(self, fut):
        return fut.result()

    def abort(self, futs) -> None:
        if futs:
            self.client.cancel(list(futs))

    def close(self) -> None:
        if self._own_client:
            self.client.close()
            if self._cluster is not None:
                self._cluster.close()
