"""Shared fixtures: the bundled problems folder and small scenario builders."""

from __future__ import annotations

import copy
from pathlib import Path

import os

import pytest
from hypothesis import settings

# CI (.ci/run sets HYPOTHESIS_PROFILE=ci) draws the same examples every run, so a red CI is a real, replayable
# failure; a developer's run explores new examples each time and keeps the failures it finds in .hypothesis/.
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"


@pytest.fixture
def problems_dir() -> Path:
    return PROBLEMS


def numerical_example_dict() -> dict:
    """The Dannemiller numerical example as a TOML-like dict (the bundled file, parsed)."""
    import tomllib

    with (PROBLEMS / "dannemiller-numerical-example.toml").open("rb") as fh:
        return tomllib.load(fh)


@pytest.fixture
def numex() -> dict:
    return copy.deepcopy(numerical_example_dict())
