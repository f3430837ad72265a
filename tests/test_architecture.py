"""The import layers of docs/architecture.md hold in the code: nothing imports a layer above its own, no cycles.

An import is an import statement or a module named as a string for a lazy import: a table given to
:func:`rpoplan._lazy.lazy_getattr` and an ``importlib.import_module`` call (a literal, or a table the
call indexes).  Every module is assigned to a layer explicitly and has its line in the document.
"""

from __future__ import annotations

import ast
import functools
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
DOC = (ROOT / "docs" / "architecture.md").read_text()


def _block(name: str) -> list[str]:
    m = re.search(rf"<!-- {name}:.*?-->\s*```text\n(.*?)```\s*<!-- /{name} -->", DOC, re.S)
    assert m, f"docs/architecture.md has no {name} block"
    return [ln.split() for ln in m.group(1).strip().splitlines()]


LAYERS = [(row[0], row[1:]) for row in _block("layers")]
UPWARD = {(row[0], row[2]) for row in _block("upward")}


def _modules() -> dict[str, Path]:
    out = {}
    for f in sorted((SRC / "rpoplan").rglob("*.py")):
        parts = f.relative_to(SRC).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = f
    return out


MODULES = _modules()


def _covers(entry: str, mod: str) -> bool:
    # A listed package holds its submodules, except the root, whose entry is its __init__ alone:
    # a module directly in rpoplan is in a layer only when the document lists it.
    return mod == entry or (entry != "rpoplan" and mod.startswith(entry + "."))


def _find_layer(mod: str) -> tuple[int, str] | None:
    best = None
    for i, (_, entries) in enumerate(LAYERS):
        for p in entries:
            if _covers(p, mod) and (best is None or len(p) > len(best[1])):
                best = (i, p)
    return best


def _layer(mod: str) -> tuple[int, str]:
    best = _find_layer(mod)
    assert best is not None, f"{mod} is in no layer of docs/architecture.md"
    return best


def _package(mod: str) -> str:
    return mod if MODULES.get(mod, Path()).name == "__init__.py" else mod.rpartition(".")[0]


def _resolve(mod: str, is_pkg: bool, node: ast.ImportFrom) -> list[str]:
    pkg = mod.split(".") if is_pkg else mod.split(".")[:-1]
    if node.level:
        base = ".".join(pkg[: len(pkg) - (node.level - 1)])
        target = f"{base}.{node.module}" if node.module else base
    else:
        target = node.module or ""
    # `from pkg import name` may import a submodule `pkg.name`.
    subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in MODULES]
    return subs or [target]


def _import_nodes(tree: ast.AST, top_level_only: bool) -> list[ast.AST]:
    """Import statements; with ``top_level_only``, those that run when the module is imported
    (not inside functions, not under ``if TYPE_CHECKING``)."""
    out = []

    def walk(node):
        for child in ast.iter_child_nodes(node):
            if top_level_only and isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                continue
            if top_level_only and isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                continue
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                out.append(child)
            walk(child)

    walk(tree)
    return out


# ------------------------------------------------------------------ modules named as strings (lazy imports)


def _callee(call: ast.Call) -> str:
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""


def _tables(tree: ast.Module) -> dict[str, ast.expr]:
    """The values bound to names at module level and in class bodies (``_LAZY = {...}``, ``_WHERE = {...}``)."""
    out: dict[str, ast.expr] = {}
    bodies = [tree.body] + [n.body for n in ast.walk(tree) if isinstance(n, ast.ClassDef)]
    for body in bodies:
        for st in body:
            if isinstance(st, ast.Assign):
                for t in st.targets:
                    if isinstance(t, ast.Name):
                        out[t.id] = st.value
            elif isinstance(st, ast.AnnAssign) and isinstance(st.target, ast.Name) and st.value is not None:
                out[st.target.id] = st.value
    return out


