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


def import_graph() -> dict[str, set[str]]:
    """Module -> the first-party modules importing it runs (every ``import`` in the file, lazy
    ones too, and the string literals a module hands to ``importlib.import_module``): each
    import's own module or its nearest enclosing one, and the packages above that one (Python
    runs their ``__init__`` first). The importer's own packages are left out: they are already
    being imported when it runs."""
    graph = {}
    for me, path in MODULES.items():
        own = {".".join(me.split(".")[:i]) for i in range(1, len(me.split(".")) + 1)}
        targets = set()
        for name in imports(path) | dynamic_imports(path):
            owner = first_party_owner(name)
            if owner is None:
                continue
            target = module_name(owner)
            parts = target.split(".")
            targets |= {".".join(parts[:i]) for i in range(1, len(parts) + 1)} - own
        graph[me] = {t for t in targets if t in MODULES}
    return graph


def dynamic_imports(path: Path) -> set[str]:
    """The first-party module names given as string literals in a module that calls
    ``importlib.import_module`` (the CLI's table of subcommands)."""
    tree = ast.parse(path.read_text(), str(path))
    calls = any(isinstance(n, ast.Call) and ast.unparse(n.func).endswith("import_module")
                for n in ast.walk(tree))
    if not calls:
        return set()
    return {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
            and isinstance(n.value, str) and n.value in MODULES}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles of ``graph``: each strongly connected component of more than one module
    (or a module importing itself), as a path ``a -> b -> ... -> a`` (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph.get(v, ()):
                found.append(cycle_path(graph, set(component)))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def cycle_path(graph: dict[str, set[str]], component: set[str]) -> list[str]:
    """One cycle through the first (sorted) module of a strongly connected ``component``: the
    shortest path back to it inside the component (breadth first)."""
    start = min(component)
    previous: dict[str, str] = {}
    todo = [start]
    while todo:
        nxt = []
        for v in todo:
            for w in sorted(graph[v] & component):
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(previous[path[-1]])
                    return [start, *reversed(path[:-1]), start] if v != start else [start, start]
                if w not in previous:
                    previous[w] = v
                    nxt.append(w)
        todo = nxt
    raise AssertionError(f"{sorted(component)} is no cycle")


def test_cycles_are_found_in_a_known_graph():
    """The detector itself: a three-module cycle, a self-import and an acyclic chain."""
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"e"}, "f": {"d"}}
    assert sorted(cycles(graph)) == [["a", "b", "c", "a"], ["e", "e"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_lazy_and_dynamic_imports_are_edges():
    """Imports inside functions and the CLI's subcommand table count: the CLI reaches the train
    command, which reaches the training loop."""
    graph = import_graph()
    assert "agents.commands.train" in graph["agents.cli"]
    assert "agents.training.loop" in graph["agents.commands.train"]
    assert "agents.expert" in graph["agents"]  # LiapunovExpert, imported inside __getattr__


@pytest.mark.parametrize("package", ["agents", "findpath_env", "benchmarks"])
def test_no_import_cycles(package):
    """No module of ``package`` imports, directly or through others (lazy imports count), one
    that imports it back."""
    found = [" -> ".join(c) for c in cycles(import_graph()) if c[0].split(".")[0] == package]
    assert found == [], "import cycles:\n" + "\n".join(found)


def test_every_module_is_in_the_file_table():
    """DEVELOPERS.md's "Where things live" names every module (its full path, in backticks)."""
    text = (ROOT / "DEVELOPERS.md").read_text()
    table = text.split("## Where things live", 1)[1].split("\n### ", 1)[0]
    named = set(re.findall(r"`([^`]+\.py)`", table))
    missing = [p.relative_to(ROOT).as_posix() for p in source_files()
               if p.relative_to(ROOT).as_posix() not in named]
    assert missing == []


def test_the_wheel_ships_every_package():
    """pyproject.toml lists its packages by name: every package folder of ``findpath_env`` and
    ``agents`` must be among them, or the wheel silently leaves it out (and a command with it)."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    folders = {p.parent.relative_to(ROOT).as_posix().replace("/", ".")
               for top in ("findpath_env", "agents") for p in (ROOT / top).rglob("__init__.py")}
    assert sorted(folders - listed) == []
