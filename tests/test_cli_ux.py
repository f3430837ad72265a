"""The command line behaves the same way everywhere: help, --quiet, examples that run, signs, labels, synopsis."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest

from rpoplan.cli import SUBCOMMANDS, main, subcommand_parser

from conftest import PROBLEMS, ROOT

NUMEX = str(PROBLEMS / "dannemiller-numerical-example.toml")
RBAR = str(PROBLEMS / "glideslope-rbar-cygnus.toml")


def test_no_command_prints_help_and_exits_2(capsys):
    assert main([]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and "usage: rpoplan" in cap.err
    for name in SUBCOMMANDS:
        assert name in cap.err


# One cheap successful run of every command that has --quiet.
QUIET_RUNS = {
    "solve": [NUMEX],
    "verify": [NUMEX],
    "glideslope": [RBAR, "--steps", "100"],
    "compare": [NUMEX, "--solver", "CLARABEL"],
    "sweep": [str(PROBLEMS / "dannemiller-dispersed.toml"), "-n", "300"],
    "covariance": [str(PROBLEMS / "dannemiller-lincov.toml")],
}


@pytest.mark.parametrize("cmd", sorted(QUIET_RUNS))
def test_quiet_means_the_same_for_every_command(cmd, capsys, tmp_path):
    assert set(QUIET_RUNS) == {n for n in SUBCOMMANDS if "--quiet" in subcommand_parser(n)[0]._option_string_actions}
    args = [cmd, *QUIET_RUNS[cmd]]
    plot = ["--plot", str(tmp_path / "f.png")]
    assert main([*args, "--quiet", *plot]) == 0
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err == "", (cap.out[-500:], cap.err[-500:])
    assert (tmp_path / "f.png").stat().st_size > 0
    assert main([*args, "-q", "--json"]) == 0
    cap = capsys.readouterr()
    json.loads(cap.out)  # --json still prints its document
    assert cap.err == ""


def _examples(cmd: str) -> list[list[str]]:
    p, _ = subcommand_parser(cmd)
    lines = [ln.strip() for ln in (p.epilog or "").splitlines() if ln.strip().startswith(f"rpoplan {cmd} ")]
    return [shlex.split(ln)[1:] for ln in lines]


def test_compare_examples_in_the_help_exit_0(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)  # the examples name problems/... relative to a clone
    examples = _examples("compare")
    assert len(examples) >= 3
    for argv in examples:
        argv = [str(tmp_path / a) if a.endswith(".png") else a for a in argv]
        assert main(argv) == 0, argv
        capsys.readouterr()


def test_skipped_backends_are_not_failures(capsys):
    rc = main(["compare", RBAR, "--steps", "100", "--solver", "CLARABEL", "--solver", "qpsolvers:quadprog"])
    out = capsys.readouterr().out
    assert rc == 0
    head, _, tail = out.partition("skipped (not run on purpose; not failures):")
    assert "qpsolvers:quadprog" in tail and "disagreements and failures" not in out
    assert "1 of 1 back-ends agree" in head and "(1 skipped)" in head


@pytest.mark.parametrize("typed,meant", [("vx", "xdot"), ("vz", "zdot"), ("x_dot", "xdot"), ("az", "zddot"),
                                         ("elev", "elevation")])
def test_suggestions_know_the_aliases_users_type(typed, meant, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(Path(NUMEX).read_text().replace("zdot = 0.0", f"{typed} = 0.0", 1))
    assert main(["solve", str(bad)]) == 2
    assert f"did you mean '{meant}'" in capsys.readouterr().err


def test_dv_saving_has_one_sign_in_json_and_text(capsys):
    assert main(["glideslope", RBAR, "--steps", "100", "--json"]) == 0
    saving = json.loads(capsys.readouterr().out)["dv_saving_of_optimal"]
    assert main(["glideslope", RBAR, "--steps", "100"]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if "saving" in ln)
    printed = float(re.search(r"([+-]\d+\.\d+) %", line).group(1))
    assert printed == pytest.approx(100 * saving, abs=0.006) and (printed > 0) == (saving > 0)


def test_no_negative_zero_in_tables_and_reports(capsys, tmp_path):
    for argv in (["verify", NUMEX], ["verify", NUMEX, "--iterate"], ["solve", NUMEX],
                 ["glideslope", str(PROBLEMS / "glideslope-vbar-shuttle.toml"), "--steps", "100", "--simulate"],
                 ["sweep", str(PROBLEMS / "dannemiller-dispersed.toml"), "-n", "300"]):
        assert main(argv) == 0
        out = capsys.readouterr().out
        assert not re.search(r"-0\.0+(?![0-9])", out), argv
    for ext in (".md", ".html"):
        assert main(["solve", NUMEX, "--quiet", "--report", str(tmp_path / f"r{ext}")]) == 0
        assert not re.search(r"-0\.0+(?![0-9])(?!e)", (tmp_path / f"r{ext}").read_text())


def test_terminal_error_label_says_what_it_measures(capsys):
    assert main(["verify", NUMEX]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("terminal state"))
    assert "two-body truth minus CW prediction" in line and "position" in line and "velocity" in line
    assert "|Δr| = 1374 ft" in line  # the paper case's miss, 1362 ft in z (docs/verification.md)


# --------------------------------------------------------------------------- README synopsis
def _synopsis() -> dict[str, str]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Command line\n\n```\n(.*?)```", text, re.S).group(1)
    out, cur = {}, None
    for ln in block.splitlines():
        m = re.match(r"rpoplan (\w+)", ln)
        if m:
            cur = m.group(1)
            out[cur] = ln
        elif cur and ln.startswith(" "):
            out[cur] += " " + ln.strip()
    return out


def test_readme_synopsis_lists_every_flag_with_its_choices():
    syn = _synopsis()
    assert set(syn) == set(SUBCOMMANDS)
    for name in SUBCOMMANDS:
        parser, _ = subcommand_parser(name)
        longs = {o for a in parser._actions for o in a.option_strings if o.startswith("--") and o != "--help"}
        shown = set(re.findall(r"--[a-z][a-z-]*", syn[name]))
        assert shown == longs, (name, sorted(longs - shown), sorted(shown - longs))
        for a in parser._actions:
            if a.choices and a.option_strings:
                m = re.search(re.escape(a.option_strings[-1]) + r" ([\w|-]+)", syn[name])
                assert m and m.group(1).split("|") == list(a.choices), (name, a.option_strings)