def _table(node: ast.expr, tables: dict[str, ast.expr]) -> ast.expr | None:
    """The table an expression names: ``_LAZY``, ``self._WHERE[key]``, ``SUBCOMMANDS[name][0]``."""
    for _ in range(10):
        if isinstance(node, ast.Subscript):
            node = node.value
        elif isinstance(node, (ast.Name, ast.Attribute)):
            key = node.id if isinstance(node, ast.Name) else node.attr
            if key not in tables:
                return None
            node = tables[key]
        else:
            return node
    return None


def _entries(node: ast.expr, tables: dict[str, ast.expr]) -> list[tuple[str, str]] | None:
    """The (name, module) pairs of a lazy_getattr table: a dict literal with ``**`` spreads and
    ``dict.fromkeys(names, module)``; None when the table is written some other way."""
    node = _table(node, tables)
    if isinstance(node, ast.Dict):
        out = []
        for k, v in zip(node.keys, node.values):
            if k is None:
                sub = _entries(v, tables)
                if sub is None:
                    return None
                out += sub
            elif isinstance(k, ast.Constant) and isinstance(v, ast.Constant) and isinstance(v.value, str):
                out.append((k.value, v.value))
            else:
                return None
        return out
    if isinstance(node, ast.Call) and _callee(node) == "fromkeys" and len(node.args) == 2:
        keys, value = _table(node.args[0], tables), node.args[1]
        if isinstance(keys, (ast.Tuple, ast.List)) and isinstance(value, ast.Constant):
            if all(isinstance(k, ast.Constant) for k in keys.elts):
                return [(k.value, value.value) for k in keys.elts]
    return None


def _package_arg(mod: str, node: ast.expr | None) -> str | None:
    if node is None:
        return None
    if isinstance(node, ast.Name) and node.id in ("__name__", "__package__"):
        return mod if node.id == "__name__" else _package(mod)
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    return None


def _module_like(s: object) -> bool:
    return isinstance(s, str) and bool(re.fullmatch(r"\.+[\w.]*|rpoplan(\.\w+)*", s))


class _Lazy(NamedTuple):
    targets: frozenset[str]  # every module named for a lazy import
    names: dict[str, str]  # a lazy_getattr table's name → the module it is imported from
    unreadable: tuple[str, ...]  # calls the test cannot read (which fail)


@functools.cache
def _string_imports(mod: str) -> _Lazy:
    """The modules ``mod`` names as strings for lazy imports."""
    tree = ast.parse(MODULES[mod].read_text())
    tables = _tables(tree)
    targets, names, unreadable = set(), {}, []

    def resolve(name: str, package: str | None, where: ast.AST) -> str | None:
        try:
            target = importlib.util.resolve_name(name, package)
        except (ImportError, ValueError):
            unreadable.append(f"{mod}:{where.lineno} names {name!r} relative to an unknown package")
            return None
        targets.add(target)
        return target

    for call in (n for n in ast.walk(tree) if isinstance(n, ast.Call)):
        name = _callee(call)
        if name == "lazy_getattr":
            package = _package_arg(mod, call.args[0] if call.args else None)
            entries = _entries(call.args[1], tables) if len(call.args) == 2 else None
            if package is None or entries is None:
                unreadable.append(f"{mod}:{call.lineno} {ast.unparse(call)}: its arguments are not a package name and a literal table")
                continue
            for attr, where in entries:
                # lazy_getattr's "." is the package's submodule of that name, as in `from . import attr`.
                if target := resolve(f".{attr}" if where == "." else where, package, call):
                    names[attr] = target
        elif name == "import_module" and call.args:
            package = _package_arg(mod, call.args[1] if len(call.args) > 1 else
                                   next((k.value for k in call.keywords if k.arg == "package"), None))
            arg = call.args[0]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                resolve(arg.value, package, call)
                continue
            table = _table(arg, tables)
            found = [n.value for n in ast.walk(table) if isinstance(n, ast.Constant) and _module_like(n.value)] \
                if isinstance(table, (ast.Dict, ast.Tuple, ast.List, ast.Set)) else []
            if not found:
                unreadable.append(f"{mod}:{call.lineno} import_module({ast.unparse(arg)}) names no table of modules")
            for n in found:
                resolve(n, package, call)
    ours = frozenset(t for t in targets if t == "rpoplan" or t.startswith("rpoplan."))
    return _Lazy(ours, names, tuple(unreadable))


