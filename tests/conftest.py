"""Shared fixtures: the bundled problems folder and small scenario builders."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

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
