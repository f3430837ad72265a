"""The import layers of docs/architecture.md hold in the code: nothing imports a layer above its own, no cycles."""

from __future__ import annotations

import ast
import re
from pathlib import Path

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


def _layer(mod: str) -> tuple[int, str]:
    best = None
    for i, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (mod == p or mod.startswith(p + ".")) and (best is None or len(p) > len(best[1])):
                best = (i, p)
    assert best is not None, f"{mod} is in no layer of docs/architecture.md"
    return best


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


def _imports(mod: str, path: Path, top_level_only: bool) -> set[str]:
    is_pkg = path.name == "__init__.py"
    out = set()
    for n in _import_nodes(ast.parse(path.read_text()), top_level_only):
        if isinstance(n, ast.ImportFrom):
            out.update(_resolve(mod, is_pkg, n))
        else:
            out.update(a.name for a in n.names)
    return {t for t in out if t == "rpoplan" or t.startswith("rpoplan.")}


def test_every_module_is_in_a_layer():
    for mod in MODULES:
        _layer(mod)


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


# Modules that are Clohessy–Wiltshire results by nature (the Zanetti & Clark laws) and the dynamics
# layer itself may use the CW functions; everything else goes through the model seam (RelativeModel).
CW_ALLOWED = ("rpoplan.dynamics", "rpoplan.glideslope", "rpoplan.verify._glideslope_sim", "rpoplan.verify._glideslope_mc",
              "rpoplan")
CW_NAMES = {"cw_stm", "pva", "system_matrix", "CWModel", "check_mean_motion"}


def test_nothing_above_the_model_seam_uses_the_cw_functions():
    bad = []
    for mod, path in MODULES.items():
        if mod == "rpoplan" or any(mod == p or mod.startswith(p + ".") for p in CW_ALLOWED[:-1]):
            continue
        for n in _import_nodes(ast.parse(path.read_text()), top_level_only=False):
            if isinstance(n, ast.ImportFrom) and any(_resolve(mod, path.name == "__init__.py", n)[0].startswith(d)
                                                     for d in ("rpoplan.dynamics",)):
                used = {a.name for a in n.names} & (CW_NAMES - {"check_mean_motion"})
                if used and not mod.startswith("rpoplan.scenario"):
                    bad.append(f"{mod} imports {sorted(used)} from the dynamics")
    assert not bad, "\n".join(bad)