def _imports(mod: str, path: Path, top_level_only: bool) -> set[str]:
    is_pkg = path.name == "__init__.py"
    out = set()
    for n in _import_nodes(ast.parse(path.read_text()), top_level_only):
        if isinstance(n, ast.ImportFrom):
            targets = _resolve(mod, is_pkg, n)
            out.update(targets)
            # `from pkg import name` of a lazy name imports the module it comes from, then and there.
            out.update(_string_imports(t).names[a.name] for t in targets if t in MODULES
                       for a in n.names if a.name in _string_imports(t).names)
        else:
            out.update(a.name for a in n.names)
    # A package's lazy table counts everywhere: a name read while it is imported runs the import then.
    out |= _string_imports(mod).targets
    return {t for t in out if t == "rpoplan" or t.startswith("rpoplan.")}


# ------------------------------------------------------------------ the tests


def test_every_module_is_in_a_layer():
    unlisted = [m for m in MODULES if _find_layer(m) is None]
    assert not unlisted, f"modules in no layer of docs/architecture.md: {', '.join(unlisted)}"


def test_every_lazy_import_is_readable():
    # A lazy import the test cannot read would escape the layer and cycle checks.
    # rpoplan._lazy is the mechanism: the modules it imports are its callers' tables.
    bad = [u for m in MODULES if m != "rpoplan._lazy" for u in _string_imports(m).unreadable]
    assert not bad, "\n".join(bad)
    assert sum(len(_string_imports(m).targets) for m in MODULES) >= 30  # the tables were read, not skipped


def test_every_imported_module_exists():
    missing = sorted(f"{m} imports {t}" for m, p in MODULES.items() for t in _imports(m, p, False) if t not in MODULES)
    assert not missing, "\n".join(missing)


def test_no_module_imports_a_layer_above_its_own_or_a_peer_method():
    bad = []
    for mod, path in MODULES.items():
        me, my_prefix = _layer(mod)
        if LAYERS[me][0] == "top":
            continue  # the curated public surface re-exports every layer
        for t in _imports(mod, path, top_level_only=False):
            other, prefix = _layer(t)
            upward = other > me
            peer = other == me and LAYERS[me][0] != "base" and prefix != my_prefix
            if (upward or peer) and (mod, prefix) not in UPWARD:
                bad.append(f"{mod} ({LAYERS[me][0]}) imports {t} ({LAYERS[other][0]})")
    assert not bad, "\n".join(bad)


def test_no_import_cycles():
    graph = {m: {t for t in _imports(m, p, top_level_only=True) if t in MODULES and t != m} for m, p in MODULES.items()}
    # A module importing its own package's __init__ is the import system's, not a cycle of ours.
    for m in graph:
        graph[m] = {t for t in graph[m] if not m.startswith(t + ".")}
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(m, stack):
        state[m] = 1
        stack.append(m)
        for t in sorted(graph[m]):
            if state.get(t) == 1:
                cycle.extend(stack[stack.index(t):] + [t])
                return True
            if state.get(t) is None and visit(t, stack):
                return True
        stack.pop()
        state[m] = 2
        return False

    for m in sorted(graph):
        if state.get(m) is None and visit(m, []):
            break
    assert not cycle, " -> ".join(cycle)


def test_the_document_lists_every_package():
    packages = {m for m in MODULES if (SRC / Path(*m.split("."))).is_dir()}
    listed = {p for _, prefixes in LAYERS for p in prefixes}
    assert packages <= listed, packages - listed


