"""The import rules of DEVELOPERS.md ("Layers"), checked against every module's real imports.

The layer table is read from DEVELOPERS.md itself, so the document and this test cannot drift
apart: each module belongs to one layer and may import, besides the standard library, only
modules of its own or a lower layer and the third-party packages its layer lists. Imports are
read with :mod:`ast` (every ``import`` anywhere in the file, lazy ones inside functions too),
without importing anything.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("findpath_env", "agents", "benchmarks")
#: first-party top-level names: checked by layer, never as third-party packages
FIRST_PARTY = (*PACKAGES, "configs", "tests")


def module_name(path: Path) -> str:
    """``findpath_env/envs/base.py`` -> ``findpath_env.envs.base`` (a package: its ``__init__``)."""
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def source_files() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


MODULES = {module_name(p): p for p in source_files()}


def imports(path: Path) -> set[str]:
    """The modules ``path`` imports: first-party ones as module names (``from pkg import mod``
    is ``pkg.mod`` when that is a module), third-party ones by their top-level name."""
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the importer's package up
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            for alias in node.names:
                found.add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base)
    return found


def layer_table(text: str) -> list[tuple[int, str, list[str], set[str] | None]]:
    """The rows ``(rank, name, module paths, allowed third-party packages or None for any)`` of
    the table under DEVELOPERS.md's "### Layers" heading."""
    section = text.split("### Layers", 1)[1]
    rows = []
    for line in section.splitlines()[1:]:
        if line.startswith("#"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 4 or not cells[0].isdigit():
            continue
        paths = re.findall(r"`([^`]+)`", cells[2])
        packages = re.findall(r"`([^`]+)`", cells[3])
        rows.append((int(cells[0]), cells[1], paths,
                     None if cells[3].startswith("any") else set(packages)))
    return rows


LAYERS = layer_table((ROOT / "DEVELOPERS.md").read_text())


def layer_of(path: Path) -> tuple[int, str, set[str] | None]:
    """The most specific row of :data:`LAYERS` naming ``path`` (a file, or a directory it is in)."""
    rel = path.relative_to(ROOT).as_posix()
    best = None
    for rank, name, paths, allowed in LAYERS:
        for p in paths:
            if rel == p or (p.endswith("/") and rel.startswith(p)):
                if best is None or len(p) > best[0]:
                    best = (len(p), (rank, name, allowed))
    if best is None:
        raise AssertionError(f"{rel} is in no layer of DEVELOPERS.md's 'Layers' table; add it")
    return best[1]


def first_party_owner(name: str) -> Path | None:
    """The source file of the first-party module ``name`` or of its nearest enclosing module."""
    while name:
        if name in MODULES:
            return MODULES[name]
        name = name.rpartition(".")[0]
    return None


def violations(path: Path) -> list[str]:
    """What ``path`` imports against the layer rules, one line each."""
    rank, layer, allowed = layer_of(path)
    me = module_name(path)
    bad = []
    for name in sorted(imports(path)):
        top = name.split(".")[0]
        if top in FIRST_PARTY:
            target = first_party_owner(name)
            if target is None:
                if top in PACKAGES:
                    bad.append(f"{me} imports {name}, which is no module of the repository")
                continue  # configs: data, tests: never imported by the packages (checked below)
            if me.startswith(module_name(target) + ".") or module_name(target) == me:
                continue  # a package's own __init__ runs anyway
            their_rank, their_layer, _ = layer_of(target)
            if their_rank > rank:
                bad.append(f"{me} (layer {rank}, {layer}) imports {name} (layer {their_rank}, "
                           f"{their_layer})")
        elif top in {"tests"}:
            bad.append(f"{me} imports the tests")
        elif top not in sys.stdlib_module_names and allowed is not None and top not in allowed:
            bad.append(f"{me} (layer {rank}, {layer}) imports {top}; its layer allows "
                       f"{sorted(allowed)} besides the standard library")
    return bad


def test_the_layer_table_is_read():
    """Sanity of the parse: the table has its rows, and the environment layers forbid SB3."""
    assert len(LAYERS) >= 5
    ranks = [rank for rank, *_ in LAYERS]
    assert ranks == sorted(ranks)
    rank, _, allowed = layer_of(ROOT / "findpath_env" / "envs" / "base.py")
    assert allowed is not None and "stable_baselines3" not in allowed and "gymnasium" in allowed


@pytest.mark.parametrize("path", source_files(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_imports_follow_the_layers(path):
    assert violations(path) == []


def test_no_import_cycles_in_agents():
    """``agents`` is grouped by job: no module imports, directly or through others, one that
    imports it back (lazy imports count)."""
    graph = {me: {first_party_owner(n) for n in imports(p)} for me, p in MODULES.items()
             if me.startswith("agents")}
    graph = {me: {module_name(t) for t in targets if t is not None and module_name(t) != me
                  and module_name(t).startswith("agents")} for me, targets in graph.items()}
    cycles = []
    for start in graph:
        seen, todo = set(), list(graph[start])
        while todo:
            m = todo.pop()
            if m == start:
                cycles.append(start)
                break
            if m not in seen:
                seen.add(m)
                todo.extend(graph.get(m, ()))
    assert cycles == []


def test_every_module_is_in_the_file_table():
    """DEVELOPERS.md's "Where things live" names every module (its full path, in backticks)."""
    text = (ROOT / "DEVELOPERS.md").read_text()
    table = text.split("## Where things live", 1)[1].split("\n### ", 1)[0]
    named = set(re.findall(r"`([^`]+\.py)`", table))
    missing = [p.relative_to(ROOT).as_posix() for p in source_files()
               if p.relative_to(ROOT).as_posix() not in named]
    assert missing == []
