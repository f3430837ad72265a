"""Progress bars: drawn on a terminal (tqdm, else a plain line), silent otherwise, callables called."""

from __future__ import annotations

import io
import sys

import pytest

from rpoplan import _progress


class _TTY(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize("have_tqdm", [True, False])
def test_bar_on_a_terminal(monkeypatch, have_tqdm):
    tty = _TTY()
    monkeypatch.setattr(sys, "stderr", tty)
    if not have_tqdm:
        monkeypatch.setitem(sys.modules, "tqdm", None)  # import fails: the plain line
    bar = _progress.make_progress(True, 10, "compare", unit="back-end")
    for i in range(11):
        bar.update(i)
    bar.close()
    text = tty.getvalue()
    assert "compare" in text and "10/10" in text
    assert "back-end" in text


def test_silent_when_not_a_terminal(capsys):
    bar = _progress.make_progress(True, 5)
    bar.update(5)
    bar.close()
    assert capsys.readouterr().err == ""


def test_callable_gets_done_and_total():
    seen = []
    bar = _progress.make_progress(lambda d, n: seen.append((d, n)), 3)
    for i in (1, 2, 3):
        bar.update(i)
    assert seen == [(1, 3), (2, 3), (3, 3)]