def _module_lines() -> dict[str, str]:
    """Module → the layer whose section of "The layers, one line per module" names it on a line of its own."""
    section = DOC.split("\n## The layers, one line per module\n", 1)
    assert len(section) == 2, "docs/architecture.md has no section 'The layers, one line per module'"
    out, layer = {}, None
    for line in section[1].split("\n## ", 1)[0].splitlines():
        if line.startswith("### "):
            layer = line[4:].split()[0].strip("*")
        elif m := re.match(r"- `(rpoplan[\w.]*)` — \S", line):
            assert m.group(1) not in out, f"docs/architecture.md names {m.group(1)} twice"
            out[m.group(1)] = layer
    return out


def test_the_document_has_one_line_per_module_in_its_layer():
    named = _module_lines()
    unnamed = sorted(set(MODULES) - set(named))
    stale = sorted(set(named) - set(MODULES))
    misplaced = sorted(f"{m} (under {named[m]}, in {LAYERS[_layer(m)[0]][0]})" for m in set(named) & set(MODULES)
                       if _find_layer(m) and LAYERS[_layer(m)[0]][0] != named[m])
    assert not unnamed, f"modules without their line in docs/architecture.md: {', '.join(unnamed)}"
    assert not stale, f"docs/architecture.md names modules that are not there: {', '.join(stale)}"
    assert not misplaced, f"docs/architecture.md names modules under another layer: {', '.join(misplaced)}"


# Modules that are Clohessy–Wiltshire results by nature (the Zanetti & Clark laws and the verification's
# simulations of them) and the dynamics layer itself may use the CW functions; the root package re-exports them.
# Everything else goes through the model seam (RelativeModel); the scenario names only the model class, to build
# a circular target's model, never the closed forms.
CW_ALLOWED = ("rpoplan.dynamics", "rpoplan.glideslope", "rpoplan.verify._glideslope_sim", "rpoplan.verify._glideslope_mc")
CW_NAMES = {"cw_stm", "pva", "system_matrix", "CWModel"}
CW_CLASS_USERS = {"rpoplan.scenario._objects": {"CWModel"}}


def test_nothing_above_the_model_seam_uses_the_cw_functions():
    bad = []
    for mod, path in MODULES.items():
        if mod == "rpoplan" or any(mod == p or mod.startswith(p + ".") for p in CW_ALLOWED):
            continue
        for n in _import_nodes(ast.parse(path.read_text()), top_level_only=False):
            if isinstance(n, ast.ImportFrom) and _resolve(mod, path.name == "__init__.py", n)[0].startswith(
                    "rpoplan.dynamics"):
                used = {a.name for a in n.names} & CW_NAMES - CW_CLASS_USERS.get(mod, set())
                if used:
                    bad.append(f"{mod} imports {sorted(used)} from the dynamics")
    assert not bad, "\n".join(bad)


def _fresh(code: str) -> str:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True,
                          text=True).stdout


# The exact-targeting path that ``import rpoplan`` loads; every other public subpackage or module loads on first use.
EAGER = {"assembly", "dynamics", "exact", "orbits", "plans", "safety", "scenario"}
PUBLIC = sorted(f.stem if f.suffix else f.name for f in (SRC / "rpoplan").iterdir()
                if not f.name.startswith("_") and (f.suffix == ".py" or (f / "__init__.py").is_file()))


def test_every_public_subpackage_is_an_attribute_of_rpoplan_and_the_heavy_ones_load_on_first_use():
    out = _fresh(
        "import sys, rpoplan\n"
        f"names = {PUBLIC!r}\n"
        "print(' '.join(n for n in names if 'rpoplan.' + n in sys.modules))\n"
        "for n in names:\n"
        "    assert getattr(rpoplan, n) is sys.modules['rpoplan.' + n], n\n")
    loaded = set(out.split())
    assert loaded <= EAGER, f"import rpoplan imports {sorted(loaded - EAGER)}"
    assert set(PUBLIC) - EAGER, "no subpackage left to load on first use"
