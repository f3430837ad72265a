"""Progress bars for long runs (sweeps, closed-loop simulations, solver comparisons).

tqdm when installed (a dependency of rpoplan), else one rewritten stderr line;
silent when stderr is not a terminal.
"""

from __future__ import annotations

import sys
import time

__all__ = ["make_progress"]


class _Null:
    def update(self, done: int) -> None:
        pass

    def close(self) -> None:
        pass


class _Callback:
    def __init__(self, fn, total: int):
        self.fn, self.total = fn, total

    def update(self, done: int) -> None:
        self.fn(done, self.total)

    def close(self) -> None:
        pass


class _Tqdm:
    def __init__(self, tqdm, total: int, desc: str, unit: str):
        # k/M prefixes only for large counts (10.0/10.0 back-ends reads badly).
        self.bar = tqdm(total=total, desc=desc, unit=unit, unit_scale=total >= 10_000, file=sys.stderr,
                        dynamic_ncols=True)
        self.done = 0

    def update(self, done: int) -> None:
        self.bar.update(done - self.done)
        self.done = done

    def close(self) -> None:
        self.bar.close()


class _Line:
    """``desc: 41% 410000/1000000 samples, 2.1e+06 samples/s`` rewritten in place, at most 10 times a second."""

    def __init__(self, total: int, desc: str, unit: str):
        self.total, self.desc, self.unit = total, desc, unit
        self.t0 = self.last = time.perf_counter()

    def update(self, done: int) -> None:
        now = time.perf_counter()
        if now - self.last < 0.1 and done < self.total:
            return
        self.last = now
        rate = done / max(now - self.t0, 1e-9)
        pct = 100.0 * done / self.total if self.total else 100.0
        sys.stderr.write(f"\r{self.desc}: {pct:3.0f}% {done}/{self.total} {self.unit}s, {rate:.3g} {self.unit}s/s")
        sys.stderr.flush()

    def close(self) -> None:
        sys.stderr.write("\n")
        sys.stderr.flush()


def make_progress(progress, total: int, desc: str = "sweep", unit: str = "sample"):
    """A progress reporter with ``update(done)`` and ``close()``.

    Parameters
    ----------
    progress : bool or callable
        False/None: none.  True: a bar on stderr if stderr is a terminal
        (tqdm if installed, else a plain line).  A callable is called as
        ``progress(done, total)`` after every step; it may raise
        KeyboardInterrupt to stop the run.
    total : int
        Steps in all (samples, simulated seconds, back-ends).
    """
    if callable(progress):
        return _Callback(progress, total)
    if not progress:
        return _Null()
    isatty = getattr(sys.stderr, "isatty", None)
    if not (isatty and isatty()):
        return _Null()
    try:
        from tqdm import tqdm
    except ImportError:
        return _Line(total, desc, unit)
    return _Tqdm(tqdm, total, desc, unit)
