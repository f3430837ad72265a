"""Work done when first needed: a package's names imported on first use (PEP 562), and the result of a
function kept for the arguments of its last call.

Imports nothing of rpoplan.
"""

from __future__ import annotations

import functools
import importlib
import sys

__all__ = ["lazy_getattr", "remember_last"]


def lazy_getattr(package: str, where: dict[str, str]):
    """A module ``__getattr__`` that imports ``name`` from the relative module ``where[name]`` on first use.

    The value is then kept in the package's namespace, so later lookups are plain attribute reads.
    As in ``from . import name``, an entry ``"."`` (the package itself) names its submodule ``name``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    where : dict
        Name → relative module (``"._dispersion"``, or ``"."`` for the submodule ``name``).

    Returns
    -------
    callable
        ``__getattr__(name)``, raising AttributeError for any other name.
    """

    def __getattr__(name: str):
        mod = where.get(name)
        if mod is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        if mod == ".":
            value = importlib.import_module(f"{package}.{name}")
        else:
            value = getattr(importlib.import_module(mod, package), name)
        setattr(sys.modules[package], name, value)
        return value

    return __getattr__


_SCALARS = (str, int, float, bool)


def remember_last(fn):
    """``fn`` memoised for the arguments of its last call.

    A sweep's re-solves ask for facts of the same constraint tuple (units, elevation rows, the targets'
    scale) thousands of times: the arguments are compared by identity (strings and numbers by value),
    never hashed, and the last ones are held, so an identity cannot be reused while it is remembered.

    Parameters
    ----------
    fn : callable
        A pure function of its positional arguments.

    Returns
    -------
    callable
    """
    last = None

    @functools.wraps(fn)
    def remembered(*args):
        nonlocal last
        hit = last  # one read: another thread may replace it
        if hit is not None and len(hit[0]) == len(args) and all(
                a is b or (type(a) in _SCALARS and a == b) for a, b in zip(hit[0], args)):
            return hit[1]
        value = fn(*args)
        last = (args, value)
        return value

    return remembered
