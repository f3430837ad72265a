"""A sweep stopped by a real signal, or by a worker killed with SIGKILL, in a real `rpoplan sweep` process.

Each test starts the command in a subprocess (through a wrapper that reports
every progress update on stderr, so the signal is sent once the sweep is
running, past the probe), sends the signal, and checks what is left on disk:
the previous output untouched, a complete, marked partial file holding exactly
the samples 0 … n_done − 1, no temporary file, no worker left running.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import PROBLEMS, ROOT

from rpoplan.sweep import BLOCK

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="POSIX signals and /proc")

DISPERSED = str(PROBLEMS / "dannemiller-dispersed.toml")
PREVIOUS = b"the previous result, which must survive"

# `rpoplan sweep` with every progress update also written to stderr as "@@ done".
_WRAPPER = r"""
import sys
from rpoplan.sweep import _runner
inner = _runner.make_progress
class Tell:
    def __init__(self, bar): self.bar = bar
    def update(self, done):
        self.bar.update(done)
        sys.stderr.write(f"@@ {done}\n"); sys.stderr.flush()
    def close(self): self.bar.close()
_runner.make_progress = lambda *a, **k: Tell(inner(*a, **k))
from rpoplan.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _start(args):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    return subprocess.Popen([sys.executable, "-c", _WRAPPER, "sweep", DISPERSED, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=str(ROOT))


def _wait_past(proc, samples: int) -> list[str]:
    """Read stderr until the sweep reports more than ``samples`` done; the lines read."""
    lines = []
    for line in proc.stderr:
        lines.append(line)
        if line.startswith("@@ ") and int(line.split()[1]) > samples:
            return lines
    proc.wait()
    pytest.fail(f"the sweep ended before {samples} samples: {''.join(lines)}")


def _children(pid: int) -> list[int]:
    kids = []
    for tid in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{tid}/children") as fh:
            kids += [int(k) for k in fh.read().split()]
    return kids


def _cmdline(pid: int) -> str:
    with open(f"/proc/{pid}/cmdline", "rb") as fh:
        return fh.read().replace(b"\0", b" ").decode()


def _gone(pid: int, timeout: float = 10.0) -> bool:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        try:
            with open(f"/proc/{pid}/stat") as fh:
                if fh.read().split(") ")[-1].startswith("Z"):  # a zombie waiting for init: gone
                    return True
        except FileNotFoundError:
            return True
        time.sleep(0.05)
    return False


def _check_partial(path, n_done: int, n: int, reason: str) -> None:
    """The partial file: marked, loadable, exactly samples 0 … n_done − 1 (drawn again here from the seed)."""
    import rpoplan

    with np.load(path) as f:
        assert not bool(f["complete"]) and str(f["stop_reason"]) == reason and int(f["n_requested"]) == n
        assert f["total_dv"].shape == (n_done,) and f["ok"].all()
        np.testing.assert_array_equal(f["index"], np.arange(n_done))
        sc = rpoplan.load_scenario(DISPERSED)
        disp = sc.extensions["dispersion"]
        for i in (0, n_done // 2, n_done - 1):
            np.testing.assert_array_equal(f["s0"][i], disp.sample(sc.s0, i, i + 1)[0])
        # The last row's Δv is that sample's exact solve (the rows are whole, not torn).
        plan = rpoplan.solve_exact(sc.with_initial_state(f["s0"][-1]))
        np.testing.assert_allclose(f["dv"][-1], plan.components, rtol=1e-9, atol=1e-9)


N = 400 * BLOCK  # far more than runs before the signal arrives (≈ 0.1 s of work)


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("signame", ["SIGTERM", "SIGHUP", "SIGINT"])
def test_signal_keeps_the_previous_file_and_writes_a_marked_partial(tmp_path, signame, workers):
    out = tmp_path / "out.npz"
    out.write_bytes(PREVIOUS)
    proc = _start(["-n", str(N), "--chunk-size", str(BLOCK), "--workers", str(workers), "--save", str(out)])
    try:
        _wait_past(proc, 4 * BLOCK + BLOCK)  # past the probe: with 2 workers, the pool is running
        kids = [k for k in _children(proc.pid) if "spawn_main" in _cmdline(k)]
        assert len(kids) == (2 if workers == 2 else 0)
        proc.send_signal(getattr(signal, signame))
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 128 + getattr(signal, signame), stderr
    # The statistics of what was done are printed, flagged.
    marker = f"stopped ({signame}): statistics of the first "
    assert marker in stdout, stdout
    n_done = int(stdout.split(marker)[1].split()[0])
    assert 4 * BLOCK < n_done < N and n_done % BLOCK == 0
    assert f"stopped by {signame} after {n_done} of {N} samples" in stderr
    assert "Traceback" not in stderr
    # The previous file untouched, the partial one complete and marked, nothing else left behind.
    assert out.read_bytes() == PREVIOUS
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.npz", "out.partial.npz"]
    _check_partial(tmp_path / "out.partial.npz", n_done, N, signame)
    assert all(_gone(k) for k in kids), "a worker process outlived the sweep"


def test_a_killed_worker_is_a_one_line_error_that_keeps_the_samples_done(tmp_path):
    out = tmp_path / "out.npz"
    out.write_bytes(PREVIOUS)
    proc = _start(["-n", str(N), "--chunk-size", str(BLOCK), "--workers", "2", "--save", str(out), "--json"])
    try:
        _wait_past(proc, 4 * BLOCK + BLOCK)
        kids = [k for k in _children(proc.pid) if "spawn_main" in _cmdline(k)]
        assert len(kids) == 2
        os.kill(kids[0], signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 2
    errors = [ln for ln in stderr.splitlines() if not ln.startswith("@@ ")]
    assert len(errors) == 1 and errors[0].startswith("rpoplan: error: "), stderr
    assert f"(pid {kids[0]}) was killed by SIGKILL" in errors[0]
    assert "out.partial.npz" in errors[0] and "is untouched" in errors[0]
    # The JSON of the samples done, strict, and marked incomplete.
    import json

    d = json.loads(stdout, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    assert d["complete"] is False and d["stop_reason"] == "worker failed" and 0 < d["done"] < N
    assert out.read_bytes() == PREVIOUS
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.npz", "out.partial.npz"]
    _check_partial(tmp_path / "out.partial.npz", d["done"], N, "worker failed")
    assert _gone(kids[1]), "the surviving worker outlived the sweep"


def test_sigterm_leaves_an_existing_parquet_readable_and_untouched(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    out = tmp_path / "out.parquet"
    out.write_bytes(PREVIOUS)
    proc = _start(["-n", str(N), "--chunk-size", str(BLOCK), "--save", str(out), "--quiet"])
    try:
        _wait_past(proc, 4 * BLOCK)
        assert out.read_bytes() == PREVIOUS  # not truncated when the sweep starts
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert out.read_bytes() == PREVIOUS
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.parquet", "out.partial.parquet"]
    t = pq.read_table(tmp_path / "out.partial.parquet")
    meta = pq.read_metadata(tmp_path / "out.partial.parquet").metadata
    assert meta[b"complete"] == b"false" and meta[b"stop_reason"] == b"SIGTERM"
    assert t.num_rows % BLOCK == 0 and t.column("index").to_pylist() == list(range(t.num_rows))
