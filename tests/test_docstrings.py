"""The public surface is documented: numpydoc Returns and Parameters sections, and a docstring per class.

"Public" is a name in the ``__all__`` of one of the packages below, and a
public method (not a property, not a dunder; class and static methods too)
of a public class, defined in rpoplan itself rather than inherited from a
library base such as ``dict`` or ``MutableMapping``.  A
function that returns something (its return annotation is not ``None``)
needs a ``Returns`` section with at least one entry (``Yields`` for a
generator); a function with parameters needs a ``Parameters`` section that
names each of them; a class needs a docstring of its own (not the
signature ``@dataclass`` writes when there is none).  Decorated functions
(``functools.cache``) are checked through ``__wrapped__``.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re
import types

import pytest

PACKAGES = (
    "rpoplan", "rpoplan.dynamics", "rpoplan.scenario", "rpoplan.assembly", "rpoplan.plans", "rpoplan.backends",
    "rpoplan.exact", "rpoplan.convex", "rpoplan.glideslope", "rpoplan.lincov", "rpoplan.solvers", "rpoplan.verify",
    "rpoplan.sweep", "rpoplan.safety", "rpoplan.orbits", "rpoplan.export", "rpoplan.cli", "rpoplan.reference",
    "rpoplan.plotting", "rpoplan.report",
)

# A numpydoc section header, then its first entry: a line that is neither blank nor indented.
_SECTION = r"^{name}\n{rule}\n(?=\S)"


def _section(doc: str, name: str) -> bool:
    return re.search(_SECTION.format(name=name, rule="-" * len(name)), doc, re.M) is not None


def _documented_parameters(doc: str) -> set[str]:
    """Names in the Parameters section: its unindented lines, ``a, b : type`` or ``a, b``."""
    lines = doc.splitlines()
    try:
        i = next(k for k in range(len(lines) - 1) if lines[k] == "Parameters" and lines[k + 1] == "-" * 10) + 2
    except StopIteration:
        return set()
    names: set[str] = set()
    for k in range(i, len(lines)):
        line = lines[k]
        if k + 1 < len(lines) and lines[k + 1] and set(lines[k + 1]) == {"-"} and line and not line[0].isspace():
            break  # the next section's header
        if line and not line[0].isspace():
            names.update(n.strip().lstrip("*") for n in line.split(" : ")[0].split(","))
    return names


def _returns_nothing(fn) -> bool:
    ann = inspect.signature(fn).return_annotation
    return ann is None or ann == "None"


def function_problems(fn) -> list[str]:
    """What the docstring of public function ``fn`` lacks (empty when it is complete)."""
    doc = inspect.getdoc(fn) or ""
    out = []
    if not doc:
        return ["no docstring"]
    if not _returns_nothing(fn):
        if inspect.isgeneratorfunction(fn):
            if not (_section(doc, "Yields") or _section(doc, "Returns")):
                out.append("no Yields section")
        elif not _section(doc, "Returns"):
            out.append("no Returns section")
    params = [p for p in inspect.signature(fn).parameters.values() if p.name not in ("self", "cls")]
    if params and not _section(doc, "Parameters"):
        out.append("no Parameters section")
    elif params:
        missing = [p.name for p in params if p.name not in _documented_parameters(doc)]
        if missing:
            out.append(f"Parameters does not name {', '.join(missing)}")
    return out


def class_problems(cls) -> list[str]:
    """What public class ``cls`` lacks: a docstring of its own."""
    own = cls.__dict__.get("__doc__")
    if not own or not own.strip():
        return ["no docstring"]
    if dataclasses.is_dataclass(cls) and own.startswith(f"{cls.__name__}("):
        return ["no docstring (only the signature @dataclass writes)"]
    return []


def public_objects(modules) -> list[tuple[str, str, object]]:
    """(package, name, object) of every public name, decorated functions unwrapped."""
    out = []
    for mod in modules:
        for name in mod.__all__:
            obj = getattr(mod, name)
            if not inspect.isclass(obj) and callable(obj):
                obj = inspect.unwrap(obj)
            out.append((mod.__name__, name, obj))
    return out


def public_methods(cls) -> list[tuple[str, object]]:
    """(name, function) of each public method of ``cls`` that rpoplan defines, the overriding one first.

    Walks the method resolution order so that a method inherited from an
    rpoplan base is seen; a base outside rpoplan (``dict``, ``Enum``,
    ``MutableMapping``) contributes nothing.  Properties and cached
    properties are attributes, skipped; class and static methods are
    checked through their function.
    """
    out, names = [], set()
    for base in cls.__mro__:
        if not base.__module__.startswith("rpoplan"):
            continue
        for name, attr in vars(base).items():
            if name.startswith("_") or name in names:
                continue
            names.add(name)
            if isinstance(attr, (staticmethod, classmethod)):
                attr = attr.__func__
            if not inspect.isfunction(attr):
                continue  # a property, a cached property, a class attribute
            attr = inspect.unwrap(attr)
            if attr.__module__.startswith("rpoplan"):
                out.append((name, attr))
    return out


def offenders(modules) -> list[str]:
    """One line per public function, method or class whose documentation is incomplete, each object once."""
    seen, out = set(), []
    for pkg, name, obj in public_objects(modules):
        if inspect.isclass(obj) and obj.__module__.startswith("rpoplan"):
            for method_name, fn in public_methods(obj):
                key = (fn.__module__, fn.__qualname__)
                problems = function_problems(fn)
                if problems and key not in seen:
                    seen.add(key)
                    out.append(f"{pkg}.{name}.{method_name} ({fn.__module__}): {', '.join(problems)}")
        if inspect.isclass(obj):
            problems = class_problems(obj)
        elif inspect.isfunction(obj):
            problems = function_problems(obj)
        else:
            continue
        key = (obj.__module__, obj.__qualname__)
        if problems and key not in seen:
            seen.add(key)
            out.append(f"{pkg}.{name} ({obj.__module__}): {', '.join(problems)}")
    return out


@pytest.fixture(scope="module")
def packages():
    return [importlib.import_module(m) for m in PACKAGES]


def test_public_functions_and_classes_are_documented(packages):
    bad = offenders(packages)
    assert not bad, f"{len(bad)} public name(s) without a complete numpydoc docstring:\n" + "\n".join(bad)


def test_the_check_covers_every_package(packages):
    # Each package exports something, and the check sees the functions behind lazy and cached names
    # (183 distinct public functions and 205 public methods when this test was last extended).
    functions = {(o.__module__, o.__qualname__) for _, _, o in public_objects(packages) if inspect.isfunction(o)}
    methods = {(f.__module__, f.__qualname__) for _, _, o in public_objects(packages)
               if inspect.isclass(o) and o.__module__.startswith("rpoplan") for _, f in public_methods(o)}
    assert all(mod.__all__ for mod in packages)
    assert len(functions) >= 150
    assert len(methods) >= 180


def test_every_public_module_is_listed():
    import pkgutil

    import rpoplan

    public = {f"rpoplan.{m.name}" for m in pkgutil.iter_modules(rpoplan.__path__) if not m.name.startswith("_")}
    assert public <= set(PACKAGES), f"not in PACKAGES: {sorted(public - set(PACKAGES))}"


def _fake_module():
    """A package with every kind of defect the check must catch, and one complete function."""
    m = types.ModuleType("fake")

    def no_returns(x: float) -> float:
        """Twice x.

        Parameters
        ----------
        x : float
        """
        return 2 * x

    def empty_returns(x: float) -> float:
        """Twice x.

        Parameters
        ----------
        x : float

        Returns
        -------
        """
        return 2 * x

    def no_parameters(x: float) -> None:
        """Does nothing with x."""

    def complete(x: float) -> float:
        """Twice x.

        Parameters
        ----------
        x : float
            A length, m.

        Returns
        -------
        y : float
            2x, m.
        """
        return 2 * x

    def no_doc():
        return 1

    def one_of_two(x: float, *, scale: float = 1.0) -> None:
        """Nothing.

        Parameters
        ----------
        x : float

        Raises
        ------
        scale
            (a name in another section does not count)
        """

    @dataclasses.dataclass
    class Bare:
        a: int

    class Plain:
        pass

    import functools

    @functools.cache
    def cached(x: int) -> int:
        """x, cached.

        Parameters
        ----------
        x : int
        """
        return x

    class Base:
        """An rpoplan-style base whose public method a subclass inherits."""

        def inherited(self) -> int:
            """One, undocumented."""
            return 1

    class WithMethods(Base, dict):
        """Methods: defective ones the check must catch, and what it must skip."""

        def bare(self, x: float) -> float:
            """Twice x, no sections."""
            return 2 * x

        @classmethod
        def build(cls) -> "WithMethods":
            """A new one, no Returns."""
            return cls()

        @staticmethod
        def helper(x: float) -> None:
            """Nothing, no Parameters."""

        def fine(self, x: float) -> float:
            """Twice x.

            Parameters
            ----------
            x : float
                A length, m.

            Returns
            -------
            y : float
                2x, m.
            """
            return 2 * x

        @property
        def size(self) -> int:
            """A property: documented as an attribute."""
            return 0

        def __len__(self) -> int:
            return 0

        def _private(self) -> int:
            return 0

    for c in (Base, WithMethods):  # defined "in rpoplan": their methods are checked
        c.__module__ = "rpoplan.fake"
        for attr in vars(c).values():
            fn = getattr(attr, "__func__", attr)
            if inspect.isfunction(fn):
                fn.__module__ = "rpoplan.fake"

    items = (no_returns, empty_returns, no_parameters, complete, no_doc, one_of_two, Bare, Plain, cached,
             WithMethods)
    for f in items:
        setattr(m, f.__name__, f)
    m.__all__ = [f.__name__ for f in items]
    return m


def test_the_check_catches_each_defect():
    bad = "\n".join(offenders([_fake_module()]))
    assert "fake.no_returns" in bad and "no Returns section" in bad
    assert "fake.empty_returns" in bad
    assert "fake.no_parameters" in bad and "no Parameters section" in bad
    assert "fake.no_doc" in bad
    assert "fake.one_of_two (" in bad and "does not name scale" in bad
    assert "fake.Bare" in bad and "@dataclass" in bad
    assert "fake.Plain" in bad
    assert "fake.cached" in bad  # through functools.cache
    assert "fake.complete" not in bad
    assert "fake.WithMethods.bare (" in bad and "fake.WithMethods.build (" in bad
    assert "fake.WithMethods.helper (" in bad
    assert "fake.WithMethods.inherited (" in bad  # from an rpoplan base
    for skipped in ("fine", "size", "__len__", "_private", "keys", "update"):  # complete, property, dunder,
        assert f"fake.WithMethods.{skipped} (" not in bad  # private, and dict's own
    assert "fake.WithMethods (" not in bad
    assert len(bad.splitlines()) == 12
