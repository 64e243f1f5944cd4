"""Import rules of the design: libraries never import the cell, nothing on the processing path
can reach the simulator's truth, the command line is the top layer, no module imports itself
round a cycle, and no folder outgrows what a reader takes in."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LIBRARIES = ("headdriver", "colour", "planning", "alignment")
PACKAGES = ("cell", *LIBRARIES)
SIM_GATEWAY = REPO / "cell" / "backends.py"
MAX_MODULES_PER_FOLDER = 15


def _python_files(*folders: str) -> list[Path]:
    return [p for folder in folders for p in sorted((REPO / folder).rglob("*.py"))]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    parts = parts[1:] if parts[0] == "colour" else parts  # colour/scancolour imports as scancolour
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imported_modules(path: Path) -> set[str]:
    """Every absolute import in the file, at any depth (a function's lazy import counts)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def import_graph() -> dict[str, set[str]]:
    """Project module -> the project modules it imports (a name imported from a package that
    is itself a module counts as that module)."""
    modules = {_module_name(p): p for p in _python_files(*PACKAGES)}

    def owner(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph = {}
    for name, path in modules.items():
        targets = {owner(imported) for imported in _imported_modules(path)}
        graph[name] = {t for t in targets if t is not None and t != name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for target in graph[node]:
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_no_module_imports_itself_round_a_cycle() -> None:
    assert cycles(import_graph()) == []


def test_a_cycle_is_found_where_there_is_one() -> None:
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_command_line_is_the_top_layer() -> None:
    """Nothing but the command line itself (and ``python -m cell``) imports ``cell.cli``."""
    importers = {
        name: sorted(t for t in targets if t.startswith("cell.cli"))
        for name, targets in import_graph().items()
        if not name.startswith("cell.cli") and name != "cell.__main__"
    }
    assert {k: v for k, v in importers.items() if v} == {}


def test_libraries_never_import_cell() -> None:
    offenders = {
        str(p.relative_to(REPO)): sorted(
            m for m in _imported_modules(p) if m == "cell" or m.startswith("cell.")
        )
        for p in _python_files(*LIBRARIES)
    }
    assert not {k: v for k, v in offenders.items() if v}


def test_only_the_backend_gateway_imports_the_simulator() -> None:
    sim = REPO / "cell" / "sim"
    outside = [
        p for p in _python_files("cell", *LIBRARIES) if sim not in p.parents and p != SIM_GATEWAY
    ]
    offenders = [
        str(p.relative_to(REPO))
        for p in outside
        if any(m.startswith("cell.sim") for m in _imported_modules(p))
    ]
    assert offenders == []


def test_libraries_do_not_mention_truth() -> None:
    mentions = [
        str(p.relative_to(REPO))
        for p in _python_files(*LIBRARIES)
        if "truth" in p.read_text().lower()
    ]
    assert mentions == []


def test_no_folder_holds_more_modules_than_a_reader_takes_in() -> None:
    folders = {p.parent for p in _python_files(*PACKAGES)}
    sizes = {
        str(f.relative_to(REPO)): len([p for p in f.glob("*.py") if p.name != "__init__.py"])
        for f in folders
    }
    assert {k: v for k, v in sizes.items() if v > MAX_MODULES_PER_FOLDER} == {}


def test_processing_commands_do_not_load_the_simulator() -> None:
    probe = (
        "import json, sys, cell.cli.main, cell.measure.capture, cell.measure.capture_check, "
        "cell.demo.job, "
        "headdriver.capture_io; print(json.dumps(sorted(m for m in sys.modules if "
        "m.startswith('cell.sim'))))"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1]) == []
